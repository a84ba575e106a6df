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

from .ik import FrameIK
from .poses import gripper_down_pose, sole_pose

REST_HOVER = 0.05  # m above the iron rest: where the iron (or the bare hand) comes down from and goes back up to


@dataclass(frozen=True)
class MotionConfig:
    """Heights, speeds and waits of the motions (metres, seconds).

    ``surface_z`` is the cloth surface in the table frame (a flat cloth lies
    at 0). Cartesian speeds are caps; the joint limits may make a motion slower.
    """

    lift_height: float = 0.05
    surface_z: float = 0.0
    transit_speed: float = 0.40
    vertical_speed: float = 0.15
    press_speed: float = 0.05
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
    """Straight Cartesian lines of the tool through ``corners`` (4x4 poses), at most ``speed`` m/s."""

    corners: tuple[np.ndarray, ...]
    speed: float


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
    """One tick-visible segment: its pieces in order; ``contact`` when the iron is meant to be on the cloth
    for all of it; ``gripper`` ("open" / "closed") is set before it runs. ``sole`` says what the iron may do
    meanwhile (:mod:`skills.control.contact`): "clear" -- its whole footprint keeps the margin above the
    cloth; "flat" -- it goes straight down to (or up from) a planned contact, flat; "contact" -- on the
    cloth as planned; "free" -- the arm does not carry the iron."""

    label: str
    pieces: tuple[Piece, ...]
    contact: bool = False
    gripper: str | None = None
    sole: str = "clear"

    def __post_init__(self):
        if self.sole not in SOLE_CHECKS:
            raise ValueError(f"segment {self.label}: sole is one of {SOLE_CHECKS}, not {self.sole!r}")
        if self.contact != (self.sole == "contact"):
            raise ValueError(f"segment {self.label}: a contact segment is exactly one whose sole is 'contact'")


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


def iron_plan(a: IronAction, tool: Tool, m: MotionConfig) -> ActionPlan:
    """approach, descend, press (hold ``press_time`` at depth) or slide, lift."""
    zs, zl, zp = m.surface_z, m.surface_z + m.lift_height, m.surface_z - a.press_depth
    (x0, y0), (x1, y1) = a.start, a.end
    above, touch, pressed = sole_pose(x0, y0, zl, a.yaw), sole_pose(x0, y0, zs, a.yaw), sole_pose(x0, y0, zp, a.yaw)
    end_pressed, end_touch, end_above = (sole_pose(x1, y1, zp, a.yaw), sole_pose(x1, y1, zs, a.yaw),
                                         sole_pose(x1, y1, zl, a.yaw))
    if a.kind == "static":
        contact = SegmentPlan("press", (Line((touch, pressed), m.press_speed), Hold(a.press_time),
                                        Line((pressed, touch), m.press_speed)), contact=True, sole="contact")
        last = touch
    else:
        contact = SegmentPlan("slide", (Line((touch, pressed), m.press_speed), Line((pressed, end_pressed), a.speed),
                                        Line((end_pressed, end_touch), m.press_speed)), contact=True, sole="contact")
        last = end_touch
    segments = (
        SegmentPlan("approach", (Approach(above, m.transit_speed),)),
        SegmentPlan("descend", (Line((above, touch), m.vertical_speed),), sole="flat"),
        contact,
        SegmentPlan("lift", (Line((last, end_above), m.vertical_speed),), sole="flat"),
    )
    return ActionPlan(a.label, tool, segments, above, zs)


def pull_plan(a: PullAction, tool: Tool, m: MotionConfig, iron_arm: str) -> ActionPlan:
    """approach (gripper open), descend to ``grasp_height``, grasp (close, wait), pull along the table,
    release (open, wait), lift; the arm stays there (the next pull starts from there; a ``ParkAction`` takes it
    home before the other arm moves). Pulled by ``iron_arm``, its iron is on the rest ("free"); else the iron
    stays still in the other hand ("clear")."""
    sole = "free" if a.arm == iron_arm else "clear"
    zg, zl = m.surface_z + m.grasp_height, m.surface_z + m.grasp_height + m.lift_height
    (gx, gy), (ex, ey) = a.grasp, a.end
    above, grasp = gripper_down_pose(gx, gy, zl, a.yaw), gripper_down_pose(gx, gy, zg, a.yaw)
    pulled, pulled_above = gripper_down_pose(ex, ey, zg, a.yaw), gripper_down_pose(ex, ey, zl, a.yaw)
    segments = (
        SegmentPlan("approach", (Approach(above, m.transit_speed),), gripper="open", sole=sole),
        SegmentPlan("descend", (Line((above, grasp), m.vertical_speed),), sole=sole),
        SegmentPlan("grasp", (Hold(m.grasp_time),), gripper="closed", sole=sole),
        SegmentPlan("pull", (Line((grasp, pulled), m.press_speed),), sole=sole),
        SegmentPlan("release", (Hold(m.release_time),), gripper="open", sole=sole),
        SegmentPlan("lift", (Line((pulled, pulled_above), m.vertical_speed),), sole=sole),
    )
    return ActionPlan(a.label, tool, segments, above, zg)


def rest_plan(a: RestAction, rest: np.ndarray, tool: Tool, m: MotionConfig, park: np.ndarray) -> ActionPlan:
    """Setting the iron down on the rest at pose ``rest`` (the sole's, 4x4): approach above it, descend,
    ``release`` (the gripper opens: the iron stays), lift the bare hand, retreat to ``park``'s joints. Taking it
    back: approach (gripper open), descend, ``grasp`` (the gripper closes on the iron), lift, retreat. ``tool``
    is the sole frame of the iron arm, held or not (the hand's pose is the same)."""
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
    segments = (first, *middle, SegmentPlan("lift", (Line((rest, above), m.vertical_speed),), sole=after),
                SegmentPlan("retreat", (ArmTransit(tool.arm, park, m.transit_speed),), sole=after))
    return ActionPlan(a.label, tool, segments, above, m.surface_z)


def park_plan(label: str, tool: Tool, m: MotionConfig, park: np.ndarray, above: np.ndarray) -> ActionPlan:
    """``tool``'s arm back to its joints in ``park`` (``above``: the park's tool pose): straight up to the
    park's height first (a joint-space move from just above the cloth may tilt the sole into it)."""
    pieces = (Rise(float(above[2, 3]), m.vertical_speed), ArmTransit(tool.arm, park, m.transit_speed))
    return ActionPlan(label, tool, (SegmentPlan("park", pieces),), above, m.surface_z)
