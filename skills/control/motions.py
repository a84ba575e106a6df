"""What the controller returns: a motion in labelled segments, or the reason it cannot be done."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from drivers.base import JointTrajectory


def starts_contact(segments, k: int) -> bool:
    """Whether segment ``k`` of ``segments`` begins a contact: a contact segment after one that is not
    (consecutive contact segments -- descend, press or slide, lift -- are one contact)."""
    return bool(segments[k].contact) and not (k > 0 and segments[k - 1].contact)


def chained(segments) -> JointTrajectory:
    """Consecutive segments (each but the last blending into the next, :attr:`MotionSegment.blend`; possibly of
    consecutive motions) as the one trajectory the robot runs, labelled by their labels."""
    names = segments[0].trajectory.names
    t0 = 0.0
    times, pos, vel = [], [], []
    for k, s in enumerate(segments):
        tr = s.trajectory
        sl = slice(0 if k == 0 else 1, None)
        times.append(tr.times[sl] + t0)
        pos.append(tr.positions[sl])
        vel.append(tr.velocities[sl] if tr.velocities is not None else np.gradient(tr.positions, tr.times, axis=0)[sl])
        t0 += s.duration
    label = segments[0].trajectory.label  # "iron wrinkle 0: approach + descend", "iron wrinkle 0: lift + park ..."
    for before, s in zip(segments, segments[1:]):
        same = before.trajectory.label.rsplit(": ", 1)[0] == s.trajectory.label.rsplit(": ", 1)[0]
        label += f" + {s.label}" if same else f" + {s.trajectory.label}"
    return JointTrajectory(names, np.concatenate(times), np.concatenate(pos), np.concatenate(vel), label)


@dataclass(frozen=True)
class MotionSegment:
    """One tick-visible step of an action.

    ``label`` is one of approach / descend / press / slide / lift (iron),
    approach / descend / grasp / pull / release / lift (pull),
    approach / descend / release or grasp / lift / retreat (the iron rest),
    park.
    ``contact`` is True when the iron touches the cloth during this segment
    (the descend, press / slide and lift segments of an ironing action: the
    descent comes down onto the cloth and presses in, the lift presses out and
    rises; consecutive contact segments are one contact). ``gripper`` is the state the gripper of ``arm`` (the arm that
    moves) must be put in before the segment runs ("open" / "closed"), None
    to leave it. ``start`` is the segment's start time within the whole motion.
    """

    label: str
    trajectory: JointTrajectory
    contact: bool = False
    gripper: str | None = None
    start: float = 0.0
    arm: str = ""
    sole: str = "clear"  # what the iron may do meanwhile (skills.control.motion_plan.SegmentPlan.sole)
    # > 0: the segment's last ``blend`` samples are blended with the next segment's first ones, which has started
    # (skills.control.blend): it ends moving, the next one continues from there without a stop, and the executor
    # sends the two as one trajectory; 0: it ends at rest
    blend: int = 0
    # samples at its start blended with the previous segment's (a lift blended into this approach or park)
    blended_start: int = 0

    @property
    def duration(self) -> float:
        return self.trajectory.duration

    @property
    def end(self) -> float:
        return self.start + self.duration

    def straight_in_joint_space(self, tol: float = 1e-6) -> bool:
        """Whether every sample lies on the joint-space line from the first to the last (a straight
        joint-space transit, the quickest route between two postures); of a segment that blends into the next,
        the samples outside the blends (its own route)."""
        positions = self.trajectory.positions[self.blended_start:len(self.trajectory.positions) - self.blend]
        d = positions[-1] - positions[0]
        n = float(np.linalg.norm(d))
        if n < tol:
            return bool(np.max(np.abs(positions - positions[0])) < tol)
        rel = positions - positions[0]
        off = rel - np.outer(rel @ (d / n), d / n)
        return bool(np.max(np.abs(off)) < tol)


@dataclass(frozen=True)
class Motion:
    """A reachable action as consecutive segments, each starting where the previous one ended, at rest (or, after
    a segment that ``blend`` s into it, moving as that one ended)."""

    label: str
    segments: tuple[MotionSegment, ...]
    tracking_error: tuple[float, float] = (0.0, 0.0)  # worst (m, deg) over all samples vs the Cartesian path
    note: str = ""  # what differs from the planned action, and why (e.g. a slide's overrun shortened)
    ok: bool = field(default=True, init=False)

    @property
    def duration(self) -> float:
        return self.segments[-1].end if self.segments else 0.0

    @property
    def contact_intervals(self) -> list[tuple[float, float]]:
        """(start, end) times within the motion of its contacts: each run of consecutive contact segments."""
        out: list[tuple[float, float]] = []
        for k, s in enumerate(self.segments):
            if starts_contact(self.segments, k):
                out.append((s.start, s.end))
            elif s.contact:
                out[-1] = (out[-1][0], s.end)
        return out

    @property
    def final_positions(self) -> np.ndarray:
        return self.segments[-1].trajectory.positions[-1].copy()

    def segment(self, label: str) -> MotionSegment:
        for s in self.segments:
            if s.label == label:
                return s
        raise KeyError(f"{self.label}: no segment {label!r}")

    def joined(self) -> JointTrajectory:
        """All segments as one trajectory (for a driver that should run the action in one go)."""
        names = self.segments[0].trajectory.names
        times, pos, vel = [], [], []
        for k, s in enumerate(self.segments):
            tr = s.trajectory
            sl = slice(0 if k == 0 else 1, None)
            times.append(tr.times[sl] + s.start)
            pos.append(tr.positions[sl])
            vel.append(tr.velocities[sl] if tr.velocities is not None else np.zeros_like(tr.positions[sl]))
        return JointTrajectory(names, np.concatenate(times), np.concatenate(pos), np.concatenate(vel), self.label)


@dataclass(frozen=True)
class Unreachable:
    """The action cannot be done: no trajectory is produced.

    ``residual`` is the position error (m) left by the IK at the worst pose,
    ``residual_deg`` its rotation error; ``segment`` names the step that failed.
    """

    reason: str
    residual: float = float("nan")
    residual_deg: float = float("nan")
    segment: str = ""
    ok: bool = field(default=False, init=False)


MotionResult = Motion | Unreachable
