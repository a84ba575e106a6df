"""The tick-by-tick debugger behind ``ironing debug``.

Commands (one per line, from a prompt or a pipe; ``help`` lists them):

``step [N]``
    run N ticks (default 1); a breakpoint hit on the way stops there, in the
    middle of a tick. Each finished tick prints its status changes as ``run`` does.
``continue``
    tick until a breakpoint, the end of the tree, or ``--max-ticks``.
``break PATH [pre|post|on=STATUS]``
    stop before (``pre``, the default) or after (``post``) the node at PATH
    ticks; ``on=FAILURE`` stops after it ticks only if it ended FAILURE (or
    SUCCESS / RUNNING). PATH is a node path as ``tree`` shows (``main/scan/capture``).
    A breakpoint before a node that stays RUNNING stops on every tick: ``delete`` it to go on.
``delete N`` / ``breaks``
    remove breakpoint N / list the breakpoints.
``tree``
    the tree with each node's status (py_trees' unicode display).
``bb [KEY]``
    the blackboard (every key, or KEY, or the keys under the scope KEY, e.g. ``bb /main/scan``).
``activity``
    blackboard reads and writes since the last ``step`` / ``continue``.
``set KEY VALUE``
    write VALUE (read as YAML: ``3``, ``true``, ``[1, 2]``, ``text``) to KEY (``x`` is ``/x``).
``why``
    the chain of nodes that made the root fail or keep running.
``reset``
    after an e-stop: the operator's step, once the e-stop is released: reset
    the robot, then lift the iron (in simulation it waits for the scenario's release).
``quit``
    halt the tree (every running node gets ``terminate(INVALID)``) and exit.

Exit code: 0 if the tree ran to SUCCESS, 1 if it failed or was quit before
its end, 3 if an e-stop stopped it, 130 on Ctrl-C (143 on SIGTERM).
"""

from __future__ import annotations

import difflib
import shlex
import threading
from dataclasses import dataclass
from typing import IO, Iterable

import py_trees
import yaml
from py_trees.common import Access, Status

from ._cli_util import PROMPT, command_lines
from .guard import reset_and_lift
from .runner import EXIT_CODES, Session
from .ticker import TickRecord
from .views import live_view, why



@dataclass
class Breakpoint:
    id: int
    path: str
    when: str  # pre | post
    on: Status | None = None

    def describe(self) -> str:
        cond = f" on={self.on.name}" if self.on is not None else ""
        return f"{self.id}: {'before' if self.when == 'pre' else 'after'} {self.path}{cond}"


def parse_break(args: list[str]) -> tuple[str, str, Status | None]:
    """(path, when, on) from ``PATH [pre|post|on=STATUS]``; ValueError with a message."""
    if not args:
        raise ValueError("usage: break PATH [pre|post|on=STATUS]")
    path, when, on = args[0], "pre", None
    for arg in args[1:]:
        if arg in ("pre", "post"):
            when = arg
        elif arg.startswith("on="):
            name = arg[3:].upper()
            if name not in ("SUCCESS", "FAILURE", "RUNNING"):
                raise ValueError(f"on= takes SUCCESS, FAILURE or RUNNING, not {arg[3:]!r}")
            when, on = "post", Status[name]
        else:
            raise ValueError(f"unknown breakpoint option {arg!r}: pre, post or on=STATUS")
    return path, when, on


def format_value(value, limit: int = 120) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def blackboard_lines(storage: dict, key: str | None) -> list[str]:
    """``key = value`` lines: all keys, one key, or the keys in the scope ``key``."""
    keys = sorted(storage)
    if key:
        key = key if key.startswith("/") else "/" + key
        if key in storage:
            keys = [key]
        else:
            prefix = key.rstrip("/") + "/"
            keys = [k for k in keys if k.startswith(prefix)]
            if not keys:
                return [f"{key}: not set"]
    if not keys:
        return ["(the blackboard is empty)"]
    return [f"{k} = {format_value(storage[k])}" for k in keys]


class Debugger:
    """Drives a :class:`~executive.runner.Session` from commands."""

    def __init__(self, session: Session, out: IO[str], max_ticks: int | None = None):
        self.s = session
        self.out = out
        self.max_ticks = max_ticks
        self.breaks: dict[int, Breakpoint] = {}
        self._next_id = 1
        self.finished: Status | None = None
        self.quit = False
        self._activity: list = []
        self._behaviours = {path: b for b in session.built.behaviours
                            for path in [session.built.path_of(b)]}
        for n in session.built.nodes:  # a YAML node's path names the behaviour its parent ticks
            self._behaviours[n.path] = n.outer
        self._client = py_trees.blackboard.Client(name="debugger")
        self.stopped_at: tuple[str, str] | None = None  # (pre|post, path) of the breakpoint the tick stands at
        self._pause = threading.Event()  # set by request_pause() from another thread (a browser)

    def request_pause(self) -> None:
        """Make a running ``continue`` or ``step N`` stop after the current tick (thread-safe)."""
        self._pause.set()

    def _paused(self) -> bool:
        if not self._pause.is_set():
            return False
        self._pause.clear()
        self.say(f"paused after tick {self.s.ticker.count} (t={self.s.clock.now():.2f})")
        return True

    # ------------------------------------------------------------ driving
    def say(self, text: str) -> None:
        self.out.write(text + "\n")

    def run(self, commands: Iterable[str], echo: bool = False) -> int:
        """Execute commands until ``quit`` or the end of input (which quits); the exit code."""
        for line in command_lines(commands):
            if echo:
                self.say(PROMPT + line)
            self.execute(line)
            if self.quit:
                break
            self._pause_while_waiting()
        if not self.quit:
            self.do_quit([])
        return self.exit_code()

    def _pause_while_waiting(self) -> None:
        """On a real-time clock the rig keeps moving while the prompt waits: pause the skills (lift the iron).

        Under a simulated clock no time passes at the prompt, so nothing is paused.
        """
        if not getattr(self.s.clock, "simulated", False) and self.finished is None:
            self.s.pause()

    def exit_code(self) -> int:
        if self.s.ended:
            return EXIT_CODES[self.s.ended]
        if self.finished is Status.SUCCESS:
            return EXIT_CODES["SUCCESS"]
        return EXIT_CODES["FAILURE"]

    def execute(self, line: str) -> None:
        try:
            words = shlex.split(line)
        except ValueError as e:
            self.say(f"error: {e}")
            return
        name, args = words[0], words[1:]
        handler = COMMANDS.get(name) or COMMANDS.get(ALIASES.get(name, ""))
        if handler is None:
            close = difflib.get_close_matches(name, list(COMMANDS), n=1)
            self.say(f"unknown command {name!r}" + (f"; did you mean {close[0]}?" if close else "; try help"))
            return
        handler(self, args)
        self.out.flush()

    def _stop(self, when: str, node) -> bool:
        for bp in self.breaks.values():
            if bp.when != when or self._behaviours.get(bp.path) is not node:
                continue
            if bp.on is not None and node.status is not bp.on:
                continue
            status = "" if when == "pre" else f": {node.status.name}"
            self.stopped_at = (when, bp.path)
            self.say(f"breakpoint {bp.describe()} (tick {self.s.ticker.count + 1}, t={self.s.clock.now():.2f}){status}")
            return True
        return False

    def _one_tick(self) -> bool:
        """Advance the current tick to its end or a breakpoint; True if it stopped at a breakpoint."""
        ticker = self.s.ticker
        self.stopped_at = None
        if not ticker.mid_tick:
            ticker.begin()
        try:
            result = ticker.resume(self._stop)
        except Exception as e:
            ticker._gen = None
            self.s.record_crash(e)
            self.finished = Status.FAILURE
            try:
                self.s.halt_if_running()  # what still runs is halted now: the iron is lifted
            except Exception as halt_error:
                self.say(f"halting after the crash failed: {type(halt_error).__name__}: {halt_error}")
            self.say(f"the tree crashed: {type(e).__name__}: {e} (it was halted; quit to exit)")
            return True
        if isinstance(result, tuple):
            return True
        self._finished_tick(result)
        return False

    def _finished_tick(self, record: TickRecord) -> None:
        self._activity.extend(record.activity)
        self.s.emit(record)
        if record.status in (Status.SUCCESS, Status.FAILURE):
            self.finished = record.status
            self.say(f"the tree finished: {record.status.name} after {self.s.ticker.count} tick(s)")
        else:
            self.s.pace()

    def _can_tick(self) -> bool:
        self.s.resume()
        if self.finished is None and not self.s.ticker.mid_tick and not self.s.safe_to_tick():
            self.finished = Status.FAILURE  # the safety guard ended the mission (it said why)
        if self.finished is not None:
            how = self.s.ended or self.finished.name
            self.say(f"the tree has finished ({how}); " + ("`reset` lifts the iron once the e-stop is released, "
                                                          if self.s.ended == "ESTOP" else "") + "quit to exit")
            return False
        if self.max_ticks is not None and self.s.ticker.count >= self.max_ticks and not self.s.ticker.mid_tick:
            self.say(f"max ticks ({self.max_ticks}) reached; quit to exit")
            return False
        return True

    # ------------------------------------------------------------ commands
    def do_step(self, args: list[str]) -> None:
        try:
            n = int(args[0]) if args else 1
            if n < 1:
                raise ValueError
        except ValueError:
            self.say("usage: step [N] (N >= 1)")
            return
        self._activity = []
        self._pause.clear()
        for i in range(n):
            if not self._can_tick():
                return
            if self._one_tick() or (i < n - 1 and self._paused()):
                return
        self._where()

    def _where(self) -> None:
        """Where the run stands after a step that ended normally (the tree may have printed nothing)."""
        if self.finished is None:
            root = self.s.built.root
            self.say(f"after tick {self.s.ticker.count}: {self.s.built.path_of(root)} {root.status.name} "
                     f"(the clock is at {self.s.clock.now():.2f} s)")

    def do_continue(self, args: list[str]) -> None:
        self._activity = []
        self._pause.clear()
        if not self._can_tick():
            return
        while self._one_tick() is False and self.finished is None and not self._paused() and self._can_tick():
            pass

    def do_break(self, args: list[str]) -> None:
        try:
            path, when, on = parse_break(args)
        except ValueError as e:
            self.say(str(e))
            return
        node = self._behaviours.get(path)
        if node is None:
            close = difflib.get_close_matches(path, list(self._behaviours), n=3)
            self.say(f"no node {path!r}" + (f"; did you mean {', '.join(close)}?" if close else "; see `tree`"))
            return
        bp = Breakpoint(self._next_id, path, when, on)
        self._next_id += 1
        self.breaks[bp.id] = bp
        if when == "pre":
            self.s.ticker.enable_pre_break(node, self._has_pre_break)
        self.say(f"breakpoint {bp.describe()}")

    def _has_pre_break(self, node) -> bool:
        return any(bp.when == "pre" and self._behaviours.get(bp.path) is node for bp in self.breaks.values())

    def do_delete(self, args: list[str]) -> None:
        try:
            bp = self.breaks.pop(int(args[0]))
        except (IndexError, ValueError, KeyError):
            self.say(f"usage: delete N, with N one of: {', '.join(map(str, self.breaks)) or 'no breakpoints'}")
            return
        self.say(f"deleted breakpoint {bp.describe()}")

    def do_breaks(self, args: list[str]) -> None:
        if not self.breaks:
            self.say("no breakpoints")
        for bp in self.breaks.values():
            self.say(f"breakpoint {bp.describe()}")

    def do_tree(self, args: list[str]) -> None:
        where = " (in the middle of a tick)" if self.s.ticker.mid_tick else ""
        self.say(f"tick {self.s.ticker.count}, t={self.s.clock.now():.2f}{where}")
        self.out.write(py_trees.display.unicode_tree(self.s.built.root, show_status=True))
        self.out.write("\n")

    def do_bb(self, args: list[str]) -> None:
        for line in blackboard_lines(py_trees.blackboard.Blackboard.storage, args[0] if args else None):
            self.say(line)

    def do_activity(self, args: list[str]) -> None:
        stream = py_trees.blackboard.Blackboard.activity_stream
        items = list(self._activity) + (list(stream.data) if stream is not None and self.s.ticker.mid_tick else [])
        if not items:
            self.say("no blackboard activity since the last step")
        for a in items:
            if a.activity_type == "WRITE":
                detail = f": {format_value(a.previous_value, 50)} -> {format_value(a.current_value, 50)}"
            elif a.activity_type == "INITIALISED":
                detail = f": {format_value(a.current_value, 50)}"
            elif a.activity_type == "READ":
                detail = f" ({format_value(a.current_value, 50)})"
            else:
                detail = ""
            self.say(f"{a.activity_type} {a.key} by {a.client_name}{detail}")

    def do_set(self, args: list[str]) -> None:
        if len(args) < 2:
            self.say("usage: set KEY VALUE")
            return
        key = args[0] if args[0].startswith("/") else "/" + args[0]
        try:
            value = yaml.safe_load(" ".join(args[1:]))
        except yaml.YAMLError as e:
            self.say(f"cannot read the value as YAML: {' '.join(str(e).split())}")
            return
        self._client.register_key(key, Access.WRITE)
        self._client.set(key, value)
        self.say(f"{key} = {format_value(value)}")

    def do_why(self, args: list[str]) -> None:
        for line in why(live_view(self.s.built, self.s.ticker.message)):
            self.say(line)

    def do_quit(self, args: list[str]) -> None:
        record = self.s.halt_if_running()
        if record is not None:
            self.say("halted the tree")
        self.quit = True

    def do_reset(self, args: list[str]) -> None:
        if self.s.ended != "ESTOP":
            self.say("reset is the operator's step after an e-stop; there was none")
            return
        reset_and_lift(self.s, self.out)

    def do_help(self, args: list[str]) -> None:
        self.say(__doc__.split("Commands", 1)[1].split("Exit code", 1)[0].strip())


COMMANDS = {
    "step": Debugger.do_step, "continue": Debugger.do_continue, "break": Debugger.do_break,
    "delete": Debugger.do_delete, "breaks": Debugger.do_breaks, "tree": Debugger.do_tree, "bb": Debugger.do_bb,
    "activity": Debugger.do_activity, "set": Debugger.do_set, "why": Debugger.do_why, "quit": Debugger.do_quit,
    "reset": Debugger.do_reset, "help": Debugger.do_help,
}
ALIASES = {"s": "step", "c": "continue", "b": "break", "q": "quit", "exit": "quit", "n": "step", "next": "step"}
