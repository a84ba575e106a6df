"""The YAML-level view of a tree's state, shared by the debugger (live) and replay (from a log).

A :class:`View` is one YAML node: its path, type, the status its parent sees,
its feedback and its YAML children. :func:`why` walks it from the root along
the nodes that made the root fail or keep running.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from py_trees.common import Status

from .builder import BuiltTree


@dataclass
class View:
    path: str
    type: str
    status: Status
    message: str
    children: list["View"] = field(default_factory=list)


def live_view(built: BuiltTree, message) -> View:
    """The view of a live tree; ``message(outer)`` gives a node's combined feedback."""
    views = {n.path: View(n.path, n.type, n.outer.status, message(n.outer)) for n in built.nodes}
    root = None
    for n in built.nodes:
        if n.parent is None:
            root = views[n.path]
        else:
            views[n.parent].children.append(views[n.path])
    return root  # built.nodes keeps siblings in tree order


def logged_view(yaml_nodes: list[dict], statuses: dict[str, str], messages: dict[str, str]) -> View:
    """The view rebuilt from a tick log's header (``yaml``) and the statuses/messages replayed so far."""
    views: dict[str, View] = {}
    root = None
    for entry in yaml_nodes:
        parts = [p for p in entry["parts"] if statuses.get(p, "INVALID") != "INVALID" or p == entry["outer"]]
        seen: list[str] = []
        for p in parts:
            text = (messages.get(p) or "").strip()
            if text and text not in seen:
                seen.append(text)
        v = View(entry["path"], entry["type"], Status[statuses.get(entry["outer"], "INVALID")], "; ".join(seen))
        views[entry["path"]] = v
        if entry["parent"] is None:
            root = v
        else:
            views[entry["parent"]].children.append(v)
    return root


def _started(view: View) -> bool:
    """True if the node or one of its descendants has a status: it is ticking for the first time."""
    return view.status is not Status.INVALID or any(_started(c) for c in view.children)


def backtrace(root: View) -> list[View]:
    """The running nodes from the root down (the first running child at each level)."""
    chain = []
    node: Any = root
    while node is not None and node.status is Status.RUNNING:
        chain.append(node)
        node = next((c for c in node.children if c.status is Status.RUNNING), None)
    return chain


def _is_fallback(view: View) -> bool:
    return view.type.split(": ")[-1].split(" ")[0] in ("selector", "fallback", "ReactiveFallback")


def why(root: View) -> list[str]:
    """The chain of nodes that made the root fail or run, one line each, root first.

    Under a failed selector the *first* failed child is followed: it is the
    failure the later children (a safe stop, a fallback) answered; those are
    named on a line of their own.
    """
    if root.status is Status.SUCCESS:
        return [f"{root.path} succeeded"]
    if root.status is Status.INVALID and all(c.status is Status.INVALID for c in root.children):
        return [f"{root.path} has not run yet (or was halted)"]
    lines = []
    node: Any = root
    depth = 0
    while node is not None:
        msg = f": {node.message}" if node.message else ""
        status = node.status.name if node.status is not Status.INVALID else "starting (first tick in progress)"
        lines.append(f"{'  ' * depth}{node.path} [{node.type}] {status}{msg}")
        if node.status in (Status.RUNNING, Status.INVALID):
            # in the middle of a tick a parent (INVALID during its first tick) may already have a child
            # that just failed or started
            nxt = [c for c in node.children if c.status is Status.RUNNING] or \
                [c for c in node.children if c.status is Status.FAILURE] or \
                [c for c in node.children if c.status is Status.INVALID and _started(c)][:1]
        elif node.status is Status.FAILURE:
            nxt = [c for c in node.children if c.status is Status.FAILURE]
        else:
            nxt = []
        if len(nxt) > 1 and node.status is Status.RUNNING:
            others = ", ".join(c.path for c in nxt[1:])
            lines.append(f"{'  ' * (depth + 1)}(also running: {others})")
        if len(nxt) > 1 and node.status is Status.FAILURE and _is_fallback(node):
            others = ", ".join(c.path for c in nxt[1:])
            lines.append(f"{'  ' * (depth + 1)}(then tried, and failed too: {others})")
        # a selector fails when every child failed: the first failure is the cause the others answered
        node = nxt[0] if nxt else None
        depth += 1
    return lines
