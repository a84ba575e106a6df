"""The Baxter iron/pull controller: actions in, labelled joint trajectories out.

An iron action becomes (all Cartesian straight lines of the soleplate,
solved by PlaCo IK every ``path_step`` and timed within the joint limits):

1. ``approach``: from where the iron is to ``lift_height`` above the action's
   start, yaw already on the wrinkle axis: a straight joint-space move to the
   IK solution nearest the current posture when the transit is longer than
   ``JOINT_TRANSIT_MIN`` and the tool stays ``TRANSIT_CLEARANCE`` above the
   cloth (and clear of the other arm), else a Cartesian line (rising first if
   it is lower); see :meth:`BaxterController._joint_approach` for why;
2. ``descend``: down ``lift_height`` to the cloth surface;
3. ``press`` (static) or ``slide``: press to ``press_depth`` at
   ``press_speed``, hold ``press_time`` / slide to the end at the action's
   speed, rise back to the surface -- the only segment in contact;
4. ``lift``: up ``lift_height``. The next action's approach is the transit.

A pull action moves the other arm's gripper (pointing down): approach,
descend to ``grasp_height``, ``grasp`` (close, wait), ``pull`` along the
table, ``release`` (open, wait), ``lift`` and ``retreat`` to its home
posture so that it is out of the iron's way.

A pose that the IK cannot reach within 2 mm / 2 deg, a jump between IK
branches, or a path that would dip the iron towards the cloth outside the
contact segment makes the whole action :class:`Unreachable` with the residual;
no partial trajectory is returned.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from drivers.base import JointLimits, JointState, JointTrajectory
from drivers.rig import Rig
from skills.planning.actions import IronAction, PullAction
from skills.planning.config import MAX_PRESS_DEPTH, MAX_PRESS_TIME, MAX_SLIDE_SPEED

from .baxter_model import JOINT_NAMES, SOLE_FRAME, BaxterModel, gripper_frame
from .ik import FrameIK, IKResult
from .motions import Motion, MotionResult, MotionSegment, Unreachable
from .poses import gripper_down_pose, line_path, sole_pose
from .timing import time_parameterize

# Nominal arm posture (s0 s1 e0 e1 w0 w1 w2) of the right arm reaching forward
# and down over the table; the left arm mirrors it (s0, e0, w0, w2 negated).
_NOMINAL_RIGHT = np.array([0.6, -0.5, 0.0, 1.6, 0.0, 0.5, 0.0])
_MIRROR = np.array([-1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
MAX_JOINT_STEP = 0.35  # rad between consecutive path waypoints (2 cm, 0.05 rad): more means the IK changed branch
PATH_POSITION_TOL = 1e-4  # m: IK convergence at path waypoints (the refusal tolerance is 2 mm)
PATH_ANGLE_TOL = 0.05  # deg
JOINT_PATH_STEP = 0.02  # rad between the waypoints of a joint-space transit
TRANSIT_CLEARANCE = 0.02  # m: a joint-space transit keeps the tool this far above the cloth
JOINT_TRANSIT_MIN = 0.03  # m: approaches longer than this in xy go straight in joint space
OVERRUN_RETRIES = (0.5, 0.0)  # fractions of a slide's overrun tried when the planned one cannot be done
SAFE_HEIGHT = 0.15  # m above the cloth: where joint-space transits go when lower ones would dip
PARK_INSET = 0.05  # m: the iron's home is this far inside the work area's edge on the iron arm's side
# Where the pulling gripper waits: (distance outside the work area's side edge, height), first reachable.
# 20 cm out and 25 cm up keeps 5 cm between the arms while the iron works the near corner on that side
# (measured: 10 cm out left 3.3 cm of overlap there).
PULL_PARKS = ((0.20, 0.25), (0.10, 0.20))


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


def _with_overrun(a: IronAction, fraction: float) -> IronAction | None:
    """``a`` with ``fraction`` of its overrun past ``a.covers`` (None when that is ``a`` itself, or there is
    no overrun to change and ``fraction`` < 1)."""
    if a.covers is None:
        return a if fraction == 1.0 else None
    (c0, c1) = a.covers
    start = (c0[0] + fraction * (a.start[0] - c0[0]), c0[1] + fraction * (a.start[1] - c0[1]))
    end = (c1[0] + fraction * (a.end[0] - c1[0]), c1[1] + fraction * (a.end[1] - c1[1]))
    if fraction < 1.0 and np.hypot(start[0] - a.start[0], start[1] - a.start[1]) + \
            np.hypot(end[0] - a.end[0], end[1] - a.end[1]) < 1e-6:
        return None
    return replace(a, start=start, end=end)


def _unsafe(a: IronAction) -> str:
    """Why an iron action breaks the safe bounds (the planner's), or ''."""
    values = (a.press_depth, a.press_time, a.speed, a.yaw, *a.start, *a.end)
    if not all(np.isfinite(values)):
        return "non-finite value in the action"
    if a.kind not in ("static", "slide"):
        return f"unknown kind {a.kind!r}"
    if not 0.0 < a.press_depth <= MAX_PRESS_DEPTH:
        return f"press depth {1000 * a.press_depth:.1f} mm is outside (0, {1000 * MAX_PRESS_DEPTH:.0f}] mm"
    if not 0.0 <= a.press_time <= MAX_PRESS_TIME:
        return f"press time {a.press_time:.1f} s is outside [0, {MAX_PRESS_TIME:.0f}] s"
    if a.kind == "slide" and not 0.0 < a.speed <= MAX_SLIDE_SPEED:
        return f"slide speed {a.speed:.3f} m/s is outside (0, {MAX_SLIDE_SPEED}] m/s"
    return ""


class BaxterController:
    """Turns :class:`IronAction` / :class:`PullAction` into :class:`Motion` s for Baxter.

    Joint vectors are 14 values in :attr:`joint_names` order (``right_s0`` ...
    ``right_w2``, ``left_s0`` ... ``left_w2``); methods taking a start state
    also accept a :class:`drivers.base.JointState` or a name -> position dict.
    """

    def __init__(self, rig: Rig | None = None, *, rate: float = 100.0, motion: MotionConfig | None = None,
                 acceleration: np.ndarray | None = None, limits: JointLimits | None = None):
        """``acceleration``: (14,) limits in :attr:`joint_names` order (default: ``DEFAULT_ACCELERATION``).
        ``limits``: the robot driver's :class:`drivers.base.JointLimits`; for the joints it names, the
        tighter of it and the URDF is used (position limits in the IK too)."""
        self.rig = rig or Rig()
        self.rate = float(rate)
        self.motion = motion or MotionConfig()
        self.model = BaxterModel(self.rig)
        self.joint_names: tuple[str, ...] = JOINT_NAMES
        if acceleration is not None:
            acceleration = np.asarray(acceleration, float)
            if acceleration.shape != (14,) or not np.all(acceleration > 0):
                raise ValueError(f"acceleration must be 14 positive values in order {JOINT_NAMES}")
            self.model.acceleration = acceleration
        if limits is not None:
            self._apply_limits(limits)
        self.iron_arm = self.rig.iron.arm
        self.pull_arm = self.rig.pull_arm
        nominal = np.zeros(14)
        right, left = _NOMINAL_RIGHT, _NOMINAL_RIGHT * _MIRROR
        nominal[:7], nominal[7:] = right, left
        self.nominal = nominal
        self.iron_ik = FrameIK(self.model, self.iron_arm, SOLE_FRAME, nominal)
        self.grip_frame = gripper_frame(self.pull_arm)
        self.grip_ik = FrameIK(self.model, self.pull_arm, self.grip_frame, nominal)
        self._home: np.ndarray | None = None
        self._reach = None
        self._clearance = None

    def _apply_limits(self, limits: JointLimits) -> None:
        m = self.model
        for k, name in enumerate(limits.names):
            if name not in JOINT_NAMES:
                continue
            i = JOINT_NAMES.index(name)
            m.lower[i] = max(m.lower[i], float(limits.lower[k]))
            m.upper[i] = min(m.upper[i], float(limits.upper[k]))
            m.velocity[i] = min(m.velocity[i], float(limits.velocity[k]))
            if limits.acceleration is not None:
                m.acceleration[i] = min(m.acceleration[i], float(limits.acceleration[k]))
            if m.lower[i] >= m.upper[i]:
                raise ValueError(f"joint limits of {name} leave no range: [{m.lower[i]}, {m.upper[i]}]")
            m.robot.set_joint_limits(name, m.lower[i], m.upper[i])

    # ---------------------------------------------------------------- states and poses
    def as_q(self, q) -> np.ndarray:
        """A 14-vector from an array, a JointState or a name -> position mapping (missing joints: home)."""
        if isinstance(q, JointState):
            q = dict(zip(q.names, np.asarray(q.positions, float)))
        if isinstance(q, dict):
            base = self.home_configuration()
            return np.array([float(q.get(n, base[i])) for i, n in enumerate(self.joint_names)])
        q = np.asarray(q, float)
        if q.shape != (14,):
            raise ValueError(f"expected 14 joint positions in order {self.joint_names}, got shape {q.shape}")
        return q.copy()

    def soleplate_pose(self, q) -> np.ndarray:
        """4x4 pose of the iron's soleplate in the table frame (hand link @ rig.iron.T_hand_sole())."""
        return self.model.pose(SOLE_FRAME, self.as_q(q))

    def gripper_pose(self, q) -> np.ndarray:
        """4x4 pose of the pulling gripper's tip frame in the table frame."""
        return self.model.pose(self.grip_frame, self.as_q(q))

    def home_configuration(self) -> np.ndarray:
        """The rest posture between actions.

        Iron arm: sole flat 15 cm above the work area's edge on its own side
        (``PARK_INSET`` inside it), V-point away from the robot, so that the
        pulling arm can reach the middle of the cloth. Pull arm: gripper down
        20 cm above the table, 10 cm outside the work area's side edge on its
        own side. The first gripper yaw (0, 90, 180, -90 deg) that the IK
        reaches is used; an arm whose home pose is out of reach falls back to
        the work area's centre (iron) or keeps the nominal posture.
        """
        if self._home is None:
            rig, m = self.rig, self.motion
            cx = 0.5 * (rig.work_area_min[0] + rig.work_area_max[0])
            cy = 0.5 * (rig.work_area_min[1] + rig.work_area_max[1])
            forward = float(rig.robot_base_yaw)
            q = self.nominal.copy()
            park_x = rig.work_area_max[0] - PARK_INSET if self.iron_arm == "right" else rig.work_area_min[0] + PARK_INSET
            for x in (park_x, cx):
                res = self.iron_ik.solve(sole_pose(x, cy, m.surface_z + 0.15, forward), q, max_iterations=300)
                if res.reached:
                    q = res.q
                    break
            sign = -1.0 if self.pull_arm == "left" else 1.0
            edge = rig.work_area_min[0] if self.pull_arm == "left" else rig.work_area_max[0]
            found = False
            for out, height in PULL_PARKS:
                for yaw in (0.0, np.pi / 2, np.pi, -np.pi / 2):
                    res = self.grip_ik.solve(gripper_down_pose(edge + sign * out, cy, m.surface_z + height, yaw), q,
                                             max_iterations=300)
                    if res.reached:
                        q, found = res.q, True
                        break
                if found:
                    break
            self._home = q
            self.iron_ik.set_nominal(q)
            self.grip_ik.set_nominal(q)
        return self._home.copy()

    def prepare(self) -> None:
        """Do the one-off work now (home posture, clearance model, reachability seed grids: ~1 s)
        instead of on the first query; call it from a behaviour's ``setup``."""
        self.home_configuration()
        self.clearance
        self.reach.prepare()

    @property
    def clearance(self):
        """The arm-to-arm clearance model (:class:`skills.control.clearance.ArmClearance`)."""
        if self._clearance is None:
            from .clearance import ArmClearance
            self._clearance = ArmClearance(self.rig, self.motion.arm_clearance)
        return self._clearance

    @property
    def reach(self):
        """The reachability query the planners take (:class:`skills.control.reachability.BaxterReach`)."""
        if self._reach is None:
            from .reachability import BaxterReach
            self._reach = BaxterReach(self)
        return self._reach

    # ---------------------------------------------------------------- motions
    def _outside_work_area(self, a: IronAction) -> str:
        """Why an iron action's contact path leaves the rig's work area, or '' (a plan may come from anywhere)."""
        lo, hi = self.rig.work_area_min, self.rig.work_area_max
        for name, (x, y) in (("start", a.start), ("end", a.end)):
            if not (lo[0] - 1e-9 <= x <= hi[0] + 1e-9 and lo[1] - 1e-9 <= y <= hi[1] + 1e-9):
                return f"{name} ({x:.3f}, {y:.3f}) is outside the work area {tuple(lo)}..{tuple(hi)}"
        return ""

    def trajectory_for(self, action: IronAction | PullAction, q_start) -> MotionResult:
        """The motion of one planned action from joint state ``q_start``, or why it cannot be done."""
        self.home_configuration()
        q0 = self.as_q(q_start)
        if not self.model.within_limits(q0, tol=1e-6):
            return Unreachable(f"{action.label}: start state is outside the joint limits", segment="start")
        if isinstance(action, PullAction):
            return self._pull_motion(action, q0)
        if isinstance(action, IronAction):
            bad = _unsafe(action) or self._outside_work_area(action)
            if bad:
                return Unreachable(f"{action.label}: {bad}", segment="check")
            return self._iron_with_fallbacks(action, q0)
        raise TypeError(f"trajectory_for takes an IronAction or a PullAction, not {type(action).__name__}")

    def lift_off(self, q_current, height: float | None = None) -> MotionResult:
        """Get the iron off the cloth from wherever it is (for halts, faults and cancelled presses).

        One segment, ``lift``: the sole rises straight up, keeping its
        orientation, to ``height`` (default ``lift_height``) above the cloth
        surface; ``contact`` is True because it starts on the cloth. If the
        sole is already that high, the segment is a single sample. If the
        straight line is out of reach, a joint-space move of the iron arm to
        its home posture is returned instead if the sole never comes lower
        than where it starts; otherwise Unreachable.
        """
        m = self.motion
        q0 = self.as_q(q_current)
        target_z = m.surface_z + (m.lift_height if height is None else height)
        current = self.model.pose(SOLE_FRAME, q0)
        label = "lift off"
        if current[2, 3] >= target_z - 1e-4:
            traj = JointTrajectory(self.joint_names, np.array([0.0]), q0[None].copy(), np.zeros((1, 14)),
                                   f"{label}: lift")
            return Motion(label, (MotionSegment("lift", traj, False),))
        up = current.copy()
        up[2, 3] = target_z
        plan = [("lift", True, [([current, up], m.vertical_speed)])]
        result = self._run_plan(label, self.iron_ik, SOLE_FRAME, plan, q0, min_clear_z=None)
        if result.ok:
            return result
        home = self.home_configuration()
        goal = q0.copy()
        sl = self.model.arm_slice(self.iron_arm)
        goal[sl] = home[sl]
        moved = self._joint_move(SOLE_FRAME, q0, goal, m.vertical_speed, current[2, 3] - 1e-4)
        if moved is None:
            return result
        waypoints, lengths, speed, _ = moved
        times, pos, vel, _ = time_parameterize(waypoints, self.model.velocity, self.model.acceleration, self.rate,
                                               cart_lengths=lengths, cart_speed=speed,
                                               cart_accel=m.cartesian_accel, lower=self.model.lower,
                                               upper=self.model.upper)
        traj = JointTrajectory(self.joint_names, times, pos, vel, f"{label}: lift")
        return Motion(label, (MotionSegment("lift", traj, True),))

    def move_to(self, q_goal, q_start, label: str = "move") -> JointTrajectory:
        """A joint-space, rest-to-rest trajectory from ``q_start`` to ``q_goal`` within the limits.

        Raises ValueError if either end is outside the joint limits.
        """
        q0, q1 = self.as_q(q_start), self.as_q(q_goal)
        for name, q in (("start", q0), ("goal", q1)):
            if not self.model.within_limits(q, tol=1e-6):
                raise ValueError(f"{label}: {name} configuration is outside the joint limits")
        return self._timed(np.stack([q0, q1]), label)

    def _iron_with_fallbacks(self, a: IronAction, q0: np.ndarray) -> MotionResult:
        """The motion of ``a``; for a slide that cannot be done as planned, in turn: the overrun past
        its wrinkle (``a.covers``) halved, then none; then the same slide run the other way (V-point
        leading the other way), with the same overruns. The wrinkle itself is never shortened, and
        ``Motion.note`` says what changed and why. Why: the planner checks the reach at points a few
        cm apart, so the path between them can still fail -- measured on 217 random single slides
        from home (bench-like sweep, seed 5): 7 failed as planned (at the near corners, or where the
        wrist would have to change IK branch mid-slide), 2 after these fallbacks."""
        first = self._iron_motion(a, q0)
        if first.ok or a.kind != "slide":
            return first
        for variant, how in ((a, ""), (a.reversed(), "run the other way, ")):
            for fraction in ((1.0,) if variant is not a else ()) + OVERRUN_RETRIES:
                shorter = _with_overrun(variant, fraction)
                if shorter is None:
                    continue
                retry = self._iron_motion(shorter, q0)
                if retry.ok:
                    overrun = "" if fraction == 1.0 else f"overrun shortened to {100 * fraction:.0f}%, "
                    return replace(retry, note=f"{how}{overrun}as planned it failed: {first.reason}")
        return first

    def _iron_motion(self, a: IronAction, q0: np.ndarray) -> MotionResult:
        m = self.motion
        zs, zl, zp = m.surface_z, m.surface_z + m.lift_height, m.surface_z - a.press_depth
        (x0, y0), (x1, y1) = a.start, a.end
        above, touch, pressed = sole_pose(x0, y0, zl, a.yaw), sole_pose(x0, y0, zs, a.yaw), sole_pose(x0, y0, zp, a.yaw)
        end_pressed, end_touch, end_above = (sole_pose(x1, y1, zp, a.yaw), sole_pose(x1, y1, zs, a.yaw),
                                             sole_pose(x1, y1, zl, a.yaw))
        ik, frame = self.iron_ik, SOLE_FRAME
        plan = [
            ("approach", False, [("approach", above, m.transit_speed)]),
            ("descend", False, [([above, touch], m.vertical_speed)]),
        ]
        if a.kind == "static":
            contact = [([touch, pressed], m.press_speed), ("hold", a.press_time), ([pressed, touch], m.press_speed)]
            plan.append(("press", True, contact))
            last = touch
        else:
            contact = [([touch, pressed], m.press_speed), ([pressed, end_pressed], a.speed),
                       ([end_pressed, end_touch], m.press_speed)]
            plan.append(("slide", True, contact))
            last = end_touch
        plan.append(("lift", False, [([last, end_above], m.vertical_speed)]))
        return self._with_branches(a.label, ik, frame, plan, q0, above, zs)

    def _with_branches(self, label, ik, frame, plan, q0, above, min_clear_z):
        """Run ``plan`` continuing from ``q0``; if it fails, again through each other IK branch of the
        pose above the start (reached by a joint-space transit). The first success wins; if none, the
        first failure is returned."""
        first = self._run_plan(label, ik, frame, plan, q0, min_clear_z=min_clear_z)
        if first.ok:
            return first
        for q_goal in self._solutions(ik, above):
            retry = self._run_plan(label, ik, frame, plan, q0, min_clear_z=min_clear_z, approach_goal=q_goal)
            if retry.ok:
                return retry
        return first

    def _pull_motion(self, a: PullAction, q0: np.ndarray) -> MotionResult:
        if a.arm != self.pull_arm:
            return Unreachable(f"{a.label}: the {a.arm} arm holds the iron; pulls are done by the {self.pull_arm} arm",
                               segment="arm")
        m = self.motion
        zg, zl = m.surface_z + m.grasp_height, m.surface_z + m.grasp_height + m.lift_height
        (gx, gy), (ex, ey) = a.grasp, a.end
        above, grasp = gripper_down_pose(gx, gy, zl, a.yaw), gripper_down_pose(gx, gy, zg, a.yaw)
        pulled, pulled_above = gripper_down_pose(ex, ey, zg, a.yaw), gripper_down_pose(ex, ey, zl, a.yaw)
        plan = [
            ("approach", False, [("approach", above, m.transit_speed)], "open"),
            ("descend", False, [([above, grasp], m.vertical_speed)], None),
            ("grasp", False, [("hold", m.grasp_time)], "closed"),
            ("pull", False, [([grasp, pulled], m.press_speed)], None),
            ("release", False, [("hold", m.release_time)], "open"),
            ("lift", False, [([pulled, pulled_above], m.vertical_speed)], None),
        ]
        home = self.home_configuration()
        plan.append(("retreat", False, [("transit", self.model.arm_slice(self.pull_arm), home, m.transit_speed)], None))
        return self._with_branches(a.label, self.grip_ik, self.grip_frame, plan, q0, above, zg)

    # ---------------------------------------------------------------- machinery
    def _run_plan(self, label, ik: FrameIK, frame: str, plan, q0, *, min_clear_z, approach_goal=None):
        """Solve and time every piece of every segment; the first failure aborts the whole motion.

        A piece is ``("hold", seconds)``, ``(corner poses, speed)`` for Cartesian lines through the
        corners, ``("approach", pose, speed)`` for a transit to ``pose`` (see :meth:`_approach`), or
        ``("transit", arm slice, configuration, speed)`` for a joint-space transit of that arm.
        An approach whose joint-space route brings the arms too close is rebuilt without it.
        """
        segments, q, t = [], q0, 0.0
        worst = (0.0, 0.0)
        for entry in plan:
            name, contact = entry[0], entry[1]
            gripper = entry[3] if len(entry) > 3 else None
            built = self._segment(label, ik, frame, entry, q, min_clear_z, approach_goal, allow_joint=True)
            if isinstance(built, Unreachable):
                return built
            traj, errs, joint_route = built
            clash = self._clash(traj, f"{label}: {name}", name)
            if clash is not None and joint_route:
                built = self._segment(label, ik, frame, entry, q, min_clear_z, approach_goal, allow_joint=False)
                if isinstance(built, Unreachable):
                    return built
                traj, errs, _ = built
                clash = self._clash(traj, f"{label}: {name}", name)
            if clash is not None:
                return clash
            worst = (max(worst[0], errs[0]), max(worst[1], errs[1]))
            segments.append(MotionSegment(name, traj, contact, gripper, t))
            t += traj.duration
            q = traj.positions[-1]
        return Motion(label, tuple(segments), worst)

    def _segment(self, label, ik, frame, entry, q, min_clear_z, approach_goal, *, allow_joint: bool):
        """One segment of a plan from ``q``: (trajectory, worst IK error, used a joint-space approach)
        or Unreachable."""
        name, contact, pieces = entry[0], entry[1], entry[2]
        parts = []
        worst = (0.0, 0.0)
        joint_route = False
        for piece in pieces:
            if piece[0] == "hold":
                n = max(1, int(round(piece[1] * self.rate)))
                times = np.arange(n + 1) / self.rate
                parts.append((times, np.repeat(q[None], n + 1, axis=0)))
                continue
            where = f"{label}: {name}"
            if piece[0] == "approach":
                solved = None
                if allow_joint and approach_goal is None:
                    solved = self._joint_approach(ik, frame, q, piece[1], piece[2], min_clear_z)
                    joint_route = solved is not None
                if solved is None:
                    solved = self._approach(ik, frame, q, piece[1], piece[2], where, name, min_clear_z,
                                            approach_goal)
            elif piece[0] == "transit":  # ("transit", arm slice, configuration, speed): that arm goes there
                goal = q.copy()
                goal[piece[1]] = piece[2][piece[1]]
                solved = self._transit_to(ik, frame, q, goal, piece[3], where, name, min_clear_z)
            else:
                solved = self._cartesian(ik, frame, piece[0], q, piece[1], where, name,
                                         None if contact else min_clear_z)
            if isinstance(solved, Unreachable):
                return solved
            for waypoints, lengths, speed, errs in solved:
                worst = (max(worst[0], errs[0]), max(worst[1], errs[1]))
                times, pos, _, _ = time_parameterize(waypoints, self.model.velocity, self.model.acceleration,
                                                     self.rate, cart_lengths=lengths, cart_speed=speed,
                                                     cart_accel=self.motion.cartesian_accel,
                                                     lower=self.model.lower, upper=self.model.upper)
                parts.append((times, pos))
                q = pos[-1]
        return self._concat(parts, f"{label}: {name}"), worst, joint_route

    def _clash(self, traj: JointTrajectory, where: str, name: str) -> Unreachable | None:
        """Unreachable if the arms (or the iron and the other arm) come closer than the margin."""
        hit = self.clearance.first_violation(traj.positions, self.motion.clearance_every)
        if hit is None:
            return None
        k, d, names = hit
        return Unreachable(f"{where}: the arms would come within {1000 * d:.0f} mm of each other ({names}) "
                           f"at t = {traj.times[k]:.2f} s", segment=name)

    def _cartesian(self, ik, frame, corners, q, speed, where, name, min_clear_z):
        """Straight lines through ``corners`` from ``q``: [(waypoints, lengths, speed, errors)] or Unreachable."""
        poses = [corners[0]]
        for a, b in zip(corners[:-1], corners[1:]):
            poses += line_path(a, b, step=self.motion.path_step, angle_step=self.motion.angle_step)[1:]
        if min_clear_z is not None:
            low = min(p[2, 3] for p in poses[1:])
            if low < min_clear_z - 1e-6:
                return Unreachable(f"{where} would pass {1000 * (min_clear_z - low):.1f} mm below "
                                   "the cloth surface outside a contact segment", segment=name)
        solved = self._solve_path(ik, frame, poses, q, where, name)
        if isinstance(solved, Unreachable):
            return solved
        waypoints, errs = solved
        lengths = np.concatenate([[0.0], np.cumsum([np.linalg.norm(b[:3, 3] - a[:3, 3])
                                                    for a, b in zip(poses[:-1], poses[1:])])])
        return [(waypoints, lengths, speed, errs)]

    def _approach(self, ik, frame, q, target, speed, where, name, min_clear_z, q_goal=None):
        """Transit from ``q`` to ``target`` (the pose above an action's start).

        First choice: rise vertically to the target's height if lower, then a
        straight line (yaw turning on the way). When the line is out of reach
        (typically a yaw turn that would cross a wrist limit), a joint-space
        move to an IK solution of ``target`` from the reachability seeds,
        provided the tool stays ``TRANSIT_CLEARANCE`` above the cloth; else the
        same move at ``SAFE_HEIGHT`` with vertical moves down and up.
        With ``q_goal`` (a solution of ``target``) only the joint-space moves are tried, to it.
        """
        current = self.model.pose(frame, q)
        if min_clear_z is not None and current[2, 3] < min_clear_z - 1e-3:
            return Unreachable(f"{where}: the tool starts {1000 * (min_clear_z - current[2, 3]):.0f} mm below the "
                               "cloth surface; bring the arm above the table first (move_to home_configuration())",
                               segment=name)
        corners = [current]
        if current[2, 3] < target[2, 3] - 1e-3:
            up = current.copy()
            up[2, 3] = target[2, 3]
            corners.append(up)
        corners.append(target)
        if q_goal is None:
            direct = self._cartesian(ik, frame, corners, q, speed, where, name, min_clear_z)
            if not isinstance(direct, Unreachable):
                return direct
            q_goal = self._solve_anywhere(ik, target)
            if q_goal is None:
                return direct
        else:
            direct = Unreachable(f"{where}: no collision-free transit to the chosen arm configuration",
                                 segment=name)
        moved = self._transit_to(ik, frame, q, q_goal, speed, where, name, min_clear_z)
        return direct if isinstance(moved, Unreachable) else moved

    def _joint_approach(self, ik, frame, q, target, speed, min_clear_z):
        """A straight joint-space move from ``q`` to the IK solution of ``target`` nearest ``q``, as
        pieces, or None when the tool would come within ``TRANSIT_CLEARANCE`` of the cloth, start
        below ``target``, or the move is short (a Cartesian line is then as fast and stays on the
        line). The arms' clearance is checked on the timed segment (:meth:`_run_plan`).

        Why: between actions the tool is ``lift_height`` above the cloth, where the path need not be
        straight; a straight line in joint space has no bends, so the time parameterisation can use
        the joints' full acceleration, where a Cartesian line with a yaw turn bends in joint space
        and slows down at every bend (measured: 0.3-1.5 s less per transit).
        """
        current = self.model.pose(frame, q)
        if np.linalg.norm(target[:2, 3] - current[:2, 3]) < JOINT_TRANSIT_MIN or current[2, 3] < target[2, 3] - 1e-3:
            return None
        res = ik.solve(target, q, max_iterations=80)
        if not res.reached:
            return None
        floor = (min_clear_z if min_clear_z is not None else self.motion.surface_z) + TRANSIT_CLEARANCE
        moved = self._joint_move(frame, q, res.q, speed, floor)
        if moved is None:
            return None
        return [moved]

    def _transit_to(self, ik, frame, q, q_goal, speed, where, name, min_clear_z):
        """A joint-space transit from ``q`` to ``q_goal`` that keeps the tool ``TRANSIT_CLEARANCE`` above
        the cloth: straight in joint space if that stays clear, else rising to ``SAFE_HEIGHT`` first,
        crossing there and coming down to the goal's pose. Pieces, or Unreachable."""
        floor = (min_clear_z if min_clear_z is not None else self.motion.surface_z) + TRANSIT_CLEARANCE
        moved = self._joint_move(frame, q, q_goal, speed, floor)
        if moved is not None:
            return [moved]
        current, goal = self.model.pose(frame, q), self.model.pose(frame, q_goal)
        up = current.copy()
        up[2, 3] = max(self.motion.surface_z + SAFE_HEIGHT, current[2, 3])
        high = goal.copy()
        high[2, 3] = max(up[2, 3], goal[2, 3])
        fail = Unreachable(f"{where}: no transit clear of the cloth to the arm configuration", segment=name)
        rise = self._cartesian(ik, frame, [current, up], q, speed, where, name, min_clear_z)
        res_high = ik.solve(high, q_goal, max_iterations=80)
        if isinstance(rise, Unreachable) or not res_high.reached:
            return fail
        moved = self._joint_move(frame, rise[0][0][-1], res_high.q, speed, floor)
        if moved is None:
            return fail
        if high[2, 3] <= goal[2, 3] + 1e-6:
            return rise + [moved]
        down = self._cartesian(ik, frame, [high, goal], moved[0][-1], speed, where, name, min_clear_z)
        return fail if isinstance(down, Unreachable) else rise + [moved] + down

    def _solve_anywhere(self, ik, T):
        """An IK solution of ``T`` from the reachability seeds (any branch), or None."""
        found = self._solutions(ik, T, first_only=True)
        return found[0] if found else None

    def _solutions(self, ik, T, first_only: bool = False) -> list[np.ndarray]:
        """Distinct IK solutions of ``T`` (arm configurations > 0.1 rad apart) from the reachability seeds."""
        reach = self.reach
        xy, yaw = (T[0, 3], T[1, 3]), float(np.arctan2(T[1, 0], T[0, 0]))
        tool = "iron" if ik is self.iron_ik else "grip"
        seeds = reach.nearest_seeds(tool, ik, xy, yaw)[:2] + [self.home_configuration()] + \
            reach.turned_seeds(tool, ik, xy, yaw)
        out: list[np.ndarray] = []
        for seed in seeds:
            res = ik.solve(T, seed, max_iterations=80)
            if res.reached and all(np.max(np.abs(res.q - o)) > 0.1 for o in out):
                out.append(res.q)
                if first_only:
                    break
        return out

    def _joint_move(self, frame, q0, q1, speed, floor):
        """A straight joint-space path from q0 to q1 as (waypoints, lengths, speed, errors), or None if
        the tool would come below ``floor`` on the way."""
        n = max(2, int(np.ceil(np.max(np.abs(q1 - q0)) / JOINT_PATH_STEP)) + 1)
        waypoints = q0[None] + (q1 - q0)[None] * np.linspace(0.0, 1.0, n)[:, None]
        xyz = np.array([self.model.pose(frame, w)[:3, 3] for w in waypoints])
        if xyz[:, 2].min() < floor - 1e-6:
            return None
        lengths = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xyz, axis=0), axis=1))])
        return waypoints, lengths, speed, (0.0, 0.0)

    def _solve_path(self, ik: FrameIK, frame: str, poses, q, where: str, segment: str):
        """IK along ``poses`` warm-started from ``q``; (waypoints, worst error) or Unreachable."""
        qs = [q]
        worst = (0.0, 0.0)
        for T in poses[1:]:
            res: IKResult = ik.solve(T, qs[-1], max_iterations=40, position_tol=PATH_POSITION_TOL,
                                     angle_tol=PATH_ANGLE_TOL, stay_near_seed=True)
            if not res.reached:
                x, y, z = T[:3, 3]
                return Unreachable(f"{where}: pose ({x:.3f}, {y:.3f}, {z:.3f}) unreachable by the {ik.arm} arm "
                                   f"(residual {1000 * res.position_error:.1f} mm, {res.angle_error:.1f} deg)",
                                   res.position_error, res.angle_error, segment)
            jump = float(np.max(np.abs(res.q - qs[-1])))
            if jump > MAX_JOINT_STEP:
                return Unreachable(f"{where}: the IK changed branch ({jump:.2f} rad in one step)",
                                   res.position_error, res.angle_error, segment)
            worst = (max(worst[0], res.position_error), max(worst[1], res.angle_error))
            qs.append(res.q)
        return np.stack(qs), worst

    def _timed(self, waypoints: np.ndarray, label: str) -> JointTrajectory:
        times, pos, vel, _ = time_parameterize(waypoints, self.model.velocity, self.model.acceleration, self.rate,
                                               lower=self.model.lower, upper=self.model.upper)
        return JointTrajectory(self.joint_names, times, pos, vel, label)

    def _concat(self, parts, label: str) -> JointTrajectory:
        times, pos = [parts[0][0]], [parts[0][1]]
        for tt, pp in parts[1:]:
            times.append(tt[1:] + times[-1][-1])
            pos.append(pp[1:])
        t, p = np.concatenate(times), np.concatenate(pos)
        v = np.gradient(p, t, axis=0) if len(t) > 1 else np.zeros_like(p)
        v[0] = v[-1] = 0.0
        return JointTrajectory(self.joint_names, t, p, v, label)
