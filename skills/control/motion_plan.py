"""The motion of an action as typed data, before IK and timing: tools, pieces, segments.

An action becomes an :class:`ActionPlan`: the :class:`Tool` that moves and
its labelled :class:`SegmentPlan` s, each a sequence of pieces --
:class:`Hold` (stay where it is), :class:`Line` (straight Cartesian lines of
the tool through corner poses), :class:`Approach` (a transit to the pose above
the action's start, by whatever route is clear), :class:`ArmTransit` (one
arm to given joint positions, in joint space) and :class:`Rise` (straight up). :mod:`skills.control.controller`
solves and times them; :func:`iron_plan`, :func:`pull_plan`, :func:`rest_plan`
and :func:`park_plan` say what each kind of action is made of (see the
controller's module doc).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from skills.planning.actions import IronAction, PullAction, RestAction
from skills.planning.pulls import PULL_SPEED
from skills.planning.surface import GRIP_LIFT, LIFT_HEIGHT

from .ik import FrameIK
from .poses import gripper_down_pose, sole_pose

REST_HOVER = 0.03  # m above the iron rest: where the iron (or the bare hand) comes down from and goes back up to (5 -> 3 cm)


@dataclass(frozen=True)
class MotionConfig:
    """Heights, speeds and waits of the motions (metres, seconds).

    ``surface_z`` is the cloth surface in the table frame (a flat cloth lies
    at 0). Cartesian speeds are caps; the joint limits may make a motion slower. How high the iron lifts
    between actions is not one of them: :data:`skills.planning.surface.LIFT_HEIGHT` (more over a bump,
    :meth:`~skills.planning.surface.ClothSurface.lift_over`), read by the planners too; a pull's gripper
    hovers :data:`~skills.planning.surface.GRIP_LIFT` above its grasp height (its fingers are not checked
    against the cloth's bound). ``pull_speed``: :data:`skills.planning.pulls.PULL_SPEED`, which the pull
    planner's cost estimate reads too.
    """

    surface_z: float = 0.0
    transit_speed: float = 0.40
    vertical_speed: float = 0.15
    press_speed: float = 0.10  # m/s into the foam and out of it
    pull_speed: float = PULL_SPEED
    cartesian_accel: float = 1.0
    grasp_height: float = 0.01
    grasp_time: float = 0.5
    release_time: float = 0.3
    path_step: float = 0.02  # m between IK waypoints of a Cartesian line (tracking error unchanged from 1 cm: 0.035 mm)
    angle_step: float = 0.05
    arm_clearance: float = 0.03  # m: closer than this between the arms (or iron and other arm) is refused
    clearance_every: int = 0  # > 0: also check the clearance at least every n-th 100 Hz sample (see clearance.py)


@dataclass(frozen=True)
class Tool:
    """A frame on one arm that the IK places: the iron's soleplate (``kind`` "iron") or a gripper pointing
    down ("grip")."""

    kind: str
    arm: str
    frame: str
    ik: FrameIK


@dataclass(frozen=True)
class Hold:
    """Stay where the tool is for ``seconds``."""

    seconds: float


@dataclass(frozen=True)
class Line:
    """Straight Cartesian lines of the tool through ``corners`` (4x4 poses), at most ``speed`` m/s: one
    speed for all, or one per line (``len(corners) - 1``). The tool stops at the ends only: through an
    inner corner it goes on at the lower of its two lines' speeds (keep such corners collinear, e.g. a
    descent that slows to the press speed where it meets the cloth)."""

    corners: tuple[np.ndarray, ...]
    speed: float | tuple[float, ...]

    def __post_init__(self):
        if not isinstance(self.speed, (int, float)) and len(self.speed) != len(self.corners) - 1:
            raise ValueError(f"a line through {len(self.corners)} corners takes one speed or "
                             f"{len(self.corners) - 1}, not {len(self.speed)}")


@dataclass(frozen=True)
class Approach:
    """A transit to ``target`` (the pose above an action's start): joint space where that is clear, else
    a Cartesian line, else through another IK branch (see ``PathSolver.approach``)."""

    target: np.ndarray
    speed: float


@dataclass(frozen=True)
class ArmTransit:
    """``arm`` goes to its joint positions in the 14-vector ``q``, in joint space, clear of the cloth."""

    arm: str
    q: np.ndarray
    speed: float


@dataclass(frozen=True)
class Rise:
    """Straight up, flat as it is, to ``z`` (table frame) if the tool is lower."""

    z: float
    speed: float


Piece = Hold | Line | Approach | ArmTransit | Rise


SOLE_CHECKS = ("clear", "flat", "contact", "free")


@dataclass(frozen=True)
class SegmentPlan:
    """One tick-visible segment: its pieces in order; ``contact`` when the iron is meant to touch the cloth
    in it (all of it, or from where it comes down onto the cloth, or until it leaves it); ``gripper``
    ("open" / "closed") is set before it runs. ``sole`` says what the iron may do meanwhile
    (:mod:`skills.control.contact`): "clear" -- its whole footprint keeps the margin above the cloth;
    "flat" -- it goes straight down to (and into) a planned contact or up from it, flat; "contact" -- on the
    cloth as planned; "free" -- the arm does not carry the iron. A contact segment's sole is "contact" or
    "flat"; consecutive contact segments are one contact."""

    label: str
    pieces: tuple[Piece, ...]
    contact: bool = False
    gripper: str | None = None
    sole: str = "clear"

    def __post_init__(self):
        if self.sole not in SOLE_CHECKS:
            raise ValueError(f"segment {self.label}: sole is one of {SOLE_CHECKS}, not {self.sole!r}")
        if self.sole == "contact" and not self.contact:
            raise ValueError(f"segment {self.label}: a segment whose sole is 'contact' is a contact segment")
        if self.contact and self.sole not in ("contact", "flat"):
            raise ValueError(f"segment {self.label}: a contact segment's sole is 'contact' or 'flat', "
                             f"not {self.sole!r}")


@dataclass(frozen=True)
class ActionPlan:
    """What one action is made of. ``above_start`` is the pose above its start (its other IK branches are
    tried through it when the plan fails from the branch the arm is on); ``floor_z`` is the lowest the tool
    may go outside contact segments."""

    label: str
    tool: Tool
    segments: tuple[SegmentPlan, ...]
    above_start: np.ndarray
    floor_z: float


def iron_plan(a: IronAction, tool: Tool, m: MotionConfig,
              lifts: tuple[float, float] = (LIFT_HEIGHT, LIFT_HEIGHT)) -> ActionPlan:
    """approach, descend (onto the cloth and into it to press depth), press (hold ``a.dwell`` at depth)
    or slide (at depth, ``a.passes`` times along the piece), lift (out of the cloth and up at ``a.exit``);
    ``lifts``: how high above the surface (m) the sole is over the start and over the exit
    (``ClothSurface.lift_over``)."""
    zs, zp = m.surface_z, m.surface_z - a.press_depth
    (x0, y0), (x1, y1), (xe, ye) = a.start, a.end, a.exit
    above, touch = sole_pose(x0, y0, zs + lifts[0], a.yaw), sole_pose(x0, y0, zs, a.yaw)
    pressed = sole_pose(x0, y0, zp, a.yaw)
    end_pressed = sole_pose(x1, y1, zp, a.yaw)
    exit_pressed, end_touch, end_above = (sole_pose(xe, ye, zp, a.yaw), sole_pose(xe, ye, zs, a.yaw),
                                          sole_pose(xe, ye, zs + lifts[1], a.yaw))
    # down and up without stopping at the cloth's surface: the descent slows to the press speed where the
    # sole meets the cloth and presses in; the lift presses out at the press speed and goes on up (the
    # stops there cost 0.2-0.4 s an action, docs/control.md); the sole is at rest at press depth between
    # (``a.passes``: a press holds every pass at once; a slide goes there and back, stopping at the far end)
    if a.kind == "static":
        contact = SegmentPlan("press", (Hold(a.dwell),), contact=True, sole="contact")
    else:
        ends = [pressed, end_pressed] * a.passes + [pressed]
        contact = SegmentPlan("slide", tuple(Line((ends[k], ends[k + 1]), a.speed) for k in range(a.passes)),
                              contact=True, sole="contact")
    bottom = exit_pressed
    segments = (
        SegmentPlan("approach", (Approach(above, m.transit_speed),)),
        SegmentPlan("descend", (Line((above, touch, pressed), (m.vertical_speed, m.press_speed)),), contact=True,
                    sole="flat"),
        contact,
        SegmentPlan("lift", (Line((bottom, end_touch, end_above), (m.press_speed, m.vertical_speed)),),
                    contact=True, sole="flat"),
    )
    return ActionPlan(a.label, tool, segments, above, zs)


def pull_plan(a: PullAction, tool: Tool, m: MotionConfig, iron_arm: str) -> ActionPlan:
    """approach (gripper open), descend to ``grasp_height``, grasp (close, wait), pull along the table,
    release (open, wait), lift; the arm stays there (the next pull starts from there; a ``ParkAction`` takes it
    home before the other arm moves). Pulled by ``iron_arm``, its iron is on the rest ("free"); else the iron
    stays still in the other hand ("clear")."""
    sole = "free" if a.arm == iron_arm else "clear"
    zg, zl = m.surface_z + m.grasp_height, m.surface_z + m.grasp_height + GRIP_LIFT
    (gx, gy), (ex, ey) = a.grasp, a.end
    above, grasp = gripper_down_pose(gx, gy, zl, a.yaw), gripper_down_pose(gx, gy, zg, a.yaw)
    pulled, pulled_above = gripper_down_pose(ex, ey, zg, a.yaw), gripper_down_pose(ex, ey, zl, a.yaw)
    segments = (
        SegmentPlan("approach", (Approach(above, m.transit_speed),), gripper="open", sole=sole),
        SegmentPlan("descend", (Line((above, grasp), m.vertical_speed),), sole=sole),
        SegmentPlan("grasp", (Hold(m.grasp_time),), gripper="closed", sole=sole),
        SegmentPlan("pull", (Line((grasp, pulled), m.pull_speed),), sole=sole),
        SegmentPlan("release", (Hold(m.release_time),), gripper="open", sole=sole),
        SegmentPlan("lift", (Line((pulled, pulled_above), m.vertical_speed),), sole=sole),
    )
    return ActionPlan(a.label, tool, segments, above, zg)


def rest_plan(a: RestAction, rest: np.ndarray, tool: Tool, m: MotionConfig, park: np.ndarray) -> ActionPlan:
    """Setting the iron down on the rest at pose ``rest`` (the sole's, 4x4): approach above it, descend,
    ``release`` (the gripper opens: the iron stays), lift the bare hand; the arm stays there, above the rest:
    the iron arm's pull comes next and starts from there (a retreat to the park first cost 0.84 s and the
    approach from the park as much again, docs/control.md). Taking it back: approach (gripper open), descend,
    ``grasp`` (the gripper closes on the iron), lift, retreat to ``park``'s joints (the iron waits at its park
    for the next scan). ``tool`` is the sole frame of the iron arm, held or not (the hand's pose is the same)."""
    above = rest.copy()
    above[2, 3] += REST_HOVER
    if a.kind == "set_down":  # carried to the rest, then the hand is bare
        held, after = "clear", "free"
        first = SegmentPlan("approach", (Approach(above, m.transit_speed),), sole=held)
        middle = (SegmentPlan("descend", (Line((above, rest), m.vertical_speed),), sole=held),
                  SegmentPlan("release", (Hold(m.release_time),), gripper="open", sole=after))
    else:  # the bare hand comes down, and carries the iron from the grasp on
        held, after = "free", "clear"
        first = SegmentPlan("approach", (Approach(above, m.transit_speed),), gripper="open", sole=held)
        middle = (SegmentPlan("descend", (Line((above, rest), m.vertical_speed),), sole=held),
                  SegmentPlan("grasp", (Hold(m.grasp_time),), gripper="closed", sole=held))
    segments = (first, *middle, SegmentPlan("lift", (Line((rest, above), m.vertical_speed),), sole=after))
    if a.kind == "take_back":
        segments += (SegmentPlan("retreat", (ArmTransit(tool.arm, park, m.transit_speed),), sole=after),)
    return ActionPlan(a.label, tool, segments, above, m.surface_z)


PARK_ROUTES = ("joint", "rise", "approach")


def park_plan(label: str, tool: Tool, m: MotionConfig, park: np.ndarray, above: np.ndarray,
              route: str) -> ActionPlan:
    """``tool``'s arm back to its joints in ``park`` (``above``: the park's tool pose) by ``route``: "joint"
    (straight in joint space), "rise" (straight up to the park's height first: a joint-space move from just
    above the cloth may tilt the sole into it), "approach" (to the park's pose as an approach goes, then to
    its joints: a straight line where the joint-space one passes the other arm)."""
    first = {"joint": (), "rise": (Rise(float(above[2, 3]), m.vertical_speed),),
             "approach": (Approach(above, m.transit_speed),)}[route]
    return ActionPlan(label, tool, (SegmentPlan("park", first + (ArmTransit(tool.arm, park, m.transit_speed),)),),
                      above, m.surface_z)
