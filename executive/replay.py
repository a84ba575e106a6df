"""Replaying a tick log (``ironing replay FILE [--tick N]``): the tree as it stood at any tick, no hardware.

The tree is redrawn from the log's header (every behaviour with its parent)
and the statuses, feedback messages and blackboard writes of the records up
to the chosen one. The commands are the debugger's where they make sense
(``help`` lists them, from :data:`COMMANDS`); blackboard values are the log's
JSON renderings (large arrays are summarised).
"""

from __future__ import annotations

import difflib
from typing import IO, Iterable

from .prompt import (LEGEND, PROMPT, CommandSet, Completer, Shell, absolute_key, blackboard_lines, command_lines,
                     compact, split, tree_args, tree_lines)
from .ticklog import LogData, apply_write
from .views import backtrace, logged_view, why

COMMANDS = CommandSet()


class Replay(Shell):
    """Steps through a tick log's records; position -1 is before the first tick."""

    commands = COMMANDS

    def __init__(self, log: LogData, out: IO[str]):
        self.log = log
        self.out = out
        self.records = log.records
        self.info = {e["path"]: e for e in log.header["nodes"]}
        self.yaml = log.header.get("yaml", [])
        self.breaks: dict[int, tuple[str, str | None]] = {}
        self._next_id = 1
        self.quit = False
        self.goto(-1)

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
        for f in record.get("feedback", []):
            self.messages[f["path"]] = f["msg"]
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

    def view(self):
        return logged_view(self.yaml, self.statuses, self.messages) if self.yaml else None

    def completer(self) -> Completer:
        return Completer(COMMANDS, lambda: [e["path"] for e in self.yaml] or list(self.info),
                         lambda: list(self.storage))

    # ------------------------------------------------------------ commands
    def run(self, commands: Iterable[str], echo: bool = False, repeat: bool = False) -> int:
        for line in command_lines(commands, repeat=repeat):
            if echo:
                self.say(PROMPT + line)
            self.execute(line)
            if self.quit:
                break
        return 0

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

    @COMMANDS.add("step", "step [N]", "apply the next N records (default 1), printing their changes",
                  aliases=("s", "next", "n"), repeatable=True)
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

    @COMMANDS.add("continue", "continue", "apply records until a breakpoint or the end of the log",
                  aliases=("c", "cont"), repeatable=True)
    def do_continue(self, args: list[str]) -> None:
        while self._step():
            if self._hits():
                return

    @COMMANDS.add("tick", "tick N", "jump to the state after tick N (0: before the first)", aliases=())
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

    @COMMANDS.add("break", "break PATH [on=STATUS]", "stop at a record where PATH changes (to STATUS)",
                  aliases=("b",))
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

    @COMMANDS.add("delete", "delete [N...]", "remove breakpoints N (all without N)", aliases=("d",))
    def do_delete(self, args: list[str]) -> None:
        try:
            for i in [int(a) for a in args] if args else list(self.breaks):
                path, _ = self.breaks.pop(i)
                self.say(f"deleted breakpoint {i}: {path}")
        except (ValueError, KeyError):
            self.say("usage: delete [N...]")

    @COMMANDS.add("breaks", "breaks", "list the breakpoints", aliases=("info",))
    def do_breaks(self, args: list[str]) -> None:
        if not self.breaks:
            self.say("no breakpoints")
        for bid, (path, on) in self.breaks.items():
            self.say(f"breakpoint {bid}: {path}" + (f" on={on}" if on else ""))

    @COMMANDS.add("tree", "tree [PATH] [DEPTH]", "the tree by path as it stood, with statuses and feedback")
    def do_tree(self, args: list[str]) -> None:
        try:
            below, depth = tree_args(args)
        except ValueError as e:
            self.say(str(e))
            return
        self.say(f"at {self.where()}")
        view = self.view()
        if view is None:
            self.say("this log has no YAML node list")
            return
        marks = {path: "●" for path, _ in self.breaks.values()}
        for line in tree_lines(view, below, depth, marks):
            self.say(line)
        self.say(LEGEND)

    @COMMANDS.add("bt", "bt", "the chain of running nodes from the root down", aliases=("where", "w", "backtrace"))
    def do_bt(self, args: list[str]) -> None:
        view = self.view()
        chain = backtrace(view) if view is not None else []
        self.say(f"at {self.where()}")
        if not chain:
            self.say("nothing is running")
        for depth, v in enumerate(chain):
            self.say(f"#{depth} {v.path} [{v.type}] {v.status.name}" + (f": {v.message}" if v.message else ""))

    @COMMANDS.add("bb", "bb [KEY|SCOPE]", "the blackboard as it stood (@x, x and /x are /x)")
    def do_bb(self, args: list[str]) -> None:
        for line in blackboard_lines(self.storage, args[0] if args else None):
            self.say(line)

    @COMMANDS.add("p", "p KEY", "print a key's whole value as logged", aliases=("print",))
    def do_print(self, args: list[str]) -> None:
        if len(args) != 1:
            self.say("usage: p KEY")
            return
        key = absolute_key(args[0])
        self.say(f"{key} = {compact(self.storage[key], 4000)}" if key in self.storage else f"{key}: not set")

    @COMMANDS.add("activity", "activity", "the blackboard writes of this record")
    def do_activity(self, args: list[str]) -> None:
        if self.index < 0 or not self.writes:
            self.say("no blackboard writes at this tick")
            return
        for w, old, new in self.writes:
            self.say(f"{w.get('op', 'WRITE')} {w['key']} by {w.get('by', '?')}: {compact(old, 50)} -> "
                     f"{compact(new, 50)}")

    @COMMANDS.add("changes", "changes", "every status change of this record (wrappers too)")
    def do_changes(self, args: list[str]) -> None:
        if self.index < 0:
            self.say("before the first tick")
            return
        for c in self.records[self.index]["changes"]:
            self.say(f"{c['path']}: {c['from']} -> {c['to']}" + (f": {c['msg']}" if c.get("msg") else ""))

    @COMMANDS.add("why", "why", "the chain of nodes that made the root fail or keep running (the first failure)")
    def do_why(self, args: list[str]) -> None:
        view = self.view()
        if view is None:
            self.say("this log has no YAML node list")
            return
        for line in why(view):
            self.say(line)

    @COMMANDS.add("quit", "quit", "end the replay", aliases=("q", "exit"))
    def do_quit(self, args: list[str]) -> None:
        self.quit = True

    @COMMANDS.add("help", "help [COMMAND]", "the commands, or one of them", aliases=("h", "?"))
    def do_help(self, args: list[str]) -> None:
        for line in COMMANDS.help(args[0] if args else None):
            self.say(line)


def help_text() -> str:
    """The command list, for ``ironing replay --help``."""
    return "\n".join(COMMANDS.help())
