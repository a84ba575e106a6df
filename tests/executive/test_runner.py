"""The runner: outcomes and exit codes, halting, signals, drivers, clock, blackboard, reports and the tick log."""

from __future__ import annotations

import io
import json

import py_trees
import pytest
from py_trees.common import Status

from drivers.base import DriverSet, Lights
from drivers.clock import SimClock
from drivers.lifecycle import State
from drivers.yamlsource import ConfigError
from executive.errors import UsageError
from executive.runner import REPORT_CONTRIBUTORS, run_tree
from executive.ticklog import read_log
from skills.base import Skill
from executive import registry


class MemoryLights(Lights):
    """Lamps that are a pair of booleans (a mock system mirroring commands into state, as in ros2_control)."""

    def __init__(self, clock):
        super().__init__("lights", clock)
        self.on = [False, False]
        self.shutdowns = 0

    def set(self, light, on):
        self.require_active("set")
        self.on[light - 1] = on

    def states(self):
        return tuple(self.on)

    def on_shutdown(self):
        self.shutdowns += 1


class LampWhileRunning(Skill):
    """Switch lamp 1 on while running, off in terminate (as an iron is lifted in terminate)."""

    def setup(self, **kwargs):
        super().setup(**kwargs)
        self.lights = self.require("lights")

    def initialise(self):
        self.lights.set(1, True)

    def update(self):
        return Status.RUNNING

    def terminate(self, new_status):
        self.lights.set(1, False)


class LampThenInterrupt(LampWhileRunning):
    """Switch the lamp on, then be interrupted in the middle of the tick (a second Ctrl-C)."""

    def update(self):
        raise KeyboardInterrupt


class Crasher(Skill):
    """Take the process down, as a fatal error would."""

    def update(self):
        raise SystemExit("crash")


@pytest.fixture(autouse=True)
def runner_skills():
    registry.register("LampWhileRunning", LampWhileRunning)
    registry.register("Crasher", Crasher)
    registry.register("LampThenInterrupt", LampThenInterrupt)
    yield
    registry.unregister("LampThenInterrupt")
    registry.unregister("LampWhileRunning")
    registry.unregister("Crasher")


@pytest.fixture
def run_tree_text(tree_file):
    """Run a tree given as text (on the simulated clock, output captured)."""
    def go(text: str, **kw):
        kw.setdefault("out", io.StringIO())
        kw.setdefault("fast", True)
        return run_tree(tree_file(text), **kw)
    return go


def lamp_tree(extra: str = "") -> str:
    return f"""
trees:
  main:
    root:
      type: parallel
      policy: all
      children:
        - {{type: LampWhileRunning, name: lamp}}
        - {{type: Recorder, name: rec}}
        {extra}
"""


def drivers_with_lamps():
    clock = SimClock()
    return DriverSet(lights=MemoryLights(clock), clock=clock)


def test_demo_runs_with_no_hardware():
    out = io.StringIO()
    result = run_tree("trees/demo.yaml", hardware=None, out=out)
    assert (result.outcome, result.exit_code) == ("SUCCESS", 0)
    assert result.ticks == 39 and result.sim_time == pytest.approx(3.8)
    assert "timed out after 1 s" in out.getvalue()
    assert out.getvalue().splitlines()[-1].startswith("main: SUCCESS after 39 tick(s)")


def test_drivers_are_brought_up_handed_to_skills_and_shut_down(run_tree_text):
    drivers = drivers_with_lamps()
    result = run_tree_text(lamp_tree(), drivers=drivers, max_ticks=3)
    assert result.outcome == "MAX_TICKS" and result.exit_code == 1
    assert drivers.lights.state is State.FINALIZED and drivers.lights.shutdowns == 1
    assert drivers.lights.on == [False, False]  # halted at the end: terminate switched it off
    assert result.tree.by_path["main/rec"].inner.calls == ["initialise", "terminate(INVALID)"]


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_a_signal_halts_every_running_behaviour_then_exits_130_or_143(run_tree_text, sig):
    drivers = drivers_with_lamps()
    extra = f"- {{type: sequence, name: later, memory: true, children: [{{type: Wait, ports: {{seconds: 0.2}}}}, " \
            f"{{type: Interrupter, ports: {{signal: {sig}}}}}]}}"
    result = run_tree_text(lamp_tree(extra), drivers=drivers)
    assert (result.outcome, result.exit_code) == ("INTERRUPTED", {"SIGINT": 130, "SIGTERM": 143}[sig])
    assert result.cause["kind"] == "signal" and sig in result.cause["message"]
    assert result.ticks == 3  # the tick in which the signal came was finished, then the tree halted
    assert result.tree.by_path["main/rec"].inner.calls == ["initialise", "terminate(INVALID)"]
    assert drivers.lights.on == [False, False] and drivers.lights.state is State.FINALIZED
    assert all(b.status is Status.INVALID for b in result.tree.behaviours)


def test_an_interrupt_inside_a_tick_still_terminates_what_started(run_tree_text):
    drivers = drivers_with_lamps()
    text = "trees:\n  main:\n    root: {type: LampThenInterrupt}\n"
    result = run_tree_text(text, drivers=drivers)
    assert (result.outcome, result.exit_code, result.ticks) == ("INTERRUPTED", 130, 0)
    assert drivers.lights.on == [False, False] and drivers.lights.state is State.FINALIZED


def test_a_skill_missing_its_driver_is_a_usage_error(run_tree_text, none_profile):
    with pytest.raises(UsageError, match=r"main/lamp: setup failed: SetupError: .*needs a lights driver"):
        run_tree_text(lamp_tree(), hardware=none_profile)


def test_blackboard_is_cleared_between_runs(run_tree_text, none_profile):
    text = "trees:\n  main:\n    root: {type: Increment, ports: {value: \"{n}\", result: \"{n}\"}}\n"
    first = run_tree_text(text, hardware=none_profile)
    second = run_tree_text(text, hardware=none_profile)
    assert first.blackboard["/n"] == 1 and second.blackboard["/n"] == 1


def test_an_exception_escaping_a_behaviour_is_logged_with_its_path(run_tree_text, none_profile, tmp_path):
    log = tmp_path / "ticks.jsonl"
    text = """
trees:
  main:
    root:
      type: sequence
      memory: true
      children:
        - {type: Wait, ports: {seconds: 0.2}}
        - {type: BadTick, name: broken}
"""
    out = io.StringIO()
    result = run_tree_text(text, hardware=none_profile, log_path=log, out=out)
    assert (result.outcome, result.exit_code) == ("ERROR", 1)
    assert "main/broken: error in tick: ValueError: broken tick" in out.getvalue()
    data = read_log(log)
    assert data.records[-2]["errors"] == [{"path": "main/broken", "phase": "tick", "error": "ValueError: broken tick"}]
    assert data.records[-1]["type"] == "halt" and data.end["outcome"] == "ERROR"


def test_fast_needs_a_simulated_clock(run_tree_text, tmp_path):
    profile = tmp_path / "wall.yaml"
    profile.write_text("format: ironing-hardware/1\nclock: wall\ndevices: {}\n")
    with pytest.raises(UsageError, match="--fast needs a simulated clock"):
        run_tree_text("trees:\n  main:\n    root: {type: Log, ports: {message: x}}\n", hardware=profile)


def test_invalid_tree_is_refused_before_anything_runs(run_tree_text, none_profile):
    with pytest.raises(ConfigError, match="unknown node type 'Nope'"):
        run_tree_text("trees:\n  main:\n    root: {type: Nope}\n", hardware=none_profile)


def test_report_dir_summary_log_and_contributors(run_tree_text, none_profile, tmp_path):
    seen = []

    def iterations(result, directory):
        seen.append((result.outcome, directory))
        return {"iterations": 3}

    def broken(result, directory):
        raise RuntimeError("nope")

    REPORT_CONTRIBUTORS.append(iterations)
    try:
        result = run_tree_text("trees:\n  main:\n    root: {type: Wait, ports: {seconds: 0.3}}\n",
                               hardware=none_profile, report_dir=tmp_path / "rep", report_contributors=[broken])
    finally:
        REPORT_CONTRIBUTORS.remove(iterations)
    summary = json.loads((tmp_path / "rep" / "summary.json").read_text())
    assert summary["outcome"] == "SUCCESS" and summary["ticks"] == 4
    assert summary["sim_time"] == pytest.approx(0.3) and summary["wall_time"] >= 0
    assert summary["iterations"] == 3 and summary["report_errors"] == ["broken: RuntimeError: nope"]
    assert seen == [("SUCCESS", tmp_path / "rep")]
    assert read_log(tmp_path / "rep" / "ticks.jsonl").end["ticks"] == 4


def test_tick_log_records_visits_changes_and_writes(run_tree_text, none_profile, tmp_path):
    log = tmp_path / "t.jsonl"
    run_tree_text("""
trees:
  main:
    root:
      type: sequence
      memory: true
      children:
        - {type: SetValue, name: set, ports: {value: [1, 2], key: "{pair}"}}
        - {type: Wait, name: wait, ports: {seconds: 0.1}}
        - {type: SetValue, name: again, ports: {value: 3, key: "{pair}"}}
""", hardware=none_profile, log_path=log)
    data = read_log(log)
    first, second = data.records
    assert first["tick"] == 1 and first["time"] == 0.0 and first["status"] == "RUNNING"
    assert first["visited"] == ["main/set", "main/wait", "main"]
    assert {"path": "main/set", "from": "INVALID", "to": "SUCCESS", "msg": ""} in first["changes"]
    assert first["writes"] == [{"key": "/pair", "by": "main/set", "op": "INITIALISED", "new": [1, 2]}]
    assert second["time"] == pytest.approx(0.1)
    assert second["writes"][0]["new"] == 3
    assert data.end == {"type": "end", "outcome": "SUCCESS", "exit_code": 0, "ticks": 2, "time": pytest.approx(0.1)}


def test_a_fatal_error_still_halts_the_tree_before_the_drivers_go(run_tree_text):
    drivers = drivers_with_lamps()
    with pytest.raises(SystemExit):
        run_tree_text(lamp_tree("- {type: sequence, name: s, memory: true, children: "
                                "[{type: Wait, ports: {seconds: 0.1}}, {type: Crasher}]}"), drivers=drivers)
    assert drivers.lights.on == [False, False] and drivers.lights.state is State.FINALIZED


def test_a_crash_leaves_a_readable_log(run_tree_text, none_profile, tmp_path):
    log = tmp_path / "t.jsonl"
    with pytest.raises(SystemExit):
        run_tree_text("""
trees:
  main:
    root:
      type: sequence
      memory: true
      children:
        - {type: Wait, ports: {seconds: 0.1}}
        - {type: Crasher}
""", hardware=none_profile, log_path=log)
    text = log.read_text()
    with open(log, "a") as f:
        f.write('{"type": "tick", "tick": 9')  # a line torn by the crash
    data = read_log(log)
    assert [(r["type"], r["tick"]) for r in data.records] == [("tick", 1), ("halt", 0)]
    assert data.torn
    assert data.end["outcome"] == "ERROR" and data.end["cause"]["message"] == "SystemExit: crash"  # said on the way out
    assert text.count("\n") == 4  # the header, tick 1, the halt and the end, each flushed when written


def test_blackboard_client_names_are_node_paths(run_tree_text, none_profile):
    result = run_tree_text("trees:\n  main:\n    root: {type: SetValue, ports: {value: 1, key: \"{k}\"}}\n",
                           hardware=none_profile)
    names = set(py_trees.blackboard.Blackboard.clients.values())
    assert "main" in names and result.exit_code == 0


class _Watcher:
    """An observer that counts what it is told (as a live view or a recorder would use it)."""

    def __init__(self, fail_on_tick: int | None = None):
        self.started_tree = self.closed_with = None
        self.ticks = 0
        self.fail_on_tick = fail_on_tick

    def started(self, session):
        self.started_tree = session.built.path_of(session.built.root)

    def record(self, record):
        self.ticks += record.event == "tick"
        if self.fail_on_tick is not None and record.tick == self.fail_on_tick:
            raise RuntimeError("viewer went away")

    def closed(self, result):
        self.closed_with = result.outcome


def test_observers_see_every_tick_and_the_end():
    watcher = _Watcher()
    result = run_tree("trees/demo.yaml", hardware="none", out=io.StringIO(), observers=[watcher])
    assert watcher.started_tree == "main" and watcher.ticks == result.ticks
    assert watcher.closed_with == result.outcome == "SUCCESS"


def test_an_observer_that_raises_is_dropped_and_the_run_goes_on():
    broken, fine = _Watcher(fail_on_tick=3), _Watcher()
    result = run_tree("trees/demo.yaml", hardware="none", out=io.StringIO(), observers=[broken, fine])
    assert result.exit_code == 0 and fine.ticks == result.ticks
    assert broken.ticks == 3 and broken.closed_with is None
    assert any("observer" in e["phase"] and "viewer went away" in e["error"] for e in result.errors)
