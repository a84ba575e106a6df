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
    assert "usage: step [N] (N >= 1)" in lines and "no node 'nope'; see `tree`" in lines
    assert "error: No closing quotation" in lines
    first = lines.index("(ironing) continue")
    assert [line for line in lines[first:] if not line.startswith("tick ")][:4] == [
        "(ironing) continue", "the tree finished: SUCCESS after 39 tick(s)",
        "(ironing) continue", "the tree has finished (SUCCESS); quit to exit"]
    assert lines[-1] == "main: SUCCESS after 39 tick(s), 3.80 s sim time, " + lines[-1].split("sim time, ")[1]
