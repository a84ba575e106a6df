"""Signals at any moment: however many, whenever (setup, mid-press, while the iron is being lifted), the run ends
with the iron lifted, the drivers shut down and the report written; SIGTERM exits 143, SIGINT 130."""

from __future__ import annotations

import io
import json
import os
import signal

import pytest
from py_trees.common import Status

from drivers.lifecycle import State
from executive import registry
from executive.runner import Session, run_tree
from skills.base import Skill

from .conftest import REACTION, REPLAY, SCENARIO, SWEEP, TREE, check_invariants, run_case


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_three_signals_within_150_ms_mid_press_still_lift_the_iron_and_write_the_report(reference, tmp_path, sig):
    """Issue 12: three Ctrl-C within 150 ms exited 130 with the hot iron pressed 8.5 mm into the cloth, the
    drivers up and no summary.json. The 2nd and 3rd come while the halt's lift runs."""
    at = reference.phases["press"]
    number = getattr(signal, sig)
    case = run_case(reference, sig, at, report_dir=tmp_path, signals=((at + 0.07, number), (at + 0.14, number)))
    assert len(case.truth.signalled) == 3 and case.truth.signalled[-1] - case.truth.signalled[0] <= 0.15
    check_invariants(case, reference)  # the iron off the cloth within 0.5 s, drivers down, ...
    assert (case.result.outcome, case.result.exit_code) == ("INTERRUPTED", 128 + number)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["signals_ignored"] == 2 and summary["cause"]["message"].startswith(sig)
    assert "2 more signal(s) came while the rig was being made safe" in case.out
    assert json.loads((tmp_path / "ticks.jsonl").read_text().splitlines()[-1])["type"] == "end"


def test_a_signal_during_the_halts_lift_does_not_stop_the_lift(reference, tmp_path):
    at = reference.phases["slide"]
    case = run_case(reference, "SIGINT", at, report_dir=tmp_path,
                    signals=tuple((at + 0.02 * k, signal.SIGTERM) for k in range(1, 12)))  # one every 20 ms
    check_invariants(case, reference)
    lifted = [e["t"] for e in case.world.truth()["events"] if e["event"] == "iron up" and e["t"] >= at]
    assert lifted and lifted[0] - at <= REACTION
    assert case.result.exit_code == 130  # the first signal decides


class SignalInSetup(Skill):
    """Sends this process SIGTERM from its setup (as an operator would, while a long setup runs)."""

    def setup(self, **kwargs):
        super().setup(**kwargs)
        os.kill(os.getpid(), signal.SIGTERM)

    def update(self):
        return Status.SUCCESS


def test_sigterm_during_setup_is_honoured_at_once(reference, tmp_path):
    """The drivers are up and the tree half set up when SIGTERM comes: nothing more is set up (no controller,
    whose reach grids take seconds), the drivers are shut down, the report says why, exit 143."""
    from .conftest import cheap_mission

    registry.register("SignalInSetup", SignalInSetup)
    try:
        world, truth, drivers = cheap_mission(reference, None, 0.0)
        drivers.extra.pop("controller")
        result = run_tree(TREE, drivers=drivers, out=io.StringIO(), report_dir=tmp_path,
                          substitutions={**SWEEP, **REPLAY, "Mission/run/iteration/record": "SignalInSetup"})
    finally:
        registry.unregister("SignalInSetup")
    assert (result.outcome, result.exit_code, result.ticks) == ("INTERRUPTED", 143, 0)
    assert "controller" not in drivers.extra  # setup stopped where the signal came
    assert all(d.state is State.FINALIZED for d in drivers.devices())
    assert json.loads((tmp_path / "summary.json").read_text())["cause"]["message"].startswith("SIGTERM")


def test_sigterm_while_the_world_is_built_exits_143_with_a_report(monkeypatch, tmp_path):
    built = Session._make_world

    def make_world(self, scenario):
        os.kill(os.getpid(), signal.SIGTERM)  # the handler interrupts setup here
        return built(self, scenario)

    monkeypatch.setattr(Session, "_make_world", make_world)
    out = io.StringIO()
    result = run_tree(TREE, scenario=SCENARIO, hardware="sim_direct", out=out, report_dir=tmp_path)
    assert (result.outcome, result.exit_code) == ("INTERRUPTED", 143)
    assert "INTERRUPTED during setup by SIGTERM (exit 143)" in out.getvalue()
    assert json.loads((tmp_path / "summary.json").read_text())["cause"]["message"].startswith("SIGTERM during setup")
