"""The debugger as gdb and pdb users expect it: breakpoints by type/name/pattern/condition, watchpoints, finish,
bt, p, @keys, an empty line that repeats, restart, completion, Ctrl-C back to the prompt; replay likewise."""

from __future__ import annotations

import io
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from executive.debugger import Debugger
from executive.replay import Replay
from executive.runner import Session, run_tree
from executive.ticklog import read_log

ROOT = Path(__file__).resolve().parents[2]
TREE = """
trees:
  main:
    root:
      type: selector
      memory: true
      children:
        - type: sequence
          name: run
          memory: true
          children:
            - {type: SetValue, name: init, ports: {value: 0, key: "{@count}"}}
            - type: subtree
              name: loop
              tree: Step
              repeat: 3
            - {type: Fail, name: broken, ports: {message: "lamp 2 is dead"}}
        - {type: Fail, name: safe_stop, ports: {message: "stopped safely"}}
  Step:
    root:
      type: sequence
      memory: true
      children:
        - {type: Wait, name: settle, ports: {seconds: 0.3}}
        - {type: Increment, name: bump, ports: {value: "{@count}", result: "{@count}"}}
"""


@pytest.fixture
def debugger(tree_file, none_profile):
    path = tree_file(TREE)

    def session():
        s = Session(path, hardware=none_profile, out=io.StringIO(), activity=True)
        s.start()
        return s

    d = Debugger(session(), io.StringIO(), restart=session)
    yield d
    d.do_quit([])


def test_breakpoints_by_type_name_pattern_and_condition(debugger):
    d = debugger
    assert "breakpoint 1: before Increment (main/run/loop/bump)" in d.command("break Increment")
    text = d.command("break Fail")
    assert "before Fail (2 node(s))" in text and "main/run/broken" in text and "main/safe_stop" in text
    d.command("delete")
    assert "main/run/loop/bump" in d.command("break bump if @count >= 2")
    text = d.command("continue")
    assert "breakpoint 3: before main/run/loop/bump (tick " in text and "[/count >= 2 (is 2): true]" in text
    assert d.command("p @count").strip() == "@count = 2"
    d.command("delete")
    assert "breakpoint 4: before */settle (main/run/loop/settle)" in d.command("break */settle")
    assert "no node 'nothing_like_this'" in d.command("break nothing_like_this")


def test_watch_finish_bt_set_and_repeat(debugger):
    d = debugger
    assert "watchpoint 1: watch /count (now (unset))" in d.command("watch @count")
    text = d.command("continue")
    assert "watchpoint 1: /count: (unset) -> 0 after main/run/init (tick 1, t=0.00)" in text
    text = d.command("continue")
    assert "watchpoint 1: /count: 0 -> 1 after main/run/loop/bump" in text
    d.command("delete 1")
    d.command("step")  # the end of the tick the watchpoint stopped in
    d.command("step")  # the next iteration's settle starts
    bt = d.command("bt").splitlines()
    assert bt[1:3] == ["#0 main [selector] RUNNING", "#1 main/run [sequence] RUNNING"]
    assert bt[3].startswith("#2 main/run/loop [subtree Step: sequence] RUNNING")
    assert bt[4].startswith("#3 main/run/loop/settle [Wait] RUNNING: ")
    text = d.command("finish")
    assert "run until main/run/loop/settle ends" in text and "main/run/loop/settle ended SUCCESS" in text
    assert d.command("set @count 5").strip() == "/count = 5"
    assert d.command("bb @count").strip() == "/count = 5"
    after = d.command("step")
    again = d.command("")  # an empty line repeats step
    assert after.startswith("after tick") and again.startswith("after tick") and again != after
    assert d.command("tree main/run/loop 0").splitlines()[1].startswith(" [")
    assert "... 2 child node(s)" in d.command("tree main/run/loop 0")


def test_restart_keeps_breakpoints_and_why_names_the_first_failure(debugger):
    d = debugger
    d.command("break broken post")
    d.command("continue")
    d.command("continue")
    why = d.command("why").splitlines()
    assert why[0] == "main [selector] FAILURE"
    assert "(then tried, and failed too: main/safe_stop)" in why[1]
    assert why[-1].strip() == "main/run/broken [Fail] FAILURE: lamp 2 is dead"
    text = d.command("restart")
    assert "restarted: tick 0" in text and "1 breakpoint(s) kept" in text
    assert "breakpoint 1: after main/run/broken" in d.command("continue")


def test_help_completion_and_programmatic_use(debugger):
    d = debugger
    assert "finish" in d.command("help") and d.command("h watch").startswith("watch KEY")
    assert d.complete("fi") == ["finish "]
    assert d.complete("break main/run/lo") == ["main/run/loop", "main/run/loop/"]
    assert d.complete("p @co") == []  # keys appear once written
    d.command("step")
    assert d.complete("p @co") == ["@count"]
    assert d.command("frobnicate").strip() == "unknown command 'frobnicate'; try help"


def test_ctrl_c_stops_a_continue_and_returns_to_the_prompt(tmp_path):
    tree = tmp_path / "forever.yaml"
    tree.write_text("format: ironing-tree/1\nhardware: none\ntrees:\n  main:\n    root: {type: Running}\n")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    proc = subprocess.Popen([sys.executable, "-m", "executive.cli", "debug", str(tree), "--rate", "50"], cwd=ROOT,
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    proc.stdin.write("continue\n")
    proc.stdin.flush()
    for line in proc.stdout:
        if line.startswith("(ironing) continue"):
            break
    import time

    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    rest = proc.stdout.readline()
    while rest.startswith("tick "):  # the ticks' own status lines
        rest = proc.stdout.readline()
    assert rest.startswith("paused after tick "), rest
    out, err = proc.communicate("bt\nquit\n", timeout=30)
    assert proc.returncode == 1, err  # quit, not 130: the session went on after the Ctrl-C
    assert "#0 main [Running] RUNNING" in out and "halted the tree" in out


def test_replay_shows_live_feedback_and_names_the_first_failure(tmp_path, tree_file, none_profile):
    log = tmp_path / "run.jsonl"
    run_tree(tree_file(TREE), hardware=none_profile, log_path=log, out=io.StringIO())
    r = Replay(read_log(log), io.StringIO())
    r.goto(r.index_of_tick(2))
    assert "[*] main/run/loop/settle  Wait: 0.20 s left" in r.command("tree")  # not tick 1's "0.30 s left"
    r.goto(len(r.records) - 1)
    why = r.command("why").splitlines()
    assert why[-1].strip() == "main/run/broken [Fail] FAILURE: lamp 2 is dead"
    assert "tick N" in r.command("help") and r.command("p @count").strip() == "/count = 3"


def test_at_a_terminal_tab_completes_an_empty_line_repeats_ctrl_c_reprompts_and_history_is_kept(tmp_path):
    import pty
    import select
    import time

    history = tmp_path / "history"
    env = dict(os.environ, IRONING_HISTORY=str(history), TERM="dumb")
    pid, fd = pty.fork()
    if pid == 0:  # the child: a real terminal on its stdin
        os.chdir(ROOT)
        os.execve(sys.executable, [sys.executable, "-m", "executive.cli", "debug", "trees/demo.yaml", "--fast"], env)

    def answer(keys: bytes, within: float = 60) -> str:
        if keys:
            os.write(fd, keys)
        out, end = b"", time.monotonic() + within
        while time.monotonic() < end and not out.endswith(b"(ironing) "):
            if select.select([fd], [], [], 0.2)[0]:
                try:
                    out += os.read(fd, 65536)
                except OSError:
                    break
        return out.decode(errors="replace")

    def ended(within: float):
        end = time.monotonic() + within
        while time.monotonic() < end:
            done, status = os.waitpid(pid, os.WNOHANG)
            if done:
                return status
            time.sleep(0.05)
        return None

    def interrupt_at_prompt() -> str:
        # CPython's readline writes the prompt, then waits for a key in select(): a SIGINT in between is
        # handled only at the next key (seen once, on a loaded machine); a user then presses Ctrl-C again
        for _ in range(5):
            out = answer(b"\x03", within=10)
            if out:
                return out
        return ""

    status = None
    try:
        # the first prompt comes after the imports, which took over a minute on a loaded 2-core machine
        assert "Tab completes" in answer(b"", within=300)
        assert "finish \r\nnothing is running" in answer(b"fin\t\n")
        assert "after tick 1:" in answer(b"step\n")
        assert "after tick 2:" in answer(b"\n")  # the empty line repeated step
        assert "^C (quit or Ctrl-D to end the session)" in interrupt_at_prompt()
        assert "main/iteration/scan/home/slow_home [Wait] RUNNING" in answer(b"bt\n")
        os.write(fd, b"quit\n")
        status = ended(60)
    finally:
        if status is None:  # a failed step: the session still waits at its prompt, never for the test's end
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
        os.close(fd)
    assert status is not None, "the session did not end within 60 s of quit"
    assert os.waitstatus_to_exitcode(status) == 1
    assert history.read_text().split() == ["finish", "step", "bt", "quit"]
