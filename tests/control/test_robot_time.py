"""bench/robot_time.py: a sweep's robot time by part, and the steps that cost whole actions (re-ironing,
parks in the middle of an ironing)."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("robot_time", ROOT / "bench" / "robot_time.py")
robot_time = importlib.util.module_from_spec(spec)
spec.loader.exec_module(robot_time)


def _summary():
    iron = lambda w, t: {"action": f"iron wrinkle {w}", "robot_time": t + 2.0,
                         "segments": {"approach": 1.0, "descend": 0.5, "press": t, "lift": 0.5}}
    park = lambda arm, t: {"action": f"park the {arm} arm", "robot_time": t, "segments": {"park": t}}
    return {"per_iteration": [
        {"kind": "pull", "done": [{"action": "pull bump 0", "robot_time": 3.0,
                                   "segments": {"approach": 1.0, "descend": 0.6, "grasp": 0.5, "pull": 0.3,
                                                "release": 0.3, "lift": 0.3}}, park("left", 1.2)]},
        {"kind": "iron", "done": [iron(0, 1.2), park("right", 1.5), iron(1, 1.2), park("right", 1.4)]},
        {"kind": "iron", "done": [iron(0, 1.2), park("right", 1.3)]},
        {"kind": "none", "done": []}]}


def test_parts_and_counts_of_a_mission():
    m = robot_time.mission(_summary())
    assert m["counts"] == {"iron_actions": 2, "re_iron_actions": 1, "pulls": 1, "parks": 4, "mid_iron_parks": 1}
    p = m["parts_s"]
    assert p["iron transit (approach)"] == pytest.approx(2.0) and p["re-iron: iron transit (approach)"] == 1.0
    assert p["iron press dwell"] == pytest.approx(2.4) and p["re-iron: iron press dwell"] == pytest.approx(1.2)
    assert p["park (iron)"] == pytest.approx(4.2) and p["park (after pulls)"] == pytest.approx(1.2)
    assert p["pull grasp"] == 0.5
    assert m["robot_time_s"] == pytest.approx(3.0 + 1.2 + 2 * 3.2 + 1.5 + 1.4 + 3.2 + 1.3)


def test_a_sweep_directory_is_summed_with_the_sweep_s_wrinkles(tmp_path):
    (tmp_path / "reports" / "seed-1").mkdir(parents=True)
    (tmp_path / "reports" / "seed-1" / "summary.json").write_text(json.dumps(_summary()))
    (tmp_path / "sweep.json").write_text(json.dumps({"records": [
        {"mission": "seed-1", "wrinkles": 2, "robot_time_per_wrinkle_s": 8.0, "iterations": 4, "passed": True}]}))
    doc = robot_time.main([str(tmp_path)])
    (m,) = doc["missions"].values()
    assert m["wrinkles"] == 2 and m["iterations"] == 4
    shares = doc["all"]["parts"]
    assert sum(v["s"] for v in shares.values()) == pytest.approx(doc["all"]["robot_time_s"])
    assert sum(v["share_pct"] for v in shares.values()) == pytest.approx(100.0, abs=0.5)
