"""Work longer than a tick (the analysis, the planning) runs off the ticking thread in real time (skills.background)."""

from __future__ import annotations

import io
import sys
import threading
from pathlib import Path
from types import SimpleNamespace

import pytest
from py_trees.common import Status

from executive.runner import Session, run_tree
from skills.background import Background

sys.path.insert(0, str(Path(__file__).parents[1]))
from cheap import QUARTER_CAMERA, small_camera_profile  # noqa: E402

TREE = "trees/ironing.yaml"


def gated(log: list, name: str, gate: threading.Event | None = None, value=None, error: Exception | None = None):
    def fn():
        log.append(f"{name} started on {'this' if threading.current_thread() is threading.main_thread() else 'a'} thread")
        if gate is not None:
            assert gate.wait(30)
        log.append(f"{name} ended")
        if error is not None:
            raise error
        return value
    return fn


def test_on_the_fast_clock_a_job_runs_at_once_in_the_tick():
    log: list = []
    work = Background(SimpleNamespace(realtime=False, path="a/skill"), "analysis")
    assert work.idle
    work.start(gated(log, "job", value=42))
    assert log == ["job started on this thread", "job ended"]
    assert not work.running and work.take() == 42 and work.idle


def test_in_real_time_a_job_runs_on_its_own_thread_until_done_and_its_error_reaches_the_tick():
    log: list = []
    gate = threading.Event()
    work = Background(SimpleNamespace(realtime=True, path="a/skill"), "planning")
    work.start(gated(log, "job", gate, value="plan"))
    assert work.running and not work.idle
    gate.set()
    work._job.wait(30)
    assert log == ["job started on a thread", "job ended"] and not work.running and work.take() == "plan"
    work.start(gated(log, "failing", error=ValueError("no plan")))
    work._job.wait(30)
    with pytest.raises(ValueError, match="no plan"):
        work.take()
    assert work.idle


def test_a_job_started_after_an_abandoned_one_waits_for_it_to_end():
    """Two jobs of one skill never run at once (they would share the planner's robot model)."""
    log: list = []
    first_gate = threading.Event()
    work = Background(SimpleNamespace(realtime=True, path="a/skill"), "planning")
    work.start(gated(log, "first", first_gate, value=1))
    work.abandon()  # the skill was halted mid-job
    assert work.idle
    work.start(gated(log, "second", value=2))
    assert work.running and log == ["first started on a thread"]  # the second waits
    first_gate.set()
    work._job.wait(30)
    assert log == ["first started on a thread", "first ended", "second started on a thread", "second ended"]
    assert work.take() == 2  # the abandoned job's result is dropped


def run_until_planned(profile, fast: bool, max_ticks: int = 900) -> tuple[list, str]:
    """Tick the mission until its first plan is made: (the (tick, path, new status, message) of analyse/plan
    changes, the plan's feedback)."""
    session = Session(TREE, hardware=profile, fast=fast, out=io.StringIO())
    session.start()
    seen = []
    try:
        for _ in range(max_ticks):
            record = session.tick()
            for c in record.changes:
                if c.path.endswith(("iteration/analyse", "act/plan")):
                    seen.append((record.tick, c.path.rsplit("/", 1)[-1], c.new, c.message))
            done = [s for s in seen if s[1] == "plan" and s[2] != Status.RUNNING]
            if done:
                return seen, done[0][3]
            session.pace()
        raise AssertionError(f"no plan after {max_ticks} ticks: {seen}")
    finally:
        session.halt_if_running()
        session.close("INTERRUPTED", show_summary=False)


def test_a_real_time_mission_keeps_ticking_while_it_analyses_and_plans_and_plans_the_same(tmp_path):
    """Real time (sim_direct, 160 x 120 camera): the analysis and the planning answer RUNNING tick after tick,
    so the guard is asked meanwhile; the plan is the one the fast clock's run makes in one tick."""
    profile = small_camera_profile(tmp_path, camera=QUARTER_CAMERA)
    fast_seen, fast_plan = run_until_planned(profile, fast=True)
    assert [s[2] for s in fast_seen] == [Status.SUCCESS, Status.SUCCESS]  # each in one tick
    real_seen, real_plan = run_until_planned(profile, fast=False)
    assert real_plan == fast_plan and real_plan.startswith(("pull:", "iron:"))
    for stage, feedback in (("analyse", "analysing the scan ("), ("plan", "planning (")):
        ticks = [s for s in real_seen if s[1] == stage]
        assert ticks[0][2] == Status.RUNNING and feedback in ticks[0][3], ticks
        assert ticks[-1][2] == Status.SUCCESS and ticks[-1][0] > ticks[0][0], ticks  # done in a later tick
    analysed = [s[3].rsplit(" in ", 1)[0] for s in (fast_seen[0], [s for s in real_seen if s[1] == "analyse"][-1])]
    assert analysed[0] == analysed[1], analysed  # the same bumps and wrinkles (the seconds it took aside)


def test_an_estop_during_a_real_time_analysis_is_seen_at_the_next_tick(tmp_path):
    """The guard is asked while the analysis runs on its thread: the e-stop ends the run within a tick of it,
    the analysis is halted (its result dropped) and nothing moves."""
    profile = small_camera_profile(tmp_path, camera=QUARTER_CAMERA)
    scenario = tmp_path / "estop.yaml"
    scenario.write_text((Path(TREE).parent / "scenarios" / "default.yaml").read_text() +
                        "\nfaults:\n  - {device: robot, kind: estop, at_s: 6.75, for_s: 1.0}\n")  # analysis from 6.6 s
    out = io.StringIO()
    result = run_tree(TREE, hardware=profile, scenario=scenario, fast=False, out=out)
    text = out.getvalue()
    assert result.outcome == "ESTOP" and result.exit_code == 3, text[-2000:]
    assert "iteration/analyse: INVALID -> RUNNING: analysing the scan" in text
    assert "iteration/analyse: RUNNING -> INVALID (halted)" in text, text[-2000:]
    assert 6.75 <= result.cause["time"] <= 6.75 + 0.1 + 1e-9, result.cause  # within one tick of 0.1 s
    assert "act/plan" not in text and result.world.robot_stopped and not result.world.iron_contact().touching
