"""A scripted ``ironing debug`` session as a user types it (through a pipe), on the demo tree."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def debug(script: str, *options: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "executive.cli", "debug", "trees/demo.yaml", "--fast", *options],
                          cwd=ROOT, input=script, capture_output=True, text=True, timeout=60)


def test_continue_to_the_end_says_so_once_and_bad_commands_get_one_line_each():
    done = debug("set /a [1,\nstep x\nbreak nope\n\"open\ncontinue\ncontinue\nquit\n")
    lines = done.stdout.splitlines()
    assert done.returncode == 0 and done.stderr == ""
    assert "(ironing) set /a [1," in lines
    said = lines[lines.index("(ironing) set /a [1,") + 1]
    assert said.startswith("cannot read the value as YAML: while parsing a flow node")  # one line, not four
    assert "usage: step [N] (N >= 1)" in lines and "no node 'nope'; see `tree` (a path, a type, a name or a pattern)" in lines
    assert "error: No closing quotation" in lines
    first = lines.index("(ironing) continue")
    assert [line for line in lines[first:] if not line.startswith("tick ")][:4] == [
        "(ironing) continue", "the tree finished: SUCCESS after 39 tick(s)",
        "(ironing) continue", "the tree has finished (SUCCESS); restart, or quit to exit"]
    assert lines[-1] == "main: SUCCESS after 39 tick(s), 3.80 s sim time, " + lines[-1].split("sim time, ")[1]


def test_the_mission_debug_session_of_the_docs_through_a_pipe():
    script = ("break Mission/run/iteration/act/iron/execute\ncontinue\ntree\nbb\nstep 5\nwhy\nquit\n")
    done = subprocess.run([sys.executable, "-m", "executive.cli", "debug", "trees/ironing.yaml", "--fast",
                           "--scenario", "tests/scenarios/long_wrinkle.yaml"],
                          cwd=ROOT, input=script, capture_output=True, text=True, timeout=120)
    lines = done.stdout.splitlines()
    assert done.returncode == 1 and done.stderr == ""
    assert "breakpoint 1: before Mission/run/iteration/act/iron/execute (tick 67, t=6.67)" in lines
    assert "tick 67 in progress, stopped before Mission/run/iteration/act/iron/execute, t=6.67" in lines
    assert any(line.startswith("→") and "[ ] Mission/run/iteration/act/iron/execute  ExecuteIron" in line
               for line in lines)  # tree: stopped before it ticks
    assert any(line.startswith("/Mission/run/iteration/iron_count = 1") for line in lines)  # bb
    at = lines.index("(ironing) why")
    assert lines[at + 1] == "Mission [selector] RUNNING"
    assert lines[at + 6].strip().startswith("Mission/run/iteration/act/iron/execute [ExecuteIron] RUNNING: iron wrinkle")
    quit_at = lines.index("(ironing) quit")
    assert "halt t=6.77 Mission/run/iteration/act/iron/execute: RUNNING -> INVALID (halted)" in lines[quit_at:]
    assert "halted the tree" in lines[quit_at:]
    assert lines[-1].startswith("Mission: QUIT after 67 tick(s)")
