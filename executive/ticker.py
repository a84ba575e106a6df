"""Ticking a built tree once, and what changed in that tick.

:class:`Ticker` ticks the root and returns a :class:`TickRecord`: the nodes
visited, every status change (a node that ran again to the same result counts
as INVALID -> result), the blackboard writes with old and new values (when the
activity stream is on), and the errors skills recorded. The debugger drives
the same tick step by step (:meth:`Ticker.begin` / :meth:`Ticker.resume`) to
stop at breakpoints in the middle of a tick; the runner calls :meth:`Ticker.tick`.

Pre-tick breakpoints work by giving the one node concerned a ``tick`` that
first yields a :class:`PreTick` marker: py_trees composites and decorators pass
whatever their children yield up to the root, so the marker reaches the
ticker while the tree is suspended just before that node.
"""

from __future__ import annotations

import types
from dataclasses import dataclass, field
from typing import Any, Callable

import py_trees
from py_trees.behaviour import Behaviour
from py_trees.common import Status

from .builder import BuiltTree

RUNNING, INVALID = Status.RUNNING, Status.INVALID
WRITE_TYPES = ("WRITE", "INITIALISED", "UNSET")


@dataclass(frozen=True)
class Change:
    path: str  # behaviour path (wrappers: "main/scan@retry")
    old: Status
    new: Status
    message: str
    node: str | None  # the YAML node path this behaviour stands for to its parent, None for inner/wrapper parts
    trivial: bool


@dataclass
class TickRecord:
    tick: int  # 1-based; 0 for the records of a halt
    time: float  # clock time when the tick began
    visited_nodes: list[Behaviour]  # in the order they finished their tick (the root last)
    changes: list[Change]
    writes: list[dict]
    errors: list[dict]
    status: Status  # the root's status after the tick
    activity: list[Any] = field(default_factory=list)  # all py_trees ActivityItems (reads too)
    event: str = "tick"  # tick | halt


@dataclass(frozen=True)
class PreTick:
    """Marker yielded just before a node with a pre-tick breakpoint ticks."""

    node: Behaviour

    def visit(self, visitor: Any) -> None:  # harmless if a py_trees visitor ever sees it
        pass


class Ticker:
    """Ticks a :class:`BuiltTree`; keeps the statuses of the previous tick to report changes."""

    def __init__(self, built: BuiltTree, clock: Any, activity: bool = False):
        self.built = built
        self.clock = clock
        self.count = 0
        self.activity = activity
        self._behaviours = built.behaviours
        self._prev = [b.status for b in self._behaviours]
        self._display = {id(n.outer): n for n in built.nodes}
        self._index = {id(b): i for i, b in enumerate(self._behaviours)}
        self._gen = None
        self._visited: list[Behaviour] = []
        self._t = 0.0
        self._patched: set[int] = set()
        if activity and py_trees.blackboard.Blackboard.activity_stream is None:
            py_trees.blackboard.Blackboard.enable_activity_stream(maximum_size=1_000_000)

    # ------------------------------------------------------------ ticking
    def tick(self) -> TickRecord:
        """One whole tick (no breakpoints). Exceptions from non-skill behaviours propagate."""
        self._t = self.clock.now()
        visited = list(self.built.root.tick())
        return self._finish(visited)

    @property
    def mid_tick(self) -> bool:
        return self._gen is not None

    def begin(self) -> None:
        """Start a tick that :meth:`resume` runs piece by piece."""
        self._t = self.clock.now()
        self._gen = self.built.root.tick()
        self._visited = []

    def resume(self, stop: Callable[[str, Behaviour], bool]) -> tuple[str, Behaviour] | TickRecord:
        """Run the current tick until ``stop(when, node)`` is true ("pre"/"post") or the tick ends.

        Returns the (when, node) that stopped it, or the finished tick's record.
        """
        assert self._gen is not None, "begin() a tick first"
        for item in self._gen:
            if isinstance(item, PreTick):
                if stop("pre", item.node):
                    return "pre", item.node
                continue
            self._visited.append(item)
            if stop("post", item):
                return "post", item
        self._gen = None
        return self._finish(self._visited)

    def enable_pre_break(self, node: Behaviour, active: Callable[[Behaviour], bool]) -> None:
        """Make ``node`` yield a PreTick marker before it ticks while ``active(node)`` is true."""
        if id(node) in self._patched:
            return
        self._patched.add(id(node))
        original = node.tick

        def tick(this):
            if active(this):
                yield PreTick(this)
            yield from original()

        node.tick = types.MethodType(tick, node)

    # ------------------------------------------------------------ results
    def _finish(self, visited: list[Behaviour]) -> TickRecord:
        self.count += 1
        changes = self._changes(visited)
        writes, activity = self._drain_activity()
        errors = self._drain_errors()
        return TickRecord(self.count, self._t, visited, changes, writes, errors, self.built.root.status, activity)

    def _changes(self, visited: list[Behaviour] | None) -> list[Change]:
        prev = self._prev
        now = [b.status for b in self._behaviours]
        changed = [] if now == prev else [i for i, (s, p) in enumerate(zip(now, prev)) if s is not p]
        if visited:
            index = self._index
            for b in visited:  # a node that ran again and ended the same way also changed (INVALID -> it)
                s = b.status
                if s is not RUNNING and s is not INVALID:
                    i = index[id(b)]
                    if prev[i] is s:
                        changed.append(i)
                        prev[i] = INVALID
        if not changed:
            self._prev = now
            return []
        out = []
        paths = self.built.paths
        for i in sorted(set(changed)):
            b = self._behaviours[i]
            info = self._display.get(id(b))
            out.append(Change(paths.get(id(b), b.name), prev[i], now[i], self.message(b),
                              info.path if info is not None else None,
                              info is None or info.trivial))
        self._prev = now
        return out

    def message(self, outer: Behaviour) -> str:
        """The feedback of a YAML node: its own, then its wrappers' (inside out), without repeats."""
        info = self._display.get(id(outer))
        parts = [info.inner] + info.wrappers if info is not None else [outer]
        seen: list[str] = []
        for b in parts:
            if b.status is INVALID and b is not outer:
                continue  # halted or not run: its feedback is stale
            text = (b.feedback_message or "").strip()
            if text and text not in seen:
                seen.append(text)
        return "; ".join(seen)

    def _drain_activity(self) -> tuple[list[dict], list[Any]]:
        stream = py_trees.blackboard.Blackboard.activity_stream
        if not self.activity or stream is None:
            return [], []
        items = stream.data
        stream.clear()
        writes = [{"key": a.key, "by": a.client_name, "op": a.activity_type,
                   "old": a.previous_value, "new": a.current_value}
                  for a in items if a.activity_type in WRITE_TYPES]
        return writes, items

    def _drain_errors(self) -> list[dict]:
        errors = list(self.built.errors)
        self.built.errors.clear()
        return errors

    # ------------------------------------------------------------ halting
    def halt(self) -> TickRecord:
        """Stop the tree: every RUNNING behaviour gets ``terminate(INVALID)``; returns the halt's changes.

        Safe in the middle of a tick (the suspended tick is abandoned) and after
        an exception escaped a tick.
        """
        if self._gen is not None:
            self._gen.close()
            self._gen = None
        halt_tree(self.built)
        changes = self._changes(None)
        writes, activity = self._drain_activity()
        return TickRecord(0, self.clock.now(), [], changes, writes, self._drain_errors(),
                          self.built.root.status, activity, event="halt")


def halt_tree(built: BuiltTree) -> None:
    """``stop(INVALID)`` the root, then any behaviour still RUNNING (children before parents)."""
    root = built.root
    if root.status != INVALID:
        root.stop(INVALID)
    for b in built.behaviours:
        if b.status == RUNNING:
            b.stop(INVALID)


def node_of_exception(built: BuiltTree, exc: BaseException) -> str:
    """The path of the innermost behaviour whose method raised ``exc`` (the root's if none is found)."""
    found = None
    tb = exc.__traceback__
    while tb is not None:
        me = tb.tb_frame.f_locals.get("self")
        if me is not None and id(me) in built.paths:
            found = built.paths[id(me)]
        tb = tb.tb_next
    return found or built.path_of(built.root)
