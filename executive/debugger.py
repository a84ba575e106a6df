"""The tick-by-tick debugger behind ``ironing debug``: gdb's and pdb's habits on a behaviour tree.

Commands come one per line from a prompt or a pipe; ``help`` lists them (the
table :data:`COMMANDS` is the one place each is documented). Breakpoints stop
in the middle of a tick, before (``pre``) or after (``post``) a node ticks;
they name nodes by path, by type (``break MountSweep``), by name (``break
sweep``: every node of that name) or by pattern (``break */act/*/execute``),
and may carry a condition (``break PATH if @wrinkles_left > 2``). Watchpoints
(``watch @key``) stop right after the node that changed the key.

Driving it from a program (a browser, a test): ``Debugger.command(line)``
runs one command and returns what it printed; ``complete(line)`` gives
completions; ``request_pause()`` (thread-safe) stops a running ``continue``
after the current tick; ``stopped_at`` is the breakpoint the tick stands at.
Status lines of the ticks go to the session's own output, as in a run.

Ctrl-C (SIGINT) stops a running command after its tick and returns to the
prompt; at a terminal's prompt it gives a new prompt; ``quit`` (or the end of
input) halts the tree properly and ends the session.

Exit code: 0 if the tree ran to SUCCESS, 1 if it failed or was quit before
its end, 3 if an e-stop stopped it, 130 on Ctrl-C while a script is read from
a pipe (143 on SIGTERM).
"""

from __future__ import annotations

import fnmatch
import threading
from dataclasses import dataclass, field
from typing import Callable, IO, Iterable

import py_trees
import yaml
from py_trees.common import Access, Status

from . import conditions
from .guard import reset_and_lift
from .prompt import (LEGEND, PROMPT, CommandSet, Completer, Shell, absolute_key, blackboard_lines, command_lines,
                     compact, split, tree_args, tree_lines)
from .runner import EXIT_CODES, Session
from .ticker import TickRecord
from .views import View, backtrace, live_view, why

COMMANDS = CommandSet()
_UNSET = object()


@dataclass
class Breakpoint:
    id: int
    spec: str  # as typed: a path, a type, a name or a pattern
    paths: list[str]  # the YAML node paths (or wrapper paths) it stands on
    when: str  # pre | post
    on: Status | None = None
    cond: conditions.Compare | None = None
    cond_text: str = ""
    hits: int = 0

    @property
    def path(self) -> str:
        """The node path (the spec when it stands for several nodes)."""
        return self.paths[0] if len(self.paths) == 1 else self.spec

    def describe(self) -> str:
        where = self.spec if self.paths == [self.spec] else f"{self.spec} ({self.paths[0]})" \
            if len(self.paths) == 1 else f"{self.spec} ({len(self.paths)} node(s))"
        cond = f" on={self.on.name}" if self.on is not None else ""
        cond += f" if {self.cond_text}" if self.cond_text else ""
        return f"{self.id}: {'before' if self.when == 'pre' else 'after'} {where}{cond}"


@dataclass
class Watchpoint:
    id: int
    key: str  # absolute
    last: object = field(default=_UNSET)
    when: str = "watch"
    on: Status | None = None

    @property
    def path(self) -> str:
        return self.key

    def describe(self) -> str:
        return f"{self.id}: watch {self.key}"


def parse_break(args: list[str]) -> tuple[str, str, Status | None, str]:
    """(spec, when, on, condition text) from ``SPEC [pre|post|on=STATUS] [if KEY OP VALUE]``; ValueError."""
    if not args:
        raise ValueError("usage: break PATH|TYPE|NAME|PATTERN [pre|post|on=STATUS] [if KEY OP VALUE]")
    spec, when, on, cond = args[0], "pre", None, ""
    rest = args[1:]
    if "if" in rest:
        i = rest.index("if")
        cond = " ".join(rest[i + 1:])
        if not cond:
            raise ValueError("`if` needs a condition: KEY OP VALUE, e.g. if @wrinkles_left > 2")
        rest = rest[:i]
    for arg in rest:
        if arg in ("pre", "post"):
            when = arg
        elif arg.startswith("on="):
            name = arg[3:].upper()
            if name not in ("SUCCESS", "FAILURE", "RUNNING"):
                raise ValueError(f"on= takes SUCCESS, FAILURE or RUNNING, not {arg[3:]!r}")
            when, on = "post", Status[name]
        else:
            raise ValueError(f"unknown breakpoint option {arg!r}: pre, post, on=STATUS or if CONDITION")
    return spec, when, on, cond


def parse_condition(text: str) -> conditions.Compare:
    """``KEY OP VALUE`` (``@x``, ``x`` and ``/x`` are the root's ``/x``; ``key.attr`` looks inside; VALUE is YAML);
    ValueError with the reason."""
    words = text.split(None, 2)
    if len(words) < 2 or words[1] not in conditions.OPS:
        raise ValueError(f"a condition is KEY OP VALUE with OP one of {' '.join(conditions.OPS)}: {text!r}")
    key, op = words[0], words[1]
    if op in conditions.UNARY:
        if len(words) > 2:
            raise ValueError(f"{op} takes no value")
        value = None
    else:
        if len(words) < 3:
            raise ValueError(f"{op} needs a value")
        try:
            value = yaml.safe_load(words[2])
        except yaml.YAMLError as e:
            raise ValueError(f"cannot read the value as YAML: {' '.join(str(e).split())}") from None
    name, *attrs = absolute_key(key).split(".")
    return conditions.Compare(name, False, tuple(attrs), op, value)


def _same(a, b) -> bool:
    if a is b:
        return True
    try:
        return bool(a == b)
    except Exception:  # arrays and the like: a new object is a change
        return False


class Debugger(Shell):
    """Drives a :class:`~executive.runner.Session` from commands (see the module doc)."""

    commands = COMMANDS

    def __init__(self, session: Session, out: IO[str], max_ticks: int | None = None,
                 restart: Callable[[], Session] | None = None):
        self.out = out
        self.max_ticks = max_ticks
        self._restart = restart
        self.breaks: dict[int, Breakpoint | Watchpoint] = {}
        self._next_id = 1
        self.quit = False
        self.stopped_at: tuple[str, str] | None = None  # (pre|post, path) of the breakpoint the tick stands at
        self._pause = threading.Event()  # set by request_pause() from another thread (a browser)
        self.interrupted: Callable[[], bool] = lambda: False  # True: Ctrl-C came while a command ran
        self.attach(session)

    def attach(self, session: Session) -> None:
        """Debug ``session`` (a new one after ``restart``); breakpoints and watchpoints carry over."""
        self.s = session
        session.reporter.watch_pace = False  # the prompt waits between ticks: that is not falling behind
        self.finished: Status | None = None
        self._activity: list = []
        self.stopped_at = None
        self._behaviours = {session.built.path_of(b): b for b in session.built.behaviours}
        for n in session.built.nodes:  # a YAML node's path names the behaviour its parent ticks
            self._behaviours[n.path] = n.outer
        self._client = py_trees.blackboard.Client(name="debugger")
        for bp in self.breaks.values():
            if isinstance(bp, Breakpoint):
                bp.paths = [p for p in bp.paths if p in self._behaviours]
                if bp.when == "pre":
                    for p in bp.paths:
                        self.s.ticker.enable_pre_break(self._behaviours[p], self._has_pre_break)
            else:
                bp.last = self._storage().get(bp.key, _UNSET)

    # ------------------------------------------------------------ programmatic use
    def request_pause(self) -> None:
        """Make a running ``continue``, ``finish`` or ``step N`` stop after the current tick (thread-safe)."""
        self._pause.set()

    def completer(self) -> Completer:
        return Completer(COMMANDS, lambda: [n.path for n in self.s.built.nodes],
                         lambda: list(self._storage()))

    # ------------------------------------------------------------ driving
    def run(self, commands: Iterable[str], echo: bool = False, repeat: bool = False) -> int:
        """Execute commands until ``quit`` or the end of input (which quits); the exit code.

        ``repeat`` (a terminal): an empty line repeats the last repeatable command.
        """
        for line in command_lines(commands, repeat=repeat):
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
        return EXIT_CODES["SUCCESS"] if self.finished is Status.SUCCESS else EXIT_CODES["FAILURE"]

    def before_command(self) -> None:
        """A pause asked for before this command does not stop it: only one asked while it runs
        (:meth:`request_pause`)."""
        self._pause.clear()

    def _storage(self) -> dict:
        return py_trees.blackboard.Blackboard.storage

    def _stop(self, when: str, node) -> bool:
        for bp in self.breaks.values():
            if isinstance(bp, Watchpoint):
                if when == "post" and self._watch_hit(bp, node):
                    return True
                continue
            if bp.when != when or not any(self._behaviours.get(p) is node for p in bp.paths):
                continue
            if bp.on is not None and node.status is not bp.on:
                continue
            if bp.cond is not None:
                held, why_text = conditions.evaluate(bp.cond, lambda c: self._storage()[c.key])
                if not held:
                    continue
            bp.hits += 1
            path = self.s.built.path_of(node)
            yaml_path = next((p for p in bp.paths if self._behaviours.get(p) is node), path)
            self.stopped_at = (when, yaml_path)
            status = "" if when == "pre" else f": {node.status.name}"
            on = f" on={bp.on.name}" if bp.on is not None else ""
            cond = f" [{why_text}]" if bp.cond is not None else ""
            self.say(f"breakpoint {bp.id}: {'before' if when == 'pre' else 'after'} {yaml_path}{on} "
                     f"(tick {self.s.ticker.count + 1}, t={self.s.clock.now():.2f}){status}{cond}")
            return True
        return False

    def _watch_hit(self, wp: Watchpoint, node) -> bool:
        now = self._storage().get(wp.key, _UNSET)
        if _same(now, wp.last):
            return False
        old, wp.last = wp.last, now
        shown = lambda v: "(unset)" if v is _UNSET else compact(v, 60)  # noqa: E731
        self.stopped_at = ("post", self.s.built.path_of(node))
        self.say(f"watchpoint {wp.id}: {wp.key}: {shown(old)} -> {shown(now)} after "
                 f"{self.s.built.path_of(node)} (tick {self.s.ticker.count + 1}, t={self.s.clock.now():.2f})")
        return True

    def _one_tick(self) -> bool:
        """Advance the current tick to its end or a breakpoint; True if it stopped (a breakpoint, a crash)."""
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
                                                          if self.s.ended == "ESTOP" else "") + "restart, or quit to exit")
            return False
        if self.max_ticks is not None and self.s.ticker.count >= self.max_ticks and not self.s.ticker.mid_tick:
            self.say(f"max ticks ({self.max_ticks}) reached; quit to exit")
            return False
        return True

    def _paused(self) -> bool:
        if not self._pause.is_set() and not self.interrupted():
            return False
        self._pause.clear()
        self.say(f"paused after tick {self.s.ticker.count} (t={self.s.clock.now():.2f})")
        return True

    def _run_until(self, done: Callable[[], bool], limit: int | None = None) -> None:
        """Tick until ``done()`` after a finished tick, a breakpoint, the end, a pause, or ``limit`` ticks."""
        self._activity = []
        n = 0
        while self._can_tick():
            if self._one_tick():
                return
            n += 1
            if self.finished is not None or done() or (limit is not None and n >= limit):
                break
            if self._paused():
                return
        self._where()

    def _where(self) -> None:
        """Where the run stands after a command that ended between ticks (the tree may have printed nothing)."""
        if self.finished is None:
            root = self.s.built.root
            self.say(f"after tick {self.s.ticker.count}: {self.s.built.path_of(root)} {root.status.name} "
                     f"(the clock is at {self.s.clock.now():.2f} s)")

    def _tick_label(self) -> str:
        """The tick the tree stands at: the one in progress when stopped in the middle of it."""
        if self.s.ticker.mid_tick:
            where = f", stopped {'before' if self.stopped_at[0] == 'pre' else 'after'} {self.stopped_at[1]}" \
                if self.stopped_at else ""
            return f"tick {self.s.ticker.count + 1} in progress{where}, t={self.s.clock.now():.2f}"
        return f"after tick {self.s.ticker.count}, t={self.s.clock.now():.2f}"

    def view(self) -> View:
        return live_view(self.s.built, self._live_message)

    def _live_message(self, outer) -> str:
        return self.s.ticker.message(outer) if outer.status is not Status.INVALID else ""

    def resolve(self, spec: str) -> list[str]:
        """The node paths ``spec`` stands for: a path, a type, a name (last path part) or a wildcard pattern."""
        if spec in self._behaviours:
            return [spec]
        nodes = self.s.built.nodes
        for match in (lambda n: n.type == spec or n.type.split(": ")[-1] == spec or type(n.inner).__name__ == spec
                      or n.type == f"subtree {spec}" or n.type.startswith(f"subtree {spec}:"),
                      lambda n: n.path.rsplit("/", 1)[-1] == spec,
                      lambda n: any(ch in spec for ch in "*?[") and fnmatch.fnmatchcase(n.path, spec)):
            found = [n.path for n in nodes if match(n)]
            if found:
                return found
        return []

    # ------------------------------------------------------------ commands
    @COMMANDS.add("step", "step [N]", "N ticks (default 1); stops early at a breakpoint or watchpoint",
                  aliases=("s", "next", "n"), repeatable=True)
    def do_step(self, args: list[str]) -> None:
        try:
            n = int(args[0]) if args else 1
            if n < 1:
                raise ValueError
        except ValueError:
            self.say("usage: step [N] (N >= 1)")
            return
        self._run_until(lambda: False, limit=n)

    @COMMANDS.add("continue", "continue", "tick until a breakpoint, a watchpoint, the end, or Ctrl-C",
                  aliases=("c", "cont"), repeatable=True)
    def do_continue(self, args: list[str]) -> None:
        self._run_until(lambda: False)

    @COMMANDS.add("finish", "finish", "run until the node stopped at (or the deepest running one) has ended",
                  repeatable=True)
    def do_finish(self, args: list[str]) -> None:
        path = self.stopped_at[1] if self.stopped_at else None
        if path is None:
            chain = backtrace(self.view())
            path = chain[-1].path if chain else None
        node = self._behaviours.get(path) if path else None
        if node is None:
            self.say("nothing is running; step or continue")
            return
        self.say(f"run until {path} ends")
        self._run_until(lambda: node.status in (Status.SUCCESS, Status.FAILURE))
        if node.status in (Status.SUCCESS, Status.FAILURE):
            msg = self._live_message(node)
            self.say(f"{path} ended {node.status.name}" + (f": {msg}" if msg else ""))

    @COMMANDS.add("break", "break SPEC [pre|post|on=STATUS] [if KEY OP VALUE]",
                  "stop before (default) or after the nodes SPEC names: a path, a type (MountSweep), a name, a "
                  "pattern (*/act/*); on=FAILURE: after, if it ended so; if: only when the condition holds",
                  aliases=("b",))
    def do_break(self, args: list[str]) -> None:
        try:
            spec, when, on, cond_text = parse_break(args)
            cond = parse_condition(cond_text) if cond_text else None
        except ValueError as e:
            self.say(str(e))
            return
        paths = self.resolve(spec)
        if not paths:
            import difflib

            close = difflib.get_close_matches(spec, list(self._behaviours), n=3)
            self.say(f"no node {spec!r}" + (f"; did you mean {', '.join(close)}?" if close
                                             else "; see `tree` (a path, a type, a name or a pattern)"))
            return
        bp = Breakpoint(self._next_id, spec, paths, when, on, cond, cond_text)
        self._next_id += 1
        self.breaks[bp.id] = bp
        if when == "pre":
            for p in paths:
                self.s.ticker.enable_pre_break(self._behaviours[p], self._has_pre_break)
        self.say(f"breakpoint {bp.describe()}")
        if len(paths) > 1:
            for p in paths[:10]:
                self.say(f"    {p}")
            if len(paths) > 10:
                self.say(f"    ... {len(paths) - 10} more")

    def _has_pre_break(self, node) -> bool:
        return any(isinstance(bp, Breakpoint) and bp.when == "pre" and
                   any(self._behaviours.get(p) is node for p in bp.paths) for bp in self.breaks.values())

    @COMMANDS.add("watch", "watch KEY", "stop right after a node changes the blackboard key (@x, x and /x are /x)")
    def do_watch(self, args: list[str]) -> None:
        if len(args) != 1:
            self.say("usage: watch KEY (e.g. watch @iteration)")
            return
        wp = Watchpoint(self._next_id, absolute_key(args[0]))
        wp.last = self._storage().get(wp.key, _UNSET)
        self._next_id += 1
        self.breaks[wp.id] = wp
        now = "(unset)" if wp.last is _UNSET else compact(wp.last, 60)
        self.say(f"watchpoint {wp.describe()} (now {now})")

    @COMMANDS.add("delete", "delete [N...]", "remove breakpoints/watchpoints N (all without N)", aliases=("d",))
    def do_delete(self, args: list[str]) -> None:
        try:
            ids = [int(a) for a in args] if args else list(self.breaks)
            gone = [self.breaks.pop(i) for i in ids]
        except (ValueError, KeyError):
            self.say(f"usage: delete [N...], with N one of: {', '.join(map(str, self.breaks)) or 'none set'}")
            return
        for bp in gone:
            self.say(f"deleted {'watchpoint' if isinstance(bp, Watchpoint) else 'breakpoint'} {bp.describe()}")

    @COMMANDS.add("breaks", "breaks", "list the breakpoints and watchpoints, with their hits", aliases=("info",))
    def do_breaks(self, args: list[str]) -> None:
        if not self.breaks:
            self.say("no breakpoints")
        for bp in self.breaks.values():
            if isinstance(bp, Watchpoint):
                self.say(f"watchpoint {bp.describe()}")
            else:
                self.say(f"breakpoint {bp.describe()}" + (f" (hit {bp.hits} time(s))" if bp.hits else ""))

    @COMMANDS.add("tree", "tree [PATH] [DEPTH]",
                  "the tree by path with statuses and feedback (of nodes that ran); a subtree, DEPTH levels")
    def do_tree(self, args: list[str]) -> None:
        try:
            below, depth = tree_args(args)
        except ValueError as e:
            self.say(str(e))
            return
        if below is not None and below not in self.s.built.by_path:
            paths = self.resolve(below)
            below = paths[0] if len(paths) == 1 else below
        marks = {p: "●" for bp in self.breaks.values() if isinstance(bp, Breakpoint) for p in bp.paths}
        if self.stopped_at:
            marks[self.stopped_at[1]] = "→"
        self.say(self._tick_label())
        for line in tree_lines(self.view(), below, depth, marks):
            self.say(line)
        self.say(LEGEND)

    @COMMANDS.add("bt", "bt", "the chain of running nodes from the root down to where the tick stands",
                  aliases=("where", "w", "backtrace"))
    def do_bt(self, args: list[str]) -> None:
        chain = backtrace(self.view())
        self.say(self._tick_label())
        if not chain:
            self.say("nothing is running")
        for depth, v in enumerate(chain):
            msg = f": {v.message}" if v.message else ""
            self.say(f"#{depth} {v.path} [{v.type}] {v.status.name}{msg}")
        if self.stopped_at and (not chain or chain[-1].path != self.stopped_at[1]):
            self.say(f"#{len(chain)} {self.stopped_at[1]} ({'about to tick' if self.stopped_at[0] == 'pre' else 'just ticked'})")

    @COMMANDS.add("bb", "bb [KEY|SCOPE]", "the blackboard: everything, one key (@x), or a scope (/main/scan)")
    def do_bb(self, args: list[str]) -> None:
        for line in blackboard_lines(self._storage(), args[0] if args else None):
            self.say(line)

    @COMMANDS.add("p", "p KEY|PATH", "print a key's whole value (key.attr looks inside), or a node's state",
                  aliases=("print",))
    def do_print(self, args: list[str]) -> None:
        if len(args) != 1:
            self.say("usage: p KEY|PATH")
            return
        target = args[0]
        node = self.s.built.by_path.get(target)
        if node is not None:
            msg = self._live_message(node.outer)
            self.say(f"{target} [{node.type}] {node.outer.status.name}" + (f": {msg}" if msg else "")
                     + f" ({node.file}:{node.line})")
            return
        name, *attrs = absolute_key(target).split(".")
        value = conditions._lookup(self._storage().get(name, _UNSET), tuple(attrs)) \
            if name in self._storage() else _UNSET
        if value is _UNSET or value is conditions._MISSING:
            self.say(f"{target}: not set (and no node of that path)")
            return
        self.say(f"{target} = {compact(value, 4000)}")

    @COMMANDS.add("activity", "activity", "blackboard reads and writes since the last step or continue")
    def do_activity(self, args: list[str]) -> None:
        stream = py_trees.blackboard.Blackboard.activity_stream
        items = list(self._activity) + (list(stream.data) if stream is not None and self.s.ticker.mid_tick else [])
        if not items:
            self.say("no blackboard activity since the last step")
        for a in items:
            if a.activity_type == "WRITE":
                detail = f": {compact(a.previous_value, 50)} -> {compact(a.current_value, 50)}"
            elif a.activity_type == "INITIALISED":
                detail = f": {compact(a.current_value, 50)}"
            elif a.activity_type == "READ":
                detail = f" ({compact(a.current_value, 50)})"
            else:
                detail = ""
            self.say(f"{a.activity_type} {a.key} by {a.client_name}{detail}")

    @COMMANDS.add("set", "set KEY VALUE", "write VALUE (YAML: 3, true, [1, 2], text) to KEY (@x, x and /x are /x)")
    def do_set(self, args: list[str]) -> None:
        if len(args) < 2:
            self.say("usage: set KEY VALUE")
            return
        key = absolute_key(args[0])
        try:
            value = yaml.safe_load(" ".join(args[1:]))
        except yaml.YAMLError as e:
            self.say(f"cannot read the value as YAML: {' '.join(str(e).split())}")
            return
        self._client.register_key(key, Access.WRITE)
        self._client.set(key, value)
        for wp in self.breaks.values():  # the user's own write does not trip a watchpoint
            if isinstance(wp, Watchpoint) and wp.key == key:
                wp.last = value
        self.say(f"{key} = {compact(value)}")

    @COMMANDS.add("why", "why", "the chain of nodes that made the root fail or keep running (the first failure)")
    def do_why(self, args: list[str]) -> None:
        for line in why(self.view()):
            self.say(line)

    @COMMANDS.add("restart", "restart", "halt the tree and run it again from the start (breakpoints kept)",
                  aliases=("run", "r"))
    def do_restart(self, args: list[str]) -> None:
        if self._restart is None:
            self.say("restart is not available here")
            return
        if self.s.halt_if_running() is not None:
            self.say("halted the tree")
        self.s.close("QUIT", show_summary=False)
        self.attach(self._restart())
        self.say(f"restarted: tick 0, t={self.s.clock.now():.2f}; "
                 f"{sum(isinstance(b, Breakpoint) for b in self.breaks.values())} breakpoint(s) kept")

    @COMMANDS.add("reset", "reset", "after an e-stop, once it is released: the operator's step (reset the robot, "
                  "lift the iron)")
    def do_reset(self, args: list[str]) -> None:
        if self.s.ended != "ESTOP":
            self.say("reset is the operator's step after an e-stop; there was none")
            return
        reset_and_lift(self.s, self.out)

    @COMMANDS.add("quit", "quit", "halt the tree (every running node is terminated) and end the session",
                  aliases=("q", "exit"))
    def do_quit(self, args: list[str]) -> None:
        record = self.s.halt_if_running()
        if record is not None:
            self.say("halted the tree")
        self.quit = True

    @COMMANDS.add("help", "help [COMMAND]", "the commands, or one of them", aliases=("h", "?"))
    def do_help(self, args: list[str]) -> None:
        for line in COMMANDS.help(args[0] if args else None):
            self.say(line)


def help_text() -> str:
    """The command list, for ``ironing debug --help``."""
    return "\n".join(COMMANDS.help())
