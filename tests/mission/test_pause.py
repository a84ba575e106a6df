"""Pausing the mission (SIGUSR1, or the debugger on a real-time clock) lifts the iron; resuming finishes the job."""

from __future__ import annotations

import io
from pathlib import Path

from executive import runner
from executive.signals import RunSignals

ROOT = Path(__file__).resolve().parents[2]


def test_a_pause_mid_press_lifts_the_iron_and_the_mission_resumes(monkeypatch):
    session = runner.Session(ROOT / "trees" / "ironing.yaml", scenario=ROOT / "tests" / "scenarios" / "short_wrinkle.yaml",
                             hardware="sim_direct", fast=True, out=io.StringIO())
    signals = RunSignals()
    world, clock = session.world, session.clock
    seen = {}

    def operator(t: float) -> None:
        """Pauses on the first press, watches the iron leave the cloth, resumes 2 s later."""
        contact = world.iron_contact()
        if "paused_at" not in seen and contact.pressed:
            seen["paused_at"] = t
            signals.paused = True
        elif "paused_at" in seen and "lifted_at" not in seen and not contact.touching:
            seen["lifted_at"] = t
        elif "lifted_at" in seen and signals.paused and t - seen["paused_at"] >= 2.0:
            signals.paused = False

    clock.subscribe(operator)
    session.start()
    outcome = runner._loop(session, signals, max_ticks=5000)
    result = session.close(outcome, show_summary=False)
    assert "paused at" in session.out.getvalue() and "resumed at" in session.out.getvalue()
    assert seen["lifted_at"] - seen["paused_at"] <= 0.5
    assert result.exit_code == 0
    assert world.remaining_wrinkles(0.001) == []
    assert world.truth()["scorch_marks"] == []
