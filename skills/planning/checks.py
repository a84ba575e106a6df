"""What the planners ask of a reachability model, and the checks every action passes.

The planners never import the controller: they take any object with the two
methods of :class:`Reach` (``skills.control.BaxterController(...).reach`` is
one; without one, only the work-area checks are made) and, to give every
action its motion, one with those of :class:`Motions` (the controller itself).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np


@dataclass(frozen=True)
class ReachCheck:
    """Whether a tool pose is reachable, and the IK's residual there (m, deg)."""

    ok: bool
    position_error: float = 0.0
    angle_error: float = 0.0
    note: str = ""  # why a pose within the IK tolerance is still refused (e.g. the arms would touch)

    def describe(self) -> str:
        text = f"residual {1000 * self.position_error:.1f} mm, {self.angle_error:.1f} deg"
        return f"{text}; {self.note}" if self.note else text


class Reach(Protocol):
    def check_iron(self, xy: tuple[float, float], yaw: float, z: float = 0.0) -> ReachCheck:
        """Can the iron arm put the sole flat at (x, y, z) with its V-point at ``yaw``?"""

    def check_grasp(self, xy: tuple[float, float], yaw: float, z: float = 0.0, arm: str | None = None) -> ReachCheck:
        """Can ``arm`` (default: the free arm) put its gripper, pointing down, at (x, y, z) with its x axis at
        ``yaw``, clear of the other arm at its park?"""


class Motions(Protocol):
    """What the planners ask of a controller to give each action its motion (``BaxterController`` is one)."""

    def trajectory_for(self, action, q_start, *, iron_on_rest: bool = False, surface=None, lift_extra: float = 0.0):
        """The motion of ``action`` from joint positions ``q_start``: an object with ``ok`` (and then
        ``duration``, ``final_positions``) or ``reason``. ``lift_extra``: an iron action's lift ends this
        much higher."""

    def home_configuration(self):
        """The joint positions of both arms at their parks."""

    def soleplate_pose(self, q):
        """4x4 pose of the iron's sole at joint positions ``q``."""


@dataclass(frozen=True)
class Rect:
    """An axis-aligned rectangle of the table (work area, cloth)."""

    min: tuple[float, float]
    max: tuple[float, float]

    def __post_init__(self):
        if not (self.max[0] > self.min[0] and self.max[1] > self.min[1]):
            raise ValueError(f"rectangle min {self.min} must be below max {self.max} on both axes")

    @classmethod
    def of(cls, value) -> "Rect":
        """From a Rect, a ``{min: [x, y], max: [x, y]}`` mapping or a ``((x0, y0), (x1, y1))`` pair."""
        if isinstance(value, Rect):
            return value
        if isinstance(value, dict):
            lo, hi = value.get("min"), value.get("max")
        else:
            lo, hi = value
        return cls((float(lo[0]), float(lo[1])), (float(hi[0]), float(hi[1])))

    def contains(self, p, tol: float = 1e-9) -> bool:
        return (self.min[0] - tol <= p[0] <= self.max[0] + tol) and (self.min[1] - tol <= p[1] <= self.max[1] + tol)

    def exit_distance(self, p, d) -> float:
        """Distance from ``p`` (inside) along unit direction ``d`` to the boundary."""
        ts = []
        for k in range(2):
            if d[k] > 1e-12:
                ts.append((self.max[k] - p[k]) / d[k])
            elif d[k] < -1e-12:
                ts.append((self.min[k] - p[k]) / d[k])
        return float(min(ts)) if ts else float("inf")


def sample_segment(p0, p1, step: float) -> list[tuple[float, float]]:
    """Points from p0 to p1 (both included) no more than ``step`` apart."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    n = max(1, int(np.ceil(np.linalg.norm(p1 - p0) / step)))
    return [tuple(p0 + (p1 - p0) * k / n) for k in range(n + 1)]
