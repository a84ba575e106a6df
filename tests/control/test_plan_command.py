"""``ironing plan``: the plan of an analysis as JSON, its figure, and one-line errors with exit code 2."""

from __future__ import annotations

import json

import pytest

from executive.cli import main

ANALYSIS = {
    "format": "ironing-analysis/1", "clear": False, "threshold": 0.5, "pull_height": 0.005,
    "bumps": [{"center": [-0.17, 0.06], "axes": [0.05, 0.022], "angle": 1.5708, "height": 0.016, "volume": 1e-4},
              {"center": [0.0, 0.0], "axes": [0.03, 0.02], "angle": 0.0, "height": 0.002, "volume": 1e-6}],
    "wrinkles": [{"p0": [0.04, 0.10], "p1": [0.20, 0.15], "probability": 0.9},
                 {"p0": [0.10, -0.04], "p1": [0.22, -0.12], "probability": 0.8},
                 {"p0": [0.17, 0.02], "p1": [0.25, 0.035], "probability": 0.7},
                 {"p0": [-0.1, -0.2], "p1": [0.0, -0.2], "probability": 0.2}],
}


def _write(tmp_path, data, name="a.json"):
    p = tmp_path / name
    p.write_text(data if isinstance(data, str) else json.dumps(data))
    return str(p)


def test_plan_prints_actions_rejections_and_travel(tmp_path, capsys):
    path = _write(tmp_path, ANALYSIS)
    png = tmp_path / "plan.png"
    assert main(["plan", path, "--no-reach", "--order", "greedy", "--figure", str(png)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["format"] == "ironing-plan/1" and not doc["reach_checked"]
    order = [a["wrinkle"] for a in doc["ironing"]["actions"]]
    assert order[0] == 0 and sorted(order) == [0, 1, 2]  # greedy: the most probable first
    assert doc["ironing"]["rejected"][0]["what"] == "wrinkle 3" and "threshold" in doc["ironing"]["rejected"][0]["reason"]
    assert [a["bump"] for a in doc["pulls"]["actions"]] == [0]
    assert doc["pulls"]["rejected"][0]["what"] == "bump 1"
    t = doc["travel"]
    assert t["order"] == "greedy" and t["travel_m"] == pytest.approx(t["greedy_travel_m"])
    assert t["greedy_ratio"] >= 1.0 and t["exact"]
    assert png.stat().st_size > 1000 and png.read_bytes()[:4] == b"\x89PNG"
    assert main(["plan", path, "--no-reach"]) == 0
    opt = json.loads(capsys.readouterr().out)["travel"]
    assert opt["travel_m"] <= t["travel_m"] + 1e-12 and opt["ratio_to_optimal"] == pytest.approx(1.0)


@pytest.mark.parametrize("content,words", [
    (None, "cannot read"),
    ('{"format": \n "x",,}', ":2:"),
    ("[1, 2]", "expected a JSON object"),
    ({"format": "ironing-scan/1"}, "format"),
    ({"format": "ironing-analysis/1", "wrinkles": [{"p0": [0.0], "p1": [0.1, 0.0], "probability": 0.9}]},
     "wrinkles[0].p0"),
    ({"format": "ironing-analysis/1", "bumps": [{"center": [0, 0], "axes": [0.0, 0.02], "angle": 0,
                                                  "height": 0.01, "volume": 1e-5}]}, "bumps[0].axes"),
])
def test_bad_analyses_give_one_line_and_exit_2(tmp_path, capsys, content, words):
    path = str(tmp_path / "missing.json") if content is None else _write(tmp_path, content)
    assert main(["plan", path, "--no-reach"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words in err and path in err and "Traceback" not in err


def test_bad_settings_and_unwritable_figure_exit_2(tmp_path, capsys):
    path = _write(tmp_path, ANALYSIS)
    assert main(["plan", path, "--no-reach", "--press-time", "30"]) == 2
    assert "press_time" in capsys.readouterr().err
    assert main(["plan", path, "--no-reach", "--figure", str(tmp_path / "no" / "such" / "dir.png")]) == 2
    assert "cannot write" in capsys.readouterr().err
    assert main(["plan", path, "--no-reach", "--hardware", str(tmp_path / "none.yaml")]) == 2


def test_with_reach_each_action_gets_its_motion_and_robot_time(tmp_path, capsys):
    path = _write(tmp_path, ANALYSIS)
    assert main(["plan", path, "--press-time", "2.0"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["reach_checked"] and doc["config"]["press_time"] == 2.0
    motions = doc["motions"]
    planned = [a for a in doc["pulls"]["actions"]] + [a for a in doc["ironing"]["actions"]]
    assert len(motions["actions"]) == len(planned) and motions["refused"] == 0
    for row in motions["actions"]:
        assert row["ok"] and row["robot_time_s"] == pytest.approx(sum(row["segments"].values()), abs=1e-2)
    presses = [r for r in motions["actions"] if "press" in r["segments"]]
    assert presses and all(r["segments"]["press"] >= 2.0 for r in presses)
    assert motions["robot_time_s"]["ironing"] == pytest.approx(
        sum(r["robot_time_s"] for r in motions["actions"] if r["action"].startswith("iron")), abs=1e-2)
