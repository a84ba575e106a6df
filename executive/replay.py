"""Replaying a tick log (``ironing replay FILE [--tick N]``): the tree as it stood at any tick, no hardware.

The tree is redrawn from the log's header (every behaviour with its parent)
and the statuses, feedback messages and blackboard writes of the records up
to the chosen one. Commands, as in the debugger: ``step [N]``, ``continue``,
``break PATH [on=STATUS]`` (stop at a tick where PATH changes, to STATUS),
``delete N``, ``breaks``, ``tick N`` (jump), ``tree``, ``bb [KEY]``,
``activity`` (the writes of the current tick), ``changes``, ``why``, ``quit``.
Blackboard values are the log's JSON renderings (arrays are summarised).
"""

from __future__ import annotations

import difflib
import shlex
from typing import IO, Iterable

import py_trees
from py_trees.common import ParallelPolicy, Status

from ._cli_util import PROMPT, command_lines
from .debugger import blackboard_lines, format_value
from .ticklog import LogData, apply_write
from .views import logged_view, why


class _StandIn(py_trees.behaviour.Behaviour):
    """A leaf that only carries a logged status."""

    def update(self) -> Status:
        return self.status


def skeleton(nodes: list[dict]) -> tuple[py_trees.behaviour.Behaviour, dict[str, py_trees.behaviour.Behaviour]]:
    """Stand-in py_trees behaviours with the logged tree's shape and names (for the unicode display)."""
    children: dict[str | None, list[dict]] = {}
    for entry in nodes:
        children.setdefault(entry["parent"], []).append(entry)
    by_path: dict[str, py_trees.behaviour.Behaviour] = {}

    def make(entry: dict) -> py_trees.behaviour.Behaviour:
        kids = [make(c) for c in children.get(entry["path"], [])]
        cls, name = entry["class"], entry["name"]
        if cls == "sequence":
            b = py_trees.composites.Sequence(name, memory=True, children=kids)
        elif cls == "selector":
            b = py_trees.composites.Selector(name, memory=True, children=kids)
        elif cls == "parallel":
            b = py_trees.composites.Parallel(name, policy=ParallelPolicy.SuccessOnAll(), children=kids)
        elif cls == "decorator" and len(kids) == 1:
            b = py_trees.decorators.PassThrough(name, kids[0])
        else:
            b = _StandIn(name)
        by_path[entry["path"]] = b
        return b

    roots = children.get(None, [])
    if not roots:
        raise ValueError("the log's header lists no root node")
    return make(roots[0]), by_path


class Replay:
    """Steps through a tick log's records; position -1 is before the first tick."""

    def __init__(self, log: LogData, out: IO[str]):
        self.log = log
        self.out = out
        self.records = log.records
        self.root, self.by_path = skeleton(log.header["nodes"])
        self.info = {e["path"]: e for e in log.header["nodes"]}
        self.yaml = log.header.get("yaml", [])
        self.breaks: dict[int, tuple[str, str | None]] = {}
        self._next_id = 1
        self.quit = False
        self.goto(-1)

    def say(self, text: str) -> None:
        self.out.write(text + "\n")

    # ------------------------------------------------------------ state
    def goto(self, index: int) -> None:
        """Replay records[0..index] from scratch."""
        self.statuses: dict[str, str] = {}
        self.messages: dict[str, str] = {}
        self.storage: dict = {}
        self.writes: list[tuple[dict, object, object]] = []  # this record's writes with (old, new) values
        self.index = -1
        for i in range(index + 1):
            self._apply(i)

    def _apply(self, i: int) -> None:
        record = self.records[i]
        for c in record["changes"]:
            self.statuses[c["path"]] = c["to"]
            self.messages[c["path"]] = c.get("msg", "")
        self.writes = [(w, *apply_write(self.storage, w)) for w in record["writes"]]
        self.index = i

    def index_of_tick(self, tick: int) -> int | None:
        for i, r in enumerate(self.records):
            if r["type"] == "tick" and r["tick"] == tick:
                return i
        return None

    def where(self) -> str:
        if self.index < 0:
            return "before the first tick"
        r = self.records[self.index]
        label = f"tick {r['tick']}" if r["type"] == "tick" else "halt"
        return f"{label} (t={r['time']:.2f}, root {r['status']})"

    # ------------------------------------------------------------ output
    def print_changes(self, record: dict) -> None:
        label = f"tick {record['tick']} t={record['time']:.2f}" if record["type"] == "tick" \
            else f"halt t={record['time']:.2f}"
        for c in record["changes"]:
            info = self.info.get(c["path"], {})
            if info.get("node") is None or info.get("trivial"):
                continue
            if c["to"] == "INVALID" and c["from"] != "RUNNING":
                continue
            note = " (halted)" if c["to"] == "INVALID" else ""
            msg = f": {c['msg']}" if c.get("msg") and c["to"] != "INVALID" else ""
            self.say(f"{label} {info['node']}: {c['from']} -> {c['to']}{note}{msg}")
        for e in record.get("errors", []):
            self.say(f"{label} {e['path']}: error in {e.get('phase', 'tick')}: {e['error']}")

    def tree_text(self) -> str:
        for path, b in self.by_path.items():
            b.status = Status[self.statuses.get(path, "INVALID")]
            b.feedback_message = self.messages.get(path, "") if b.status is not Status.INVALID else ""
        return py_trees.display.unicode_tree(self.root, show_status=True)

    # ------------------------------------------------------------ commands
    def run(self, commands: Iterable[str], echo: bool = False) -> int:
        for line in command_lines(commands):
            if echo:
                self.say(PROMPT + line)
            self.execute(line)
            if self.quit:
                break
        return 0

    def execute(self, line: str) -> None:
        try:
            words = shlex.split(line)
        except ValueError as e:
            self.say(f"error: {e}")
            return
        name, args = words[0], words[1:]
        name = {"s": "step", "c": "continue", "b": "break", "q": "quit", "exit": "quit"}.get(name, name)
        handler = getattr(self, f"do_{name}", None)
        if handler is None:
            self.say(f"unknown command {name!r}; commands: step continue break delete breaks tick tree bb "
                     "activity changes why quit")
            return
        handler(args)

    def _step(self) -> bool:
        """Apply the next record; False at the end of the log."""
        if self.index + 1 >= len(self.records):
            end = self.log.end
            self.say(f"end of the log: {end['outcome']} after {end['ticks']} tick(s)" if end
                     else "end of the log (the run did not finish: no end record)")
            return False
        self._apply(self.index + 1)
        self.print_changes(self.records[self.index])
        return True

    def _hits(self) -> bool:
        record = self.records[self.index]
        for bid, (path, on) in self.breaks.items():
            for c in record["changes"]:
                info = self.info.get(c["path"], {})
                if (c["path"] == path or info.get("node") == path) and (on is None or c["to"] == on):
                    self.say(f"breakpoint {bid}: {path} -> {c['to']} at {self.where()}")
                    return True
        return False

    def do_step(self, args: list[str]) -> None:
        try:
            n = int(args[0]) if args else 1
        except ValueError:
            self.say("usage: step [N]")
            return
        for _ in range(max(1, n)):
            if not self._step() or self._hits():
                return
        self.say(f"at {self.where()}")  # ticks without changes print nothing: say where the replay stands

    def do_continue(self, args: list[str]) -> None:
        while self._step():
            if self._hits():
                return

    def do_tick(self, args: list[str]) -> None:
        try:
            tick = int(args[0])
        except (IndexError, ValueError):
            self.say("usage: tick N")
            return
        index = -1 if tick == 0 else self.index_of_tick(tick)
        if index is None:
            self.say(f"no tick {tick} in the log (ticks 1..{self.last_tick()})")
            return
        self.goto(index)
        self.say(f"at {self.where()}")

    def last_tick(self) -> int:
        ticks = [r["tick"] for r in self.records if r["type"] == "tick"]
        return ticks[-1] if ticks else 0

    def do_break(self, args: list[str]) -> None:
        if not args:
            self.say("usage: break PATH [on=STATUS]")
            return
        path, on = args[0], None
        for arg in args[1:]:
            if arg.startswith("on=") and arg[3:].upper() in ("SUCCESS", "FAILURE", "RUNNING", "INVALID"):
                on = arg[3:].upper()
            elif arg not in ("pre", "post"):
                self.say(f"unknown breakpoint option {arg!r}: on=STATUS")
                return
        known = set(self.info) | {e.get("node") for e in self.info.values() if e.get("node")}
        if path not in known:
            close = difflib.get_close_matches(path, sorted(known), n=3)
            self.say(f"no node {path!r}" + (f"; did you mean {', '.join(close)}?" if close else ""))
            return
        self.breaks[self._next_id] = (path, on)
        self.say(f"breakpoint {self._next_id}: {path}" + (f" on={on}" if on else ""))
        self._next_id += 1

    def do_delete(self, args: list[str]) -> None:
        try:
            path, _ = self.breaks.pop(int(args[0]))
            self.say(f"deleted breakpoint {args[0]}: {path}")
        except (IndexError, ValueError, KeyError):
            self.say("usage: delete N")

    def do_breaks(self, args: list[str]) -> None:
        if not self.breaks:
            self.say("no breakpoints")
        for bid, (path, on) in self.breaks.items():
            self.say(f"breakpoint {bid}: {path}" + (f" on={on}" if on else ""))

    def do_tree(self, args: list[str]) -> None:
        self.say(f"at {self.where()}")
        self.out.write(self.tree_text() + "\n")

    def do_bb(self, args: list[str]) -> None:
        for line in blackboard_lines(self.storage, args[0] if args else None):
            self.say(line)

    def do_activity(self, args: list[str]) -> None:
        if self.index < 0 or not self.writes:
            self.say("no blackboard writes at this tick")
            return
        for w, old, new in self.writes:
            self.say(f"{w.get('op', 'WRITE')} {w['key']} by {w.get('by', '?')}: {format_value(old, 50)} -> "
                     f"{format_value(new, 50)}")

    def do_changes(self, args: list[str]) -> None:
        if self.index < 0:
            self.say("before the first tick")
            return
        for c in self.records[self.index]["changes"]:
            self.say(f"{c['path']}: {c['from']} -> {c['to']}" + (f": {c['msg']}" if c.get("msg") else ""))

    def do_why(self, args: list[str]) -> None:
        if not self.yaml:
            self.say("this log has no YAML node list")
            return
        for line in why(logged_view(self.yaml, self.statuses, self.messages)):
            self.say(line)

    def do_quit(self, args: list[str]) -> None:
        self.quit = True
