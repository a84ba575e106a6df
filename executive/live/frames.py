"""What the page shows at one moment, taken from a running session or a replayed tick log.

Two steps, in two threads:

1. :meth:`LiveSource.capture` (in the tick thread, where the tree, the
   blackboard and the drivers may be read safely) takes a :class:`Snapshot`:
   the YAML-level statuses and feedback (:func:`executive.views.live_view`),
   a shallow copy of the blackboard with the tick each key last changed, and
   the rig's poses. It copies references, never values: microseconds.
2. :class:`FrameBuilder` (in the live view's publisher thread) turns a
   snapshot into the ``frame`` event's JSON (format in docs/live.md): the
   running path, the ``why`` chain, blackboard previews, the cloth. Values
   already converted are cached by identity.

:class:`ReplaySource` takes the same snapshots from a :class:`~executive.replay.Replay`.
"""

from __future__ import annotations

import bisect
import dataclasses
import itertools
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
import py_trees
from py_trees.common import Status

from ..views import View, live_view, logged_view, why
from . import images, scene
from .values import preview

FORMAT = "ironing-live/1"
TRUTH_PERIOD = 0.5  # s of wall time between two readings of the simulated ground truth (half a millisecond each)
_MISSING = object()


@dataclass
class Snapshot:
    tick: int
    time: float
    root: View
    storage: dict  # live objects (run, debug) or the log's JSON renderings (replay)
    changed: dict[str, int]  # key -> the tick it last changed
    writers: dict[str, str]  # key -> what wrote it last, where known
    state: str  # waiting | running | paused | ended
    rig: scene.RigState | None = None
    debug: dict | None = None  # breakpoints, stopped_at, mid_tick
    replay: dict | None = None  # index, count
    end: dict | None = None


def tree_nodes(yaml_entries: list[dict]) -> list[dict]:
    """The ``tree`` event's node list from the tick log's ``yaml`` entries (one format for live and replay)."""
    out = []
    for e in yaml_entries:
        path = e["path"]
        wrappers = [p.split("@", 1)[1] for p in e.get("parts", [])[1:] if "@" in p]
        out.append({"path": path, "name": path.rsplit("/", 1)[-1], "type": e.get("type", ""),
                    "parent": e.get("parent"), "trivial": bool(e.get("trivial")), "wrappers": wrappers})
    return out


def breakpoints_of(target: Any) -> list[dict]:
    """The breakpoints of a Debugger (``Breakpoint`` objects) or a Replay (``(path, on)`` pairs)."""
    out = []
    for bid, bp in list(getattr(target, "breaks", {}).items()):
        if isinstance(bp, tuple):
            path, on = bp
            out.append({"id": bid, "path": path, "when": "change", "on": on})
        else:
            on = getattr(bp, "on", None)
            out.append({"id": bid, "path": bp.path, "when": bp.when, "on": on.name if on is not None else None})
    return out


class LiveSource:
    """Snapshots of a running :class:`~executive.runner.Session`; :meth:`note` is called for every tick."""

    def __init__(self, session: Any, *, rig: bool = True):
        self.session = session
        self.built = session.built
        self.rig = rig
        self._last: dict = {}
        self.changed: dict[str, int] = {}
        self.writers: dict[str, str] = {}
        self.target: Any = None  # a Debugger, for breakpoints
        self._rig: scene.RigState | None = None
        self._truth_at = -TRUTH_PERIOD  # when the ground truth was last read (wall clock)
        self.note(None)

    def yaml_entries(self) -> list[dict]:
        from ..ticklog import yaml_nodes

        return yaml_nodes(self.built)

    def note(self, record: Any) -> None:
        """Track which blackboard keys changed on this tick (by identity: no value is compared or copied)."""
        tick = self.session.ticker.count
        storage = py_trees.blackboard.Blackboard.storage
        last = self._last
        if len(last) != len(storage) or any(last.get(k, _MISSING) is not v for k, v in storage.items()):
            for k, v in storage.items():
                if last.get(k, _MISSING) is not v:
                    self.changed[k] = tick
            for k in last.keys() - storage.keys():
                self.changed[k] = tick
            self._last = dict(storage)
        if record is not None:
            for w in record.writes:
                self.writers[w["key"]] = w["by"]

    def capture(self, state: str, end: dict | None = None) -> Snapshot:
        """A snapshot now; the rig is not read once the run has ended (its drivers are shut down)."""
        s = self.session
        root = live_view(self.built, s.ticker.message)
        debug = None
        if self.target is not None:
            stopped = getattr(self.target, "stopped_at", None)
            debug = {"breakpoints": breakpoints_of(self.target), "mid_tick": bool(s.ticker.mid_tick),
                     "stopped_at": {"when": stopped[0], "path": stopped[1]} if stopped else None,
                     "finished": getattr(getattr(self.target, "finished", None), "name", None)}
        rig = None
        if self.rig and end is None and s.up:
            now = time.monotonic()
            fresh = now - self._truth_at >= TRUTH_PERIOD
            rig = scene.rig_state(s.drivers, s.world, s.clock.now(), truth=fresh, joints=False)
            if fresh:
                self._truth_at = now
            elif self._rig is not None:
                rig.truth = self._rig.truth
            self._rig = rig
        elif self.rig and self._rig is not None:  # the drivers are down: the last poses, the cloth's truth now
            rig = dataclasses.replace(self._rig, truth=scene.truth_json(s.world) if s.world is not None else None)
        return Snapshot(s.ticker.count, s.clock.now(), root, dict(self._last), dict(self.changed),
                        dict(self.writers), state, rig, debug, None, end)


class ReplaySource:
    """Snapshots of a :class:`~executive.replay.Replay` at its current record."""

    def __init__(self, replay: Any):
        self.replay = replay
        self.target = replay
        records = replay.records
        self._ticks: list[int] = []  # the tick each record stands at (a halt: the last tick before it)
        self._writes: dict[str, list[tuple[int, str]]] = {}  # key -> [(record index, by)] in order
        for i, rec in enumerate(records):
            self._ticks.append(rec["tick"] if rec["type"] == "tick" else (self._ticks[-1] if self._ticks else 0))
            for w in rec["writes"]:
                self._writes.setdefault(w["key"], []).append((i, w.get("by", "")))

    def yaml_entries(self) -> list[dict]:
        return self.replay.yaml

    def records(self) -> list[list]:
        """[tick, time, type] of every record, for the timeline."""
        return [[r["tick"], r["time"], r["type"]] for r in self.replay.records]

    def capture(self, state: str = "paused", end: dict | None = None) -> Snapshot:
        r = self.replay
        i = r.index
        changed, writers = {}, {}
        for key in r.storage:
            writes = self._writes.get(key, [])
            n = bisect.bisect_right(writes, (i, "\uffff"))
            if n:
                changed[key], writers[key] = self._ticks[writes[n - 1][0]], writes[n - 1][1]
        record = r.records[i] if i >= 0 else None
        debug = {"breakpoints": breakpoints_of(r), "mid_tick": False, "stopped_at": None, "finished": None}
        return Snapshot(self._ticks[i] if i >= 0 else 0, record["time"] if record else 0.0,
                        logged_view(r.yaml, r.statuses, r.messages), dict(r.storage), changed, writers, state,
                        None, debug, {"index": i, "count": len(r.records)}, end)


# ------------------------------------------------------------ frames
@dataclass
class _Cached:
    ref: Any  # keeps the object alive, so its id is not reused while cached
    data: Any


@dataclass
class FrameBuilder:
    """Turns snapshots into frame dicts; registers the pictures they refer to with ``add_image``."""

    add_image: Callable[[str, Callable[[], tuple[bytes, str]]], None]
    _previews: dict[str, _Cached] = field(default_factory=dict)
    _cloth: dict[str, _Cached] = field(default_factory=dict)
    _names: Any = field(default_factory=itertools.count)

    def build(self, snap: Snapshot, seq: int) -> dict:
        statuses, messages, running = {}, {}, []
        _walk(snap.root, statuses, messages, running)
        chain = running_chain(snap.root)
        frame = {
            "seq": seq, "tick": snap.tick, "time": round(float(snap.time), 6), "state": snap.state,
            "root": snap.root.status.name, "statuses": statuses, "messages": messages, "running": running,
            "chain": chain, "feedback": messages.get(chain[-1], "") if chain else "",
            "why": why(snap.root), "blackboard": self._blackboard(snap), "cloth": self._cloth_json(snap),
        }
        if snap.debug is not None:
            frame["debug"] = snap.debug
        if snap.replay is not None:
            frame["replay"] = snap.replay
        if snap.end is not None:
            frame["end"] = snap.end
        return frame

    # ---------------------------------------------------- blackboard
    def _blackboard(self, snap: Snapshot) -> list[dict]:
        rows = []
        seen = set()
        for key in sorted(snap.storage):
            value = snap.storage[key]
            cached = self._previews.get(key)
            if cached is None or cached.ref is not value:
                cached = self._previews[key] = _Cached(value, preview(value))
            seen.add(key)
            row = {"key": key, "value": cached.data, "changed": snap.changed.get(key, 0)}
            if key in snap.writers:
                row["by"] = snap.writers[key]
            rows.append(row)
        for key in list(self._previews):
            if key not in seen:
                del self._previews[key]
        return rows

    # ---------------------------------------------------- cloth
    def _cached(self, role: str, found: scene.Found | None, make: Callable[[Any], Any]) -> Any:
        if found is None:
            self._cloth.pop(role, None)
            return None
        c = self._cloth.get(role)
        if c is None or c.ref is not found.value:
            c = self._cloth[role] = _Cached(found.value, make(found.value))
        return c.data

    def _cloth_json(self, snap: Snapshot) -> dict:
        found = scene.find(snap.storage, snap.changed)
        analysis = self._cached("analysis", found.get("analysis"), self._analysis)
        lights = found.get("light_images")
        light_json = self._cached("light_images", lights, self._lights)
        if light_json and analysis and analysis["detections"]:
            key = (id(lights.value), id(found["analysis"].value))
            c = self._cloth.get("overlay")
            if c is None or c.ref != key:
                c = self._cloth["overlay"] = _Cached(key, _overlays(lights.value, analysis))
            light_json = [dict(entry, **overlay) for entry, overlay in zip(light_json, c.data)]
        pulls = self._cached("pull_plan", found.get("pull_plan"), scene.plan_json)
        irons = self._cached("iron_plan", found.get("iron_plan"), scene.plan_json)
        out = {"work_area": analysis["work_area"] if analysis else [list(p) for p in scene.DEFAULT_WORK_AREA],
               "analysis": analysis["detections"] if analysis else None,
               "height_map": analysis["height_map"] if analysis else None,
               "lights": light_json or [], "pulls": pulls, "irons": irons,
               "keys": {role: f.key for role, f in found.items()}}
        if snap.rig is not None:
            out.update(snap.rig.to_json())
        return out

    def _analysis(self, value: Any) -> dict:
        detections = scene.analysis_json(value)
        hm = scene.height_map_of(value)
        out = {"detections": detections, "height_map": None, "top": scene.cloth_top(hm),
               "work_area": [list(p) for p in scene.DEFAULT_WORK_AREA]}
        if hm is not None:
            height, valid, origin, cell = hm
            limits = images.height_range(height, valid)
            name = f"height-{next(self._names)}.png"
            self.add_image(name, lambda: (images.png(images.height_bgra(height, valid, limits)), "image/png"))
            box = scene.extent(origin, cell, height.shape)
            out["height_map"] = {"image": name, "extent": box, "range": list(limits), "shape": list(height.shape)}
            out["work_area"] = [box[:2], box[2:]]
        return out

    def _lights(self, frames: Any) -> list[dict]:
        out = []
        for i, f in enumerate(frames):
            image = f.image
            name = f"light-{next(self._names)}.jpg"
            self.add_image(name, lambda image=image: (images.jpeg(images.light_preview(image)[0]), "image/jpeg"))
            lamps = [k + 1 for k, on in enumerate(getattr(f, "lights", ())) if on]
            out.append({"image": name, "lamp": lamps[0] if len(lamps) == 1 else i + 1,
                        "width": int(image.shape[1]), "height": int(image.shape[0])})
        return out


def _overlays(frames: Any, analysis: dict) -> list[dict]:
    """Per light image: the detections projected into it (pixels of the full-size image)."""
    top = analysis["top"]
    det = analysis["detections"]
    out = []
    for f in frames:
        w = [(d["p0"], d["p1"]) for d in det["wrinkles"]]
        pts = np.array([[*p, top] for seg in w for p in seg] + [[*b["center"], top] for b in det["bumps"]],
                       dtype=float).reshape(-1, 3)
        px = scene.project(f, pts) if len(pts) else np.zeros((0, 2))
        if px is None:
            out.append({})
            continue
        px = np.round(px, 1)
        n = 2 * len(w)
        segs = [px[i: i + 2].ravel().tolist() for i in range(0, n, 2)]
        out.append({"wrinkles_px": [s if np.all(np.isfinite(s)) else None for s in segs],
                    "bumps_px": [p.tolist() if np.all(np.isfinite(p)) else None for p in px[n:]]})
    return out


def _walk(view: View, statuses: dict, messages: dict, running: list) -> None:
    statuses[view.path] = view.status.name
    if view.message and view.status is not Status.INVALID:
        messages[view.path] = view.message
    if view.status is Status.RUNNING:
        running.append(view.path)
    for c in view.children:
        _walk(c, statuses, messages, running)


def running_chain(root: View) -> list[str]:
    """The root and, while a node runs, its first running child: where the tree is now."""
    chain = []
    node = root
    while node is not None and node.status is Status.RUNNING:
        chain.append(node.path)
        node = next((c for c in node.children if c.status is Status.RUNNING), None)
    return chain
