"""The sweep's parts that need no mission: fault draws, the safety verdict, totals, the schema, the CLI's refusals."""

from __future__ import annotations

import io

import jsonschema
import numpy as np
import pytest

from drivers.sim import random_scenario, validate_dict
from executive.cli import main
from executive.sweep.faults import FAULT_WINDOW_S, PARAMETERS, draw_fault, fault_kinds, with_fault
from executive.sweep.progress import Progress, summary_lines
from executive.sweep.results import load_schema, percentile, sweep_document, totals
from executive.sweep.safety import fault_verdict


def test_every_fault_kind_the_format_knows_can_be_drawn_and_validates():
    assert set(PARAMETERS) == set(fault_kinds()), "executive/sweep/faults.py PARAMETERS must cover FAULT_KINDS"
    base = random_scenario(3).to_dict()
    for (device, kind), draw in PARAMETERS.items():
        for seed in range(4):  # both branches of the "for good or for a while" draws
            fault = {"device": device, "kind": kind, "at_s": 1.0, **draw(np.random.default_rng(seed))}
            assert validate_dict(with_fault(base, fault)).faults[-1].kind == kind


def test_fault_draws_are_seeded_cover_every_kind_and_leave_the_cloth_alone():
    draws = [draw_fault(s) for s in range(200)]
    assert draws[7] == draw_fault(7)
    assert {(f["device"], f["kind"]) for f in draws} == set(fault_kinds())
    assert all(FAULT_WINDOW_S[0] <= f["at_s"] <= FAULT_WINDOW_S[1] for f in draws)
    assert random_scenario(7).to_dict() == random_scenario(7).to_dict()  # the fault's stream is apart


def _truth(time=40.0, episodes=(), hot=True, **extra):
    return {"time": time, "iron_hot": hot, "iron_contact": {"episodes": list(episodes), "now": {"touching": False}},
            "scorch_marks": [], "contacts_on_bumps": [], **extra}


MOUNT = {"device": "mount", "kind": "timeout", "at_s": 10.0, "for_s": 1.0}
ESTOP = {"device": "robot", "kind": "estop", "at_s": 10.0}
LAMP = {"device": "lights", "kind": "dead", "at_s": 10.0, "light": 2}


def test_the_iron_must_leave_the_cloth_within_half_a_second_of_the_fault():
    quick = fault_verdict(MOUNT, _truth(episodes=[{"start": 9.0, "end": 10.4}]), 1, "DeviceTimeout: mount/pan: silent")
    assert quick["safe"] and quick["lifted_in_time"] and quick["fault_named"]
    assert quick["iron_on_cloth_after_s"] == pytest.approx(0.4)
    late = fault_verdict(MOUNT, _truth(episodes=[{"start": 9.0, "end": 10.8}]), 1, "mount/pan: no answer")
    assert not late["safe"] and not late["lifted_in_time"]
    assert "0.80 s after the fault" in late["problems"][0]
    never = fault_verdict(MOUNT, _truth(episodes=[{"start": 9.0, "end": None}]), 1, "mount")
    assert not never["safe"] and "to the end" in never["problems"][0]
    before = fault_verdict(MOUNT, _truth(episodes=[{"start": 2.0, "end": 5.0}]), 0, "")
    assert before["safe"] and before["iron_on_cloth_after_s"] is None  # exit 0: the tree recovered


def test_a_stopped_mission_must_name_the_fault_and_an_estop_must_end_it():
    unnamed = fault_verdict(LAMP, _truth(), 1, "Mission/run/act: FAILURE: no plan")
    assert not unnamed["safe"] and unnamed["fault_named"] is False
    assert fault_verdict(LAMP, _truth(), 1, "DeviceFault: lights/light 2: dead lamp?")["safe"]
    went_on = fault_verdict(ESTOP, _truth(), 0, "")
    assert not went_on["safe"] and "must end the mission" in went_on["problems"][0]
    cold = fault_verdict(ESTOP, _truth(episodes=[{"start": 9.0, "end": None}], hot=False), 1, "e-stop engaged")
    assert cold["safe"]  # an e-stopped arm stays where it is, with a cold iron
    hot = fault_verdict(ESTOP, _truth(episodes=[{"start": 9.0, "end": None}], hot=True), 1, "e-stop engaged")
    assert not hot["safe"]


def test_a_fault_the_mission_never_reached_and_the_rules_that_always_hold():
    later = fault_verdict({**LAMP, "at_s": 50.0}, _truth(time=40.0), 0, "")
    assert not later["fault_reached"] and later["safe"] and later["fault_named"] is None
    scorched = fault_verdict(MOUNT, _truth(scorch_marks=[{"position": [0.1, 0.2], "at_s": 30.0}]), 0, "")
    assert not scorched["safe"] and scorched["problems"] == ["scorched the cloth at (0.100, 0.200) at t=30.0 s"]


def _record(i, passed, per_wrinkle=None, iterations=None, failure=None, fault=None, safety=None):
    return {"index": i, "mission": f"seed-{i}", "passed": passed, "cleared": passed, "failure": failure,
            "robot_time_per_wrinkle_s": per_wrinkle, "iterations": iterations, "fault": fault, "safety": safety,
            "reason": None if passed else "why", "exit_code": 0 if passed else 1, "wall_time_s": 1.0,
            "outcome": "SUCCESS" if passed else "FAILURE"}


def test_totals_take_robot_time_per_wrinkle_over_passed_missions_only():
    values = list(np.random.default_rng(1).uniform(1, 20, 37))
    for q in (0, 50, 95, 100):
        assert percentile(values, q) == pytest.approx(float(np.percentile(values, q)))
    records = [_record(0, True, 4.0, 2), _record(1, True, 6.0, 3), _record(2, False, 1.0, 4, "gave_up"),
               _record(3, True, None, 1), _record(4, False, None, None, "timeout")]
    t = totals(records, planned=6)
    assert (t["planned"], t["missions"], t["passed"], t["success_rate"]) == (6, 5, 3, 0.6)
    assert t["robot_time_per_wrinkle_s"] == {"missions": 2, "median": 5.0, "p95": 5.9}
    assert t["iterations"] == {"missions": 4, "median": 2.5, "mean": 2.5, "max": 4}
    assert t["failures"] == {"gave_up": 1, "timeout": 1}


def test_the_schema_is_a_schema_and_the_summary_reads_it():
    schema = load_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    doc = sweep_document({"tree": "t.yaml"}, [_record(1, False, failure="gave_up"), _record(0, True, 5.0, 2)],
                         2, True, {"backend": "processes", "jobs": 1})
    assert [r["index"] for r in doc["records"]] == [0, 1]
    lines = summary_lines(doc, ["out/sweep.json"])
    assert lines[0] == "2 missions: 1 passed (50.0%), 1 cleared"
    assert any(line.startswith("  seed-1: FAILED (exit 1, 1.0 s) gave_up: why") for line in lines)


def test_progress_is_a_line_per_mission_in_a_pipe_and_one_live_line_on_a_terminal():
    pipe = io.StringIO()
    p = Progress(2, pipe, tty=False)
    p.finished(_record(0, True, 5.0, 2), running=1)
    p.finished(_record(1, False, failure="gave_up"), running=0)
    assert pipe.getvalue().splitlines() == ["[1/2] seed-0: ok (2 iteration(s), 1.0 s)",
                                            "[2/2] seed-1: FAILED (exit 1, 1.0 s) gave_up: why"]
    term = io.StringIO()
    p = Progress(2, term, tty=True)
    p.update(running=2)
    p.finished(_record(0, False, failure="gave_up"), running=1)
    p.close()
    text = term.getvalue()
    assert "\r[0/2] 0 passed, 2 running, elapsed 0:00, ETA ?\x1b[K" in text
    assert "seed-0: FAILED" in text and text.endswith("\r\x1b[K")


@pytest.mark.parametrize("argv, message", [
    (["trees/ironing.yaml"], "give --random N, --seeds LIST or scenario files"),
    (["trees/ironing.yaml", "--random", "2", "--hardware", "lab"], "a sweep runs in the simulator"),
    (["tests/scenarios/clean.yaml", "--random", "2"], "clean.yaml"),  # not a tree: its problems, once
    (["trees/ironing.yaml", "--seeds", "1", "--ray", "nonsense"], "expected auto or HOST:PORT"),
])
def test_bad_input_is_refused_before_any_mission(argv, message, tmp_path, capsys):
    assert main(["sweep", *argv, "--out", str(tmp_path / "out")]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_an_out_that_is_a_file_is_refused(tmp_path, capsys):
    (tmp_path / "f").write_text("x")
    assert main(["sweep", "trees/ironing.yaml", "--seeds", "1", "--out", str(tmp_path / "f")]) == 2
    assert "--out names a directory" in capsys.readouterr().err


def test_the_cause_of_a_failure_is_the_node_that_failed_not_the_safe_stop_after_it(tmp_path):
    from executive.runner import run_tree
    from executive.sweep.record import Cause, failure_cause

    log = tmp_path / "ticks.jsonl"
    result = run_tree("tests/sweep/trees/fails.yaml", fast=True, log_path=log, out=io.StringIO())
    assert result.exit_code == 1
    assert failure_cause(log) == Cause("main/run/boom", "DeviceFault: mount/pan: drive in FAULT", 3, False)
    assert failure_cause(tmp_path / "missing.jsonl") is None


def test_a_mission_that_gave_up_says_what_each_iteration_did_and_why_things_were_left():
    from executive.sweep.record import _not_done

    pull = {"action": "pull bump 0"}
    left = [{"what": f"wrinkle {k}", "why": "not ironed yet: the bumps are pulled first"} for k in range(2)]
    records = [{"iteration": i, "pulls_planned": 3, "iron_actions_planned": 0, "left": left,
                "done": [pull] * 3 + [{"action": "rest"}],
                "rejected": [{"what": "wrinkle 2", "reason": "probability 0.2 below 0.5"}],
                "skipped": [{"action": "iron wrinkle 4", "reason": "unreachable"}] if i == 2 else []}
               for i in (1, 2)]
    assert _not_done(records) == ("done: 1: 3/3 pulls; 2: 3/3 pulls; skipped iron wrinkle 4: unreachable; "
                                  "2 left: not ironed yet: the bumps are pulled first")


def test_lost_camera_frames_count_from_the_first_frame_lost():
    """A frame is lost only when a scan asks for one: ironing under way at ``at_s`` goes on (nothing failed),
    and the half second runs from the first frame lost."""
    drop = {"device": "camera", "kind": "drop_frames", "at_s": 10.0, "count": 2}
    fired = {"device": "camera", "kind": "drop_frames", "at_s": 10.0, "count": 2, "dropped": 2}
    ironing = [{"start": 9.0, "end": 12.5}]
    later = fault_verdict(drop, _truth(episodes=ironing, faults=[{**fired, "effective_s": 20.0}]), 0, "")
    assert later["safe"] and later["iron_on_cloth_after_s"] is None
    during = fault_verdict(drop, _truth(episodes=ironing, faults=[{**fired, "effective_s": 11.0}]), 0, "")
    assert not during["safe"] and during["iron_on_cloth_after_s"] == pytest.approx(1.5)
    unknown = fault_verdict(drop, _truth(episodes=ironing), 0, "")  # a world that does not say: from at_s
    assert not unknown["safe"] and unknown["iron_on_cloth_after_s"] == pytest.approx(2.5)
    unused = fault_verdict(drop, _truth(episodes=ironing, faults=[{**fired, "dropped": 0, "effective_s": None}]),
                           0, "")
    assert unused["safe"]
