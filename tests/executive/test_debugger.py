"""The debugger driven by a script, and replay reproducing a run's statuses."""

from __future__ import annotations

import io

import pytest
from py_trees.common import Status

from executive.debugger import Debugger, parse_break
from executive.replay import Replay
from executive.runner import Session
from executive.ticklog import read_log

TREE = """
trees:
  main:
    root:
      type: sequence
      memory: true
      children:
        - {type: SetValue, name: init, ports: {value: 2, key: "{n}"}}
        - {type: subtree, name: work, tree: Work, ports: {count: "{n}"}}
  Work:
    ports:
      count: {direction: in, type: int}
    root:
      type: sequence
      memory: true
      children:
        - {type: Wait, name: settle, ports: {seconds: 0.2}}
        - {type: Recorder, name: rec, ports: {ticks: 2}}
        - {type: condition, name: enough, check: {key: count, op: ">=", value: 5}}
"""


@pytest.fixture
def session(tree_file, none_profile, tmp_path):
    made = []

    def make(text=TREE, **kw):
        out = io.StringIO()
        s = Session(tree_file(text), hardware=none_profile, out=out, activity=True, **kw)
        s.start()
        made.append(s)
        return s, out
    yield make


def script(session, commands: str) -> tuple[Debugger, str]:
    s, out = session
    d = Debugger(s, out)
    d.run(commands.strip().splitlines(), echo=True)
    return d, out.getvalue()


def test_breakpoint_step_bb_and_quit(session):
    s, out = session()
    d, text = script((s, out), """
break main/work/rec
continue
bb
step
bb /main/work
tree
quit
""")
    assert "breakpoint 1: before main/work/rec" in text
    assert "breakpoint 1: before main/work/rec (tick 3, t=0.20)" in text
    # stopped before rec's first tick: the remapped key is at the root, the instance has nothing yet
    bb_first = text.split("(ironing) bb\n", 1)[1].split("(ironing)", 1)[0]
    assert bb_first.strip().splitlines() == ["/n = 2"]
    assert "tick 3 t=0.20 main/work/rec: INVALID -> RUNNING\nafter tick 3: main RUNNING (the clock is at 0.30 s)\n" in text
    assert "(ironing) bb /main/work\n/main/work/seen = 1\n" in text
    # the tree by path, during the tick in progress: no stale feedback, a legend
    assert "after tick 3, t=0.30\n" in text and "  [*] main/work/rec  Recorder" in text
    assert "[*] main/work  subtree Work: sequence" in text and "[ ] main/work/enough  condition\n" in text
    assert "● " in text and "[*] running" in text
    assert "halt t=0.30 main/work/rec: RUNNING -> INVALID (halted)" in text
    assert s.built.by_path["main/work/rec"].inner.calls == ["initialise", "terminate(INVALID)"]
    assert d.exit_code() == 1


def test_post_breakpoint_on_status_why_set_and_activity(session):
    s, out = session()
    d, text = script((s, out), """
break main/work/enough on=FAILURE
continue
why
activity
set n 7
continue
""")
    assert "breakpoint 1: after main/work/enough on=FAILURE (tick 4, t=0.30): FAILURE" in text
    why = text.split("(ironing) why\n", 1)[1].split("(ironing)", 1)[0].splitlines()
    assert why == ["main [sequence] RUNNING",
                   "  main/work [subtree Work: sequence] RUNNING",
                   "    main/work/enough [condition] FAILURE: count >= 5 (is 2): false"]
    assert "READ /n by main/work/enough (2)" in text
    assert "/n = 7" in text
    # the tree was still in tick 4; continuing finishes that tick (FAILURE) - set came too late for it
    assert "the tree finished: FAILURE after 4 tick(s)" in text
    assert d.exit_code() == 1


def test_set_changes_the_outcome_and_breaks_delete(session):
    s, out = session()
    d, text = script((s, out), """
break main/work/rec post
breaks
step 3
set n 9
delete 1
breaks
continue
step
""")
    assert "breakpoint 1: after main/work/rec (tick 3, t=0.20): RUNNING" in text
    assert "deleted breakpoint 1: after main/work/rec" in text and "no breakpoints" in text
    assert "the tree finished: SUCCESS after 4 tick(s)" in text
    assert "the tree has finished (SUCCESS); restart, or quit to exit" in text
    assert d.exit_code() == 0


def test_bad_commands_get_one_line_answers(session):
    s, out = session()
    _, text = script((s, out), """
brake main
break main/wrok/rec
break main/work/rec on=MAYBE
step zero
delete 4
""")
    assert "unknown command 'brake'; did you mean break?" in text
    assert "no node 'main/wrok/rec'; did you mean main/work/rec" in text
    assert "on= takes SUCCESS, FAILURE or RUNNING" in text
    assert "usage: step [N]" in text and "usage: delete [N...]" in text
    assert "Traceback" not in text


def test_parse_break():
    assert parse_break(["a/b"]) == ("a/b", "pre", None, "")
    assert parse_break(["a/b", "post"]) == ("a/b", "post", None, "")
    assert parse_break(["a/b", "on=failure"]) == ("a/b", "post", Status.FAILURE, "")
    assert parse_break(["a/b", "if", "@n", ">", "2"]) == ("a/b", "pre", None, "@n > 2")
    with pytest.raises(ValueError):
        parse_break(["a/b", "later"])


def test_replay_reproduces_the_statuses_of_a_run(tree_file, none_profile, tmp_path):
    """Record every behaviour's status after every tick of the demo; replay must give the same at each tick."""
    log = tmp_path / "demo.jsonl"
    s = Session("trees/demo.yaml", hardware=None, out=io.StringIO(), log_path=log)
    s.start()
    seen = []
    while True:
        record = s.tick()
        seen.append({s.built.path_of(b): b.status.name for b in s.built.behaviours})
        if record.status is not Status.RUNNING:
            break
        s.pace()
    s.close(record.status.name)
    replay = Replay(read_log(log), io.StringIO())
    assert len(seen) == 39
    for tick, expected in enumerate(seen, start=1):
        replay.goto(replay.index_of_tick(tick))
        replayed = {path: replay.statuses.get(path, "INVALID") for path in expected}
        assert replayed == expected, f"tick {tick}"


def test_replay_commands(tmp_path, tree_file, none_profile):
    from executive.runner import run_tree
    log = tmp_path / "run.jsonl"
    run_tree(tree_file(TREE), hardware=none_profile, log_path=log, out=io.StringIO())
    out = io.StringIO()
    r = Replay(read_log(log), out)
    r.run("""
break main/work/rec on=SUCCESS
continue
bb
activity
why
tree
tick 1
changes
tick 99
continue
continue
""".strip().splitlines(), echo=True)
    text = out.getvalue()
    assert "breakpoint 1: main/work/rec -> SUCCESS at tick 4 (t=0.30, root FAILURE)" in text
    assert "/main/work/seen = 2\n/n = 2" in text
    assert "WRITE /main/work/seen by main/work/rec: 1 -> 2" in text
    assert "    main/work/enough [condition] FAILURE: count >= 5 (is 2): false" in text
    assert "[✕] main/work/enough  condition: count >= 5 (is 2): false" in text
    assert "main/init: INVALID -> SUCCESS" in text
    assert "no tick 99 in the log (ticks 1..4)" in text
    assert "end of the log: FAILURE after 4 tick(s)" in text


def test_why_in_the_middle_of_the_first_tick(session):
    s, out = session()
    _, text = script((s, out), """
why
break main/work/settle post
step
why
""")
    assert "(ironing) why\nmain has not run yet (or was halted)\n" in text
    last_why = text.rsplit("(ironing) why\n", 1)[1].splitlines()[:3]
    assert last_why == ["main [sequence] starting (first tick in progress)",
                        "  main/work [subtree Work: sequence] starting (first tick in progress)",
                        "    main/work/settle [Wait] RUNNING: 0.20 s left"]
