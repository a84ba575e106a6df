"""What a plan is made of: iron actions, pull actions and rejected items, all in the table frame."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np


def _plain(value):
    """JSON-ready copy: tuples to lists, numpy scalars to floats."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


@dataclass(frozen=True)
class IronAction:
    """One press or slide of the iron.

    ``start``/``end`` are the soleplate centre's xy at the beginning and end
    of the contact (equal for a static press). ``yaw`` is the direction of
    the iron's long axis, V-point first: for a slide it points from ``start``
    to ``end`` so the point leads. ``wrinkle`` is the index of the wrinkle in
    the planner's input list and ``piece`` which piece of it when it was split.

    ``covers`` is the piece of the wrinkle the action irons, (p0, p1) in the
    direction of motion: a slide starts and ends beyond it (the planner's
    overrun, so that its ends get a full pass), a press covers it from its
    midpoint. None means the contact path itself. ``also`` lists the other
    input wrinkles this action irons (detections of the same wrinkle merged
    into ``wrinkle``, see :mod:`skills.planning.merge`).

    ``passes``: how often the iron goes over the piece in this one contact (1 or 2; the planner's rule,
    :meth:`skills.planning.PlannerConfig.passes_for`): a press holds ``passes x press_time``; a slide of two
    passes runs to ``end`` and back to ``start`` at press depth, lifting where it began (:attr:`exit`).
    ``height``: the wrinkle's standing height measured in the scan's fused height map (m; None: not measured),
    which decided ``passes``.
    """

    kind: str  # "static" | "slide"
    start: tuple[float, float]
    end: tuple[float, float]
    yaw: float
    press_depth: float  # m below the cloth surface
    press_time: float  # s held at depth (static press)
    speed: float  # m/s along the slide
    wrinkle: int = 0
    piece: int = 0
    probability: float = 1.0
    covers: tuple[tuple[float, float], tuple[float, float]] | None = None
    also: tuple[int, ...] = ()
    passes: int = 1
    height: float | None = None

    @property
    def exit(self) -> tuple[float, float]:
        """Where the sole centre leaves the cloth: ``end``, or ``start`` for a slide of two passes (there and back)."""
        return self.start if self.kind == "slide" and self.passes % 2 == 0 else self.end

    @property
    def dwell(self) -> float:
        """How long a static press holds at depth (s): ``passes x press_time``."""
        return self.passes * self.press_time

    @property
    def length(self) -> float:
        """Length of the sole centre's contact path (m; 0 for a press)."""
        return float(np.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1]))

    @property
    def target(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """The wrinkle piece ironed, (p0, p1) in the direction of motion (``covers``, else start/end)."""
        return self.covers if self.covers is not None else (tuple(self.start), tuple(self.end))

    @property
    def target_length(self) -> float:
        """Length of the wrinkle piece ironed (m)."""
        (x0, y0), (x1, y1) = self.target
        return float(np.hypot(x1 - x0, y1 - y0))

    @property
    def label(self) -> str:
        return f"iron wrinkle {self.wrinkle}" + (f".{self.piece}" if self.piece else "")

    def as_dict(self) -> dict:
        """JSON-ready mapping (for run reports)."""
        return _plain({"type": "iron", **asdict(self)})

    def reversed(self) -> "IronAction":
        """The same action run the other way (a slide's V-point leads the other way; a press turns 180 deg)."""
        yaw = float(np.arctan2(np.sin(self.yaw + np.pi), np.cos(self.yaw + np.pi)))
        covers = None if self.covers is None else (self.covers[1], self.covers[0])
        return IronAction(self.kind, self.end, self.start, yaw, self.press_depth, self.press_time,
                          self.speed, self.wrinkle, self.piece, self.probability, covers, self.also, self.passes,
                          self.height)


@dataclass(frozen=True)
class PullAction:
    """Grasp the cloth edge at ``grasp`` with ``arm`` and pull it ``distance`` metres along ``direction``.

    ``yaw`` is the gripper's x axis on the table (the gripper points down).
    """

    arm: str
    bump: int
    grasp: tuple[float, float]
    direction: tuple[float, float]  # unit vector, outward
    distance: float
    excess: float  # the bump's excess length (arc minus chord) the pull takes up
    yaw: float = 0.0

    @property
    def end(self) -> tuple[float, float]:
        return (self.grasp[0] + self.distance * self.direction[0],
                self.grasp[1] + self.distance * self.direction[1])

    @property
    def label(self) -> str:
        return f"pull bump {self.bump}"

    def as_dict(self) -> dict:
        """JSON-ready mapping (for run reports)."""
        return _plain({"type": "pull", **asdict(self), "end": self.end})


@dataclass(frozen=True)
class RestAction:
    """With the iron arm, set the iron down on the rig's iron rest (``kind`` "set_down": the arm is then free to
    pull) or take it back ("take_back")."""

    kind: str  # "set_down" | "take_back"
    arm: str

    def __post_init__(self):
        if self.kind not in ("set_down", "take_back"):
            raise ValueError(f"RestAction kind is set_down or take_back, not {self.kind!r}")

    @property
    def label(self) -> str:
        return "set the iron down on its rest" if self.kind == "set_down" else "take the iron back from its rest"

    def as_dict(self) -> dict:
        return {"type": "rest", **asdict(self)}


@dataclass(frozen=True)
class ParkAction:
    """Bring ``arm`` back to its home posture (the iron to its park after ironing, clear of the camera and of
    the other arm)."""

    arm: str

    @property
    def label(self) -> str:
        return f"park the {self.arm} arm"

    def as_dict(self) -> dict:
        return {"type": "park", **asdict(self)}


Action = IronAction | PullAction | RestAction | ParkAction

# The checks that can refuse an item (Rejected.check), for reports: what refused it, in one word
CHECKS = ("threshold", "merged", "work_area", "reach", "keep_out", "max_pull", "cloth_edge", "table", "tried",
          "order", "motion", "pull_first")


@dataclass(frozen=True)
class Rejected:
    """An item the planner dropped: ``what`` names it (``wrinkle 2``, ``bump 0``), ``reason`` says why and
    ``check`` which check refused it (one of :data:`CHECKS`)."""

    what: str
    reason: str
    action: IronAction | PullAction | None = None
    check: str = ""

    def as_dict(self) -> dict:
        return {"what": self.what, "reason": self.reason, "check": self.check,
                "action": self.action.as_dict() if self.action is not None else None}
