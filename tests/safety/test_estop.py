"""After an e-stop: the mission ends, nothing moves by itself, and the operator's reset then lift gets the iron off.

On the fault matrix's mission (``conftest.py``), an e-stop mid-press leaves the iron on the cloth, cold. The
run says so and what to do; the operator's ``reset`` (at ``ironing run``'s prompt on a terminal, in the
debugger, or ``run_tree(operator=...)``) waits for the release, resets the robot and lifts the iron.
"""

from __future__ import annotations

import io
import json
import os
import pty
import select
import subprocess
import sys
import time

from executive.debugger import Debugger
from executive.runner import Session

from .conftest import REPLAY, ROOT, SCENARIO, SWEEP, TREE, cheap_mission, check_invariants, run_case

ESTOP_2S = {"device": "robot", "kind": "estop", "for_s": 2.0}


def test_the_operator_resets_after_the_release_then_the_iron_is_lifted(reference, tmp_path):
    at = reference.phases["press"]
    case = run_case(reference, "estop_held", at, operator=["reset"], fault=ESTOP_2S, report_dir=tmp_path)
    log = [json.loads(line) for line in (tmp_path / "ticks.jsonl").read_text().splitlines()]
    assert log[-1]["type"] == "end" and log[-1]["exit_code"] == 3 and log[-1]["cause"]["kind"] == "estop"
    assert any(r["type"] == "halt" and any(e["phase"] == "guard" and "e-stop" in e["error"] for e in r["errors"])
               for r in log)  # the tick log names the e-stop where it stopped the tree
    assert json.loads((tmp_path / "summary.json").read_text())["cause"]["device"] == "robot"
    world, out = case.world, case.out
    assert (case.result.outcome, case.result.exit_code) == ("ESTOP", 3)
    assert "THE IRON IS ON THE CLOTH" in out and "release the e-stop, then reset the robot" in out
    assert "waiting for the e-stop's release" in out and "the iron is off the cloth" in out
    assert case.result.summary["operator"] == "reset, iron lifted"
    events = [(e["event"], round(e["t"], 2)) for e in world.truth()["events"]
              if e["event"] in ("e-stop", "e-stop released", "robot reset", "iron up")]
    names = [e for e, _ in events]
    assert names[-4:] == ["e-stop", "e-stop released", "robot reset", "iron up"], events
    reset_at, up_at = events[-2][1], events[-1][1]
    assert up_at - reset_at <= 0.5  # hot again only from the reset, and off the cloth right after
    assert not world.iron_contact().touching and not world.robot_stopped
    assert world.truth()["scorch_marks"] == []


def test_a_held_estop_is_never_reset_and_the_iron_stays_cold(reference):
    case = run_case(reference, "estop_held", reference.phases["slide"], operator=["reset", "quit"])
    check_invariants(case, reference)  # no motion, the heater off, throughout
    assert "reset refused" in case.out and "still engaged" in case.out
    assert case.result.summary["operator"] == "left the iron on the cloth"
    assert case.world.iron_contact().touching and not case.world.iron_hot


def test_without_a_terminal_the_run_says_what_to_do_and_ends(reference):
    case = run_case(reference, "estop_short", reference.phases["press"])
    assert "this run cannot wait for the operator" in case.out
    assert "to lift it: release the e-stop, then reset the robot and lift the iron" in case.out
    assert case.world.robot_stopped and not case.world.iron_hot  # released 50 ms later: still stopped, still cold


def test_the_debugger_stops_on_an_estop_and_its_reset_lifts_the_iron(reference):
    at = reference.phases["press"]
    world, truth, drivers = cheap_mission(reference, ESTOP_2S, at)
    out = io.StringIO()
    session = Session(TREE, drivers=drivers, out=out, substitutions={**SWEEP, **REPLAY}, activity=True)
    session.start()
    debugger = Debugger(session, out)
    debugger.execute("continue")
    text = out.getvalue()
    assert "E-STOP" in text and "the tree has finished (ESTOP); `reset` lifts the iron" in text
    assert world.iron_contact().touching and not world.iron_hot
    debugger.execute("step")  # refused: nothing moves
    assert world.iron_contact().touching
    debugger.execute("reset")
    assert "the iron is off the cloth" in out.getvalue() and not world.iron_contact().touching
    debugger.execute("quit")
    assert debugger.exit_code() == 3 and session.close("ESTOP").exit_code == 3


def test_ironing_run_on_a_terminal_offers_the_reset_at_an_estop_prompt(tmp_path):
    """The real command line, on a pseudo-terminal: short_wrinkle with an e-stop mid-press (sim_direct)."""
    scenario = tmp_path / "estop.yaml"
    scenario.write_text((ROOT / "tests" / "scenarios" / "short_wrinkle.yaml").read_text() +
                        "faults:\n  - {device: robot, kind: estop, at_s: 5.75, for_s: 1.0}\n")  # mid-press (5.2-6.3 s)
    subs = tmp_path / "subs.yaml"
    subs.write_text("format: ironing-substitutions/1\nsubstitute:\n"
                    "  Mission/run/iteration/scan/sweep: {type: MountSweep, ports: {frames: 4}}\n")
    leader, follower = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "executive.cli", "run", str(TREE), "--fast", "--hardware",
                             "sim_direct", "--scenario", str(scenario), "--substitutions", str(subs)],
                            cwd=ROOT, stdin=follower, stdout=follower, stderr=follower, env=os.environ.copy())
    os.close(follower)
    seen = b""
    deadline = time.monotonic() + 300
    try:
        while b"e-stop> " not in seen and time.monotonic() < deadline:
            if select.select([leader], [], [], 1.0)[0]:
                try:
                    seen += os.read(leader, 65536)
                except OSError:  # the process ended and closed the terminal
                    break
        assert b"e-stop> " in seen, seen[-2000:].decode(errors="replace")
        os.write(leader, b"reset\n")
        while proc.poll() is None and time.monotonic() < deadline:
            if select.select([leader], [], [], 1.0)[0]:
                try:
                    seen += os.read(leader, 65536)
                except OSError:
                    break
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
        os.close(leader)
    text = seen.decode(errors="replace")
    assert proc.returncode == 3, text[-2000:]
    assert "THE IRON IS ON THE CLOTH" in text and "the iron is off the cloth" in text
    assert "(exit 3): robot: e-stop" in text and "Traceback" not in text


def test_an_estop_mid_grasp_sends_the_gripper_nothing(reference):
    case = run_case(reference, "estop_held", reference.phases["grasp"])
    check_invariants(case, reference)
    assert not [e for e in case.result.errors if e["phase"] == "terminate" and e["path"].endswith("pull/execute")]
    assert case.truth.samples[-1].grippers == case.truth.after(case.at)[0].grippers  # still closed on the cloth
