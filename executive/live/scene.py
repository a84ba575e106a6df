"""The cloth as the live view and the recording show it: what the blackboard and the rig say, as JSON.

The blackboard is searched by what values *are*, not by their keys (a tree
may name and scope them as it likes): an analysis has ``bumps`` and
``wrinkles``; a pull plan has ``actions`` that grasp; an ironing plan has
``actions`` that press or slide; the light images are a list of camera frames
(with ``image`` and ``lights``) under a key that does not name references.
Typed objects are read through their attributes and documents (``to_json``,
``as_dict``), a tick log's JSON renderings through their fields, both
defensively: what cannot be read is left out, never raised.

Coordinates are the table frame's, metres. The rig's side (iron pose,
contact, gripper, ground truth) comes from the simulated world when there is
one, else from the robot's joint state through the controller's kinematics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..jsondata import jsonable

DEFAULT_WORK_AREA = ((-0.30, -0.25), (0.30, 0.25))


@dataclass
class Found:
    """One blackboard value the cloth view uses."""

    key: str
    value: Any
    tick: int  # the tick it last changed (0: before the first)


def role_of(key: str, value: Any) -> str | None:
    """``analysis``, ``pull_plan``, ``iron_plan``, ``light_images`` or None."""
    try:
        if _get(value, "bumps") is not None and _get(value, "wrinkles") is not None:
            return "analysis"
        actions = _get(value, "actions")
        if actions is not None and _get(value, "rejected") is not None:
            return _plan_kind(value, actions)
        if isinstance(value, (list, tuple)) and 0 < len(value) <= 4 and all(_is_frame(v) for v in value):
            last = key.rsplit("/", 1)[-1].lower()
            return None if "ref" in last else "light_images"
    except Exception:
        return None
    return None


def _plan_kind(plan: Any, actions: Any) -> str:
    first = actions[0] if len(actions) else None
    if first is not None:
        return "pull_plan" if _get(first, "grasp") is not None else "iron_plan"
    name = str(_get(plan, "type") or type(plan).__name__).lower()
    return "pull_plan" if "pull" in name else "iron_plan"


def _is_frame(v: Any) -> bool:
    return isinstance(getattr(v, "image", None), np.ndarray) and hasattr(v, "lights")


def _get(obj: Any, name: str) -> Any:
    """``obj.name`` or ``obj[name]`` (typed objects and their JSON renderings alike), else None."""
    if isinstance(obj, dict):
        return obj.get(name)
    return getattr(obj, name, None)


def find(storage: dict, changed: dict[str, int]) -> dict[str, Found]:
    """The latest value of each role on the blackboard (the most recently changed key wins)."""
    found: dict[str, Found] = {}
    for key, value in list(storage.items()):
        role = role_of(key, value)
        if role is None:
            continue
        tick = changed.get(key, 0)
        if role not in found or tick > found[role].tick:
            found[role] = Found(key, value, tick)
    return found


# ------------------------------------------------------------ analysis
def analysis_json(value: Any) -> dict | None:
    """Bumps (with ``pull``), wrinkles (with P and ``iron``) and the cloth's outline of an analysis, typed or a
    JSON rendering; what must be acted on is perception's one rule (:class:`perception.thresholds.Thresholds`)."""
    from perception.thresholds import Thresholds

    try:
        data = jsonable(value) if not isinstance(value, dict) else value
        config = data.get("config") if isinstance(data.get("config"), dict) else {}
        try:
            rule = Thresholds.from_json({**config, **data})
        except (TypeError, ValueError):
            rule = Thresholds()
        bumps = []
        for i, b in enumerate(data.get("bumps") or []):
            center, axes = _pair(b.get("center")), _pair(b.get("axes"))
            if center is None:
                continue
            height, volume = _num(b.get("height"), 0.0), _num(b.get("volume"), 0.0)
            bumps.append({"index": i, "center": center, "axes": axes or [0.0, 0.0],
                          "angle": _num(b.get("angle"), 0.0), "height": height, "volume": volume,
                          "pull": rule.pulls(height, volume)})
        wrinkles = []
        for i, w in enumerate(data.get("wrinkles") or []):
            p0, p1 = _pair(w.get("p0")), _pair(w.get("p1"))
            if p0 is None or p1 is None:
                continue
            R, Q = _num(w.get("R"), None), _num(w.get("Q"), None)
            P = _num(w.get("probability"), R * Q if R is not None and Q is not None else 0.0)
            wrinkles.append({"index": i, "p0": p0, "p1": p1, "P": P, "R": R, "Q": Q,
                             "length": math.dist(p0, p1), "iron": rule.irons(P)})
        cloth = data.get("cloth") if isinstance(data.get("cloth"), dict) else {}
        outline = [p for p in (_pair(q) for q in cloth.get("outline") or []) if p is not None]
        return {"threshold": rule.iron_probability,
                "clear": bool(data.get("clear", not any(b["pull"] for b in bumps)
                                   and not any(w["iron"] for w in wrinkles))),
                "bumps": bumps, "wrinkles": wrinkles, "outline": outline}
    except Exception:
        return None


def height_map_of(value: Any):
    """(height, valid, origin, cell) of a typed analysis's height map, else None."""
    hm = getattr(value, "height_map", None)
    height = getattr(hm, "height", None)
    if not isinstance(height, np.ndarray) or height.ndim != 2:
        return None
    valid = getattr(hm, "valid", None)
    if not isinstance(valid, np.ndarray) or valid.shape != height.shape:
        valid = np.isfinite(height)
    try:
        origin = (float(hm.origin[0]), float(hm.origin[1]))
        cell = float(hm.cell)
    except Exception:
        return None
    return height, valid, origin, cell


def extent(origin: tuple, cell: float, shape: tuple) -> list[float]:
    """[x0, y0, x1, y1] covered by a height map."""
    return [origin[0], origin[1], origin[0] + shape[1] * cell, origin[1] + shape[0] * cell]


def table_to_pixel(x: float, y: float, origin: tuple, cell: float, rows: int) -> tuple[float, float]:
    """Table (x, y) -> pixel (u, v) of the height-map image drawn with +y up (row 0 is the largest y)."""
    return (x - origin[0]) / cell, rows - (y - origin[1]) / cell


# ------------------------------------------------------------ plans
def plan_json(value: Any) -> dict | None:
    """A plan's actions in order (``order`` 1-based, ``label``), its rejected items and travel."""
    try:
        actions = []
        for i, a in enumerate(_get(value, "actions") or []):
            d = jsonable(a) if not isinstance(a, dict) else dict(a)
            label = getattr(a, "label", None) or _label(d)
            entry = {"order": i + 1, "label": label}
            for k in ("kind", "arm", "bump", "wrinkle", "piece", "yaw", "probability", "distance"):
                if k in d:
                    entry[k] = d[k]
            for k in ("grasp", "end", "start", "direction"):
                p = _pair(d.get(k))
                if p is not None:
                    entry[k] = p
            if "end" not in entry and "grasp" in entry and "direction" in entry:
                g, u, dist = entry["grasp"], entry["direction"], _num(d.get("distance"), 0.0)
                entry["end"] = [g[0] + dist * u[0], g[1] + dist * u[1]]
            covers = d.get("covers")
            if isinstance(covers, (list, tuple)) and len(covers) == 2:
                entry["covers"] = [_pair(covers[0]), _pair(covers[1])]
            actions.append(entry)
        rejected = [{"what": str(_get(r, "what")), "reason": str(_get(r, "reason"))}
                    for r in (_get(value, "rejected") or [])]
        out = {"actions": actions, "rejected": rejected}
        travel = _num(_get(value, "travel"), None)
        if travel is not None:
            out["travel"] = travel
        return out
    except Exception:
        return None


def _label(d: dict) -> str:
    if "grasp" in d:
        return f"pull bump {d.get('bump', '?')}"
    piece = d.get("piece") or 0
    return f"iron wrinkle {d.get('wrinkle', '?')}" + (f".{piece}" if piece else "")


# ------------------------------------------------------------ the rig
def pose_json(T: Any) -> dict | None:
    """{xy, z, yaw} of a 4x4 table-frame pose."""
    try:
        T = np.asarray(T, dtype=float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            return None
        return {"xy": [float(T[0, 3]), float(T[1, 3])], "z": float(T[2, 3]),
                "yaw": float(math.atan2(T[1, 0], T[0, 0]))}
    except Exception:
        return None


@dataclass
class RigState:
    """What the rig looks like now: poses (4x4, table frame), contact, joint state; None when unknown."""

    time: float
    sole: np.ndarray | None = None
    gripper: np.ndarray | None = None
    gripper_closed: bool | None = None
    contact: dict | None = None
    hot: bool | None = None
    joints: Any = None  # a drivers.base.JointState
    truth: dict | None = None

    def to_json(self) -> dict:
        iron = pose_json(self.sole) if self.sole is not None else None
        if iron is not None:
            iron.update(self.contact or {})
            if self.hot is not None:
                iron["hot"] = self.hot
        gripper = pose_json(self.gripper) if self.gripper is not None else None
        if gripper is not None and self.gripper_closed is not None:
            gripper["closed"] = self.gripper_closed
        return {"iron": iron, "gripper": gripper, "truth": self.truth}


def rig_state(drivers: Any, world: Any, now: float, *, truth: bool = True, joints: bool = True) -> RigState:
    """Read the rig (in the tick thread: drivers and the world are not thread-safe).

    The poses come from the simulated world when there is one, else from the
    joint state through the controller's kinematics (so ``joints=False`` only
    skips reading them where a world gives the poses); ``truth`` adds the
    world's ground truth (about half a millisecond).
    """
    state = RigState(now)
    robot = getattr(drivers, "robot", None)
    if robot is not None and (joints or world is None):
        try:
            state.joints = robot.joint_state()
        except Exception:
            state.joints = None
    if world is not None:
        try:
            state.sole = np.array(world.sole_pose)
            state.gripper = np.array(world.tip_pose)
            c = world.iron_contact()
            state.contact = {"touching": bool(c.touching), "pressed": bool(c.pressed), "depth": float(c.depth)}
            state.hot = bool(world.iron_hot)
            state.gripper_closed = bool(world.arms.grippers.get(world.rig.pull_arm))
        except Exception:
            pass
        if truth:
            state.truth = truth_json(world)
    elif state.joints is not None:
        controller = (getattr(drivers, "extra", None) or {}).get("controller")
        if controller is not None:
            try:
                state.sole = controller.soleplate_pose(state.joints)
                state.gripper = controller.gripper_pose(state.joints)
            except Exception:
                pass
    return state


def truth_json(world: Any) -> dict | None:
    """The simulated cloth's ground truth now: its rectangle, wrinkles, bumps and scorch marks."""
    try:
        t = world.truth()
    except Exception:
        return None
    cloth = t.get("cloth", {})
    return {"cloth": {"min": cloth.get("min"), "max": cloth.get("max"), "outline": cloth.get("outline")},
            "wrinkles": [{"p0": w["p0"], "p1": w["p1"], "polyline": w.get("polyline") or [w["p0"], w["p1"]],
                          "max_height": w.get("max_height"), "origin": w.get("origin")}
                         for w in t.get("wrinkles", [])],
            "bumps": [{"center": b["center"], "sigma": b.get("sigma"), "angle": b.get("angle", 0.0),
                       "height": b.get("height")} for b in t.get("bumps", [])],
            "scorch_marks": t.get("scorch_marks", [])[:50]}


# ------------------------------------------------------------ camera
def project(frame: Any, points: np.ndarray) -> np.ndarray | None:
    """Table points (N, 3) -> pixels (N, 2) in a camera frame's image (pinhole, undistorted); None if unknown.

    Points behind the camera come out as NaN.
    """
    try:
        K = frame.intrinsics
        T = np.asarray(frame.T_table_camera, dtype=float)
        P = np.linalg.inv(T) @ np.c_[points, np.ones(len(points))].T
        z = P[2]
        with np.errstate(all="ignore"):
            u = np.where(z > 1e-6, K.fx * P[0] / z + K.cx, np.nan)
            v = np.where(z > 1e-6, K.fy * P[1] / z + K.cy, np.nan)
        return np.c_[u, v]
    except Exception:
        return None


def cloth_top(height_map) -> float:
    """The cloth's typical height (m): the median of the valid cells above the table, else 0."""
    if height_map is None:
        return 0.0
    height, valid = height_map[0], height_map[1]
    vals = height[valid & np.isfinite(height)]
    return float(np.median(vals)) if vals.size else 0.0


# ------------------------------------------------------------ helpers
def _num(v: Any, default):
    try:
        f = float(v)
        return f if math.isfinite(f) else default
    except (TypeError, ValueError):
        return default


def _pair(v: Any) -> list[float] | None:
    try:
        if len(v) >= 2:
            x, y = float(v[0]), float(v[1])
            if math.isfinite(x) and math.isfinite(y):
                return [x, y]
    except (TypeError, ValueError):
        pass
    return None
