"""Halting the ironing mission while the hot iron slides: the iron is lifted before the drivers shut down.

Checked against the simulated world's ground truth (not the tree's beliefs), for
a signal through :func:`executive.runner.run_tree` and for ``quit`` in the
debugger. The long-wrinkle scenario reaches its first slide within ~10 s of sim time.
"""

from __future__ import annotations

import io
import json
import os
import signal
from pathlib import Path

import pytest

from executive.debugger import Debugger
from executive.runner import Session, run_tree

ROOT = Path(__file__).resolve().parents[2]
TREE = ROOT / "trees" / "ironing.yaml"
LONG_WRINKLE = ROOT / "tests" / "scenarios" / "long_wrinkle.yaml"


def sliding(world) -> bool:
    c = world.iron_contact()
    return c.pressed and c.speed > 0.005


@pytest.fixture
def watched(monkeypatch):
    """The run's world (``seen["world"]``) and the iron's contact when the drivers are about to shut down.

    A callable put in ``seen["on_world"]`` is called with the world as soon as it exists.
    """
    seen: dict = {}
    make_world, close = Session._make_world, Session.close

    def _make_world(self, scenario):
        seen["world"] = world = make_world(self, scenario)
        if "on_world" in seen:
            seen["on_world"](world)
        return world

    def _close(self, outcome, show_summary=True):
        seen["contact_at_shutdown"] = self.world.iron_contact()
        return close(self, outcome, show_summary)

    monkeypatch.setattr(Session, "_make_world", _make_world)
    monkeypatch.setattr(Session, "close", _close)
    return seen


def lifted_within(world, since: float, limit: float = 0.5) -> bool:
    ups = [e["t"] for e in world.truth()["events"] if e["event"] == "iron up" and e["t"] >= since]
    return bool(ups) and ups[0] - since <= limit


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_mid_slide_lifts_the_iron_then_exits_130_or_143(watched, sig, tmp_path):
    fired: dict = {}

    def interrupt_when_sliding(world):
        def listener(t):
            if "t" not in fired and sliding(world):
                fired["t"] = t
                os.kill(os.getpid(), sig)
        world.clock.subscribe(listener)

    watched["on_world"] = interrupt_when_sliding
    out = io.StringIO()
    result = run_tree(TREE, scenario=LONG_WRINKLE, fast=True, out=out, report_dir=tmp_path)
    world = watched["world"]
    assert "t" in fired, "the mission never slid the iron"
    assert (result.outcome, result.exit_code) == ("INTERRUPTED", 128 + sig)
    contact = watched["contact_at_shutdown"]
    assert not contact.touching, f"the iron was on the cloth when the drivers shut down: {contact}"
    assert lifted_within(world, fired["t"])
    assert not world.scorch_marks()
    assert "the robot's motion ended" in out.getvalue()
    # stopped in the first iteration: the report still says what the cloth went through
    truth = json.loads((tmp_path / "summary.json").read_text())["ground_truth"]
    assert truth["iron_contacts"] >= 1 and truth["scorch_marks"] == [] and len(truth["wrinkles_left"]) >= 1


def test_quitting_the_debugger_mid_slide_lifts_the_iron_before_shutdown(watched):
    out = io.StringIO()
    session = Session(TREE, scenario=LONG_WRINKLE, fast=True, out=out, activity=True)
    session.start()
    world = watched["world"]
    debugger = Debugger(session, out)
    for line in ["break Mission/run/iteration/act/iron/execute", "continue", "delete 1", "tree", "bb", "why"]:
        debugger.execute(line)
    assert "breakpoint 1: before Mission/run/iteration/act/iron/execute" in out.getvalue()
    for _ in range(200):  # step until the iron slides on the cloth
        if sliding(world):
            break
        debugger.execute("step")
    assert sliding(world), "the iron never slid"
    t_quit = session.clock.now()
    debugger.execute("quit")
    result = session.close("QUIT")
    assert debugger.quit and result.exit_code == 1
    assert not watched["contact_at_shutdown"].touching
    assert lifted_within(world, t_quit)
    text = out.getvalue()
    assert "halted the tree" in text
    assert "Mission/run/iteration/act/iron/execute: RUNNING -> INVALID (halted)" in text
