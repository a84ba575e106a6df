"""The Baxter iron/pull controller: actions in, labelled joint trajectories out.

An iron action becomes (:func:`skills.control.motion_plan.iron_plan`; all
Cartesian straight lines of the soleplate, solved by PlaCo IK every
``path_step`` and timed within the joint limits):

1. ``approach``: from where the iron is to the lift height above the action's
   start (:meth:`skills.planning.surface.ClothSurface.lift_over`: 3 cm over flat
   cloth, up to 5 cm over a bump), yaw already on the wrinkle axis: a straight joint-space move to the
   IK solution nearest the current posture when the transit is longer than
   ``JOINT_TRANSIT_MIN`` and the tool stays ``TRANSIT_CLEARANCE`` above the
   cloth (and clear of the other arm), else a Cartesian line (rising first if
   it is lower); see :meth:`PathSolver.joint_approach` for why;
2. ``descend``: straight down onto the cloth and on into it to ``press_depth``,
   slowing to ``press_speed`` where the sole meets the cloth (no stop at the surface); it starts while
   the approach still slows down where every blended sample keeps the checks (:mod:`.blend`);
3. ``press`` (static) or ``slide``: hold ``press_time`` / slide to the end at
   the action's speed, at press depth;
4. ``lift``: out of the cloth at ``press_speed`` and on up to the lift height
   over the end. Descend, press or slide and lift are one contact (each a
   contact segment; the iron rests at press depth between them). The next
   action's approach is the transit.

A pull action moves a gripper (pointing down,
:func:`~skills.control.motion_plan.pull_plan`): approach, descend to
``grasp_height``, ``grasp`` (close, wait), ``pull`` along the table,
``release`` (open, wait), ``lift``; the planner sends the arm home
(:class:`~skills.planning.actions.ParkAction`) before the other arm moves. The free arm pulls with the iron
held by the other; the iron arm pulls once its iron is on the rig's iron
rest (:class:`~skills.planning.actions.RestAction`: set down, taken back,
:func:`~skills.control.motion_plan.rest_plan`). Where the iron is, is said
by ``iron_on_rest`` (an argument of :meth:`BaxterController.trajectory_for`
when planning ahead; the attribute :attr:`BaxterController.iron_on_rest`
for what the robot does now, kept by the executing behaviour).

A pose that the IK cannot reach within 2 mm / 2 deg, a jump between IK
branches, a path that would dip the iron towards the cloth outside the
contact segment, or arms closer than the clearance margin makes the whole
action :class:`Unreachable` with the residual; no partial trajectory is
returned. The concerns live in their own modules: safe bounds
(:mod:`.bounds`), park poses (:mod:`.parks`), the motion plan as data
(:mod:`.motion_plan`), path solving (:mod:`.paths`), IK branch search
(:mod:`.branches`), clearance (:mod:`.clearance`), timing (:mod:`.timing`).
"""

from __future__ import annotations

import threading
from dataclasses import replace

import numpy as np

from drivers.base import JointLimits, JointState, JointTrajectory
from drivers.rig import Rig
from skills.planning.actions import IronAction, ParkAction, PullAction, RestAction
from skills.planning.surface import LIFT_MAX, ClothSurface

from .baxter_model import JOINT_NAMES, SOLE_FRAME, BaxterModel, gripper_frame
from .bounds import outside_work_area, unsafe
from .contact import SoleClearance
from .branches import ik_solutions
from .ik import FrameIK
from .motion_plan import (PARK_ROUTES, ActionPlan, Approach, ArmTransit, Hold, Line, MotionConfig, Rise,
                          SegmentPlan, Tool, iron_plan, park_plan, pull_plan, rest_plan)
from .motions import Motion, MotionResult, MotionSegment, Unreachable
from .parks import nominal_posture, solve_home
from .paths import PathSolver
from .blend import blend_overlap, blended
from .timing import concatenate, time_parameterize

# m: an iron action whose approach cannot be one straight joint-space line is planned again with its descent
# starting each of these higher (at most LIFT_MAX), and the quickest kept (see _quicker_from_higher). 1 and 2 cm:
# 9 iron actions in a chain from home 40.81 -> 38.79 s (1.5 cm alone: 41.55 s, the posture it left made the
# next action slower; 1.5 and 3 cm the same), ironing sweep --seeds 200,202: 30.61 / 22.47 s with 1.5 cm,
# 30.44 / 22.38 s with 1 and 2 cm
HIGHER_DESCENTS = (0.01, 0.02)
OVERRUN_RETRIES = (0.5, 0.0)  # fractions of a slide's overrun tried when the planned one cannot be done
FLAT_TILT_DEG = 2.0  # the sole's tilt allowed on its way down to (and up from) a planned contact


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
        self.nominal = nominal_posture()
        self.iron_ik = FrameIK(self.model, self.iron_arm, SOLE_FRAME, self.nominal)
        self.grip_frame = gripper_frame(self.pull_arm)
        self.grip_ik = FrameIK(self.model, self.pull_arm, self.grip_frame, self.nominal)
        self.iron_tool = Tool("iron", self.iron_arm, SOLE_FRAME, self.iron_ik)
        self.grip_tool = Tool("grip", self.pull_arm, self.grip_frame, self.grip_ik)
        bare = FrameIK(self.model, self.iron_arm, gripper_frame(self.iron_arm), self.nominal)
        self._tools = {("iron", self.iron_arm): self.iron_tool, ("grip", self.pull_arm): self.grip_tool,
                       ("grip", self.iron_arm): Tool("grip", self.iron_arm, gripper_frame(self.iron_arm), bare)}
        self.paths = PathSolver(self.model, self.motion, self._solve_anywhere)
        self.sole_clearance = SoleClearance(self.model, self.rig.iron.footprint(), self.iron_arm)
        # each iron approach blended into its descent (skills.control.blend); False: every segment ends at rest.
        # Off by default: with it on, random layout 2 of the suite (tests/scenarios/test_random_layouts.py) ends
        # "clear" with a curved wrinkle still standing in the ground truth: a wrinkle the first scans miss either way,
        # which the third sees or not depending on 0.02 mm of other residuals; the blended press irons the same
        # cloth (docs/control.md, "Blending")
        self.blend = False
        # also each ironing action's lift into the next step's transit (blend_steps, the planner's): measured
        # (docs/control.md), off until the safety suite's fault phases (tests/safety/conftest.py) find the
        # approach inside a trajectory that spans two actions
        self.blend_lifts = False
        self.iron_on_rest = False  # where the iron is now (the executing behaviour keeps it): on the rest, or held
        # held by whoever uses the model from another thread than the tick's (a planning job, skills.background)
        # and by the safety lift, so that the lift never reads the model's state mid-plan
        self.lock = threading.RLock()
        self._home: np.ndarray | None = None
        self._reach = None
        self._clearances: dict[bool, object] = {}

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

    def tools(self) -> list[Tool]:
        """The frames the IK places: the iron's sole, the free arm's gripper, the iron arm's bare gripper."""
        return list(self._tools.values())

    def tool(self, kind: str, arm: str | None = None) -> Tool:
        """The ``kind`` ("iron" / "grip") tool of ``arm`` (default: the iron arm for the iron, else the free arm)."""
        arm = arm or (self.iron_arm if kind == "iron" else self.pull_arm)
        try:
            return self._tools[(kind, arm)]
        except KeyError:
            raise ValueError(f"no {kind} tool on the {arm} arm") from None

    def soleplate_pose(self, q) -> np.ndarray:
        """4x4 pose of the iron's soleplate in the table frame: hand link @ rig.iron.T_hand_sole(), or the rest's
        pose while :attr:`iron_on_rest`."""
        if self.iron_on_rest and self.rig.iron_rest is not None:
            return self.rig.iron_rest.T_table_sole()
        return self.model.pose(SOLE_FRAME, self.as_q(q))

    def gripper_pose(self, q) -> np.ndarray:
        """4x4 pose of the pulling gripper's tip frame in the table frame."""
        return self.model.pose(self.grip_frame, self.as_q(q))

    def home_configuration(self) -> np.ndarray:
        """The rest posture between actions (:func:`skills.control.parks.solve_home`)."""
        if self._home is None:
            self._home = solve_home(self.rig, self.motion, self.iron_tool, self.grip_tool, self.nominal)
            self.iron_ik.set_nominal(self._home)
            self.grip_ik.set_nominal(self._home)
        return self._home.copy()

    def prepare(self) -> None:
        """Do the one-off work now (home posture, clearance model, reachability seed grids: ~1 s)
        instead of on the first query; call it from a behaviour's ``setup``."""
        self.home_configuration()
        self.clearance_for(iron_on_rest=False)
        self.clearance_for(iron_on_rest=True)
        self.reach.prepare()

    @property
    def clearance(self):
        """The arm-to-arm clearance model with the iron in its hand (:class:`skills.control.clearance.ArmClearance`)."""
        return self.clearance_for(iron_on_rest=False)

    def clearance_for(self, *, iron_on_rest: bool):
        """The clearance model with the iron in its hand, or on its rest (the hand bare)."""
        if iron_on_rest not in self._clearances:
            from .clearance import ArmClearance
            self._clearances[iron_on_rest] = ArmClearance(self.rig, self.motion.arm_clearance,
                                                          with_iron=not iron_on_rest)
        return self._clearances[iron_on_rest]

    @property
    def reach(self):
        """The reachability query the planners take (:class:`skills.control.reachability.BaxterReach`)."""
        if self._reach is None:
            from .reachability import BaxterReach
            self._reach = BaxterReach(self)
        return self._reach

    # ---------------------------------------------------------------- motions
    def trajectory_for(self, action, q_start, *, iron_on_rest: bool | None = None,
                       surface: ClothSurface | None = None, lift_extra: float = 0.0) -> MotionResult:
        """The motion of one planned action (iron, pull, rest or park) from joint state ``q_start``, or why it
        cannot be done. ``iron_on_rest``: where the iron is when the action starts (default: now,
        :attr:`iron_on_rest`). ``surface``: how high the cloth stands (default: flat, with the allowance of
        :mod:`skills.control.contact`); outside planned contact the sole's footprint keeps above it.
        ``lift_extra``: an iron action's lift ends this much higher (m, at most ``LIFT_MAX`` above the cloth),
        for the next action's approach (the planner's look-ahead, :mod:`skills.planning.iteration`)."""
        self.home_configuration()
        surface = surface if surface is not None else ClothSurface(surface_z=self.motion.surface_z)
        q0 = self.as_q(q_start)
        on_rest = self.iron_on_rest if iron_on_rest is None else bool(iron_on_rest)
        if not self.model.within_limits(q0, tol=1e-6):
            return Unreachable(f"{action.label}: start state is outside the joint limits", segment="start")
        clearance = self.clearance_for(iron_on_rest=on_rest)
        home = self.home_configuration()
        if isinstance(action, PullAction):
            if action.arm == self.iron_arm and not on_rest:
                return Unreachable(f"{action.label}: the {action.arm} arm holds the iron (set it on its rest first)",
                                   segment="arm")
            if action.arm not in (self.iron_arm, self.pull_arm):
                return Unreachable(f"{action.label}: no {action.arm} arm", segment="arm")
            plan = pull_plan(action, self.tool("grip", action.arm), self.motion, self.iron_arm)
            return self._with_branches(plan, q0, clearance, surface)
        if isinstance(action, RestAction):
            if self.rig.iron_rest is None:
                return Unreachable(f"{action.label}: the rig has no iron rest", segment="check")
            if (action.kind == "set_down") == on_rest:
                return Unreachable(f"{action.label}: the iron is {'already' if on_rest else 'not'} on its rest",
                                   segment="check")
            plan = rest_plan(action, self.rig.iron_rest.T_table_sole(), self.iron_tool, self.motion, home)
            return self._with_branches(plan, q0, self.clearance_for(iron_on_rest=False), surface)
        if isinstance(action, ParkAction):
            tool = self.iron_tool if action.arm == self.iron_arm else self.tool("grip", action.arm)
            first = None
            for route in PARK_ROUTES:  # the first that keeps clear of the cloth and the other arm
                plan = park_plan(action.label, tool, self.motion, home, self.model.pose(tool.frame, home), route)
                parked = self._run_plan(plan, q0, min_clear_z=plan.floor_z, clearance=clearance,
                                        surface=None if on_rest else surface)
                if parked.ok:
                    return parked
                first = first or parked
            return first
        if isinstance(action, IronAction):
            if on_rest:
                return Unreachable(f"{action.label}: the iron is on its rest (take it back first)", segment="check")
            bad = unsafe(action) or outside_work_area(self.rig, action)
            if bad:
                return Unreachable(f"{action.label}: {bad}", segment="check")
            if not 0.0 <= lift_extra <= LIFT_MAX:
                raise ValueError(f"lift_extra must be in [0, {LIFT_MAX}] m, not {lift_extra}")
            return self._iron_with_fallbacks(action, q0, surface, lift_extra)
        raise TypeError(f"trajectory_for takes an iron, pull, rest or park action, not {type(action).__name__}")

    def lift_off(self, q_current, height: float | None = None) -> MotionResult:
        """Get the iron off the cloth from wherever it is (for halts, faults and cancelled presses).

        One segment, ``lift``: the sole rises straight up, keeping its
        orientation, to ``height`` (default ``LIFT_MAX``, the highest lift) above the cloth
        surface; ``contact`` is True because it starts on the cloth. If the
        sole is already that high, the segment is a single sample. If the
        straight line is out of reach, a joint-space move of the iron arm to
        its home posture is returned instead if the sole never comes lower
        than where it starts and the arms keep their clearance; otherwise Unreachable.
        """
        m = self.motion
        q0 = self.as_q(q_current)
        target_z = m.surface_z + (LIFT_MAX if height is None else height)
        current = self.model.pose(SOLE_FRAME, q0)
        label = "lift off"
        if current[2, 3] >= target_z - 1e-4:
            traj = JointTrajectory(self.joint_names, np.array([0.0]), q0[None].copy(), np.zeros((1, 14)),
                                   f"{label}: lift")
            return Motion(label, (MotionSegment("lift", traj, False),))
        up = current.copy()
        up[2, 3] = target_z
        plan = ActionPlan(label, self.iron_tool, (SegmentPlan("lift", (Line((current, up), m.vertical_speed),),
                                                              contact=True, sole="contact"),), up, m.surface_z)
        result = self._run_plan(plan, q0, min_clear_z=None, clearance=self.clearance, surface=None)
        if result.ok:
            return result
        home = self.home_configuration()
        goal = q0.copy()
        sl = self.model.arm_slice(self.iron_arm)
        goal[sl] = home[sl]
        moved = self.paths.joint_move(self.iron_tool, q0, goal, m.vertical_speed, current[2, 3] - 1e-4)
        if moved is None:
            return result
        traj = concatenate([self._time(moved)], self.joint_names, f"{label}: lift")
        clash = self._clash(self.clearance, traj, f"{label}: lift (joint-space, to home)", "lift")
        if clash is not None:  # the fallback keeps the arms apart like every other motion
            return clash
        return Motion(label, (MotionSegment("lift", traj, True),))

    def move_to(self, q_goal, q_start, label: str = "move") -> JointTrajectory:
        """A joint-space, rest-to-rest trajectory from ``q_start`` to ``q_goal`` within the limits.

        Raises ValueError if either end is outside the joint limits.
        """
        q0, q1 = self.as_q(q_start), self.as_q(q_goal)
        for name, q in (("start", q0), ("goal", q1)):
            if not self.model.within_limits(q, tol=1e-6):
                raise ValueError(f"{label}: {name} configuration is outside the joint limits")
        times, pos, vel, _ = time_parameterize(np.stack([q0, q1]), self.model.velocity, self.model.acceleration,
                                               self.rate, lower=self.model.lower, upper=self.model.upper)
        return JointTrajectory(self.joint_names, times, pos, vel, label)

    def _iron_with_fallbacks(self, a: IronAction, q0: np.ndarray, surface: ClothSurface,
                             lift_extra: float = 0.0) -> MotionResult:
        """The motion of ``a``; for a slide that cannot be done as planned, in turn: the overrun past
        its wrinkle (``a.covers``) halved, then none; then the same slide run the other way (V-point
        leading the other way), with the same overruns. The wrinkle itself is never shortened, and
        ``Motion.note`` says what changed and why. Why: the planner checks the reach at points a few
        cm apart, so the path between them can still fail -- measured on 217 random single slides
        from home (bench-like sweep, seed 5): 7 failed as planned (at the near corners, or where the
        wrist would have to change IK branch mid-slide), 2 after these fallbacks."""
        first = self._iron_motion(a, q0, surface, lift_extra)
        if first.ok or a.kind != "slide":
            return first
        for variant, how in ((a, ""), (a.reversed(), "run the other way, ")):
            for fraction in ((1.0,) if variant is not a else ()) + OVERRUN_RETRIES:
                shorter = _with_overrun(variant, fraction)
                if shorter is None:
                    continue
                retry = self._iron_motion(shorter, q0, surface, lift_extra)
                if retry.ok:
                    overrun = "" if fraction == 1.0 else f"overrun shortened to {100 * fraction:.0f}%, "
                    return replace(retry, note=f"{how}{overrun}as planned it failed: {first.reason}")
        return first

    def _iron_motion(self, a: IronAction, q0: np.ndarray, surface: ClothSurface | None = None,
                     lift_extra: float = 0.0) -> MotionResult:
        surface = surface if surface is not None else ClothSurface(surface_z=self.motion.surface_z)
        c = self.sole_clearance
        end_lift = surface.lift_over(a.exit, c.radius, c.margin)
        lifts = (surface.lift_over(a.start, c.radius, c.margin), max(end_lift, min(end_lift + lift_extra, LIFT_MAX)))
        first = self._with_branches(iron_plan(a, self.iron_tool, self.motion, lifts), q0, self.clearance, surface)
        if first.ok:
            return self._quicker_from_higher(a, q0, surface, lifts, first)
        if lifts == (LIFT_MAX, LIFT_MAX):
            return first
        # the lift clears the cloth over the ends; a route that passes nearer a bump may need more: the highest
        high = self._with_branches(iron_plan(a, self.iron_tool, self.motion, (LIFT_MAX, LIFT_MAX)), q0,
                                   self.clearance, surface)
        return high if high.ok else first

    def _quicker_from_higher(self, a: IronAction, q0, surface, lifts, motion: Motion) -> Motion:
        """``motion``, or the same action with its descent starting ``HIGHER_DESCENTS`` higher when that takes
        less robot time. Only where the approach is not one straight joint-space line: a straight line between
        two postures 3 cm up often bows below the 2 cm floor (or tilts a corner of the sole into the cloth's
        margin), and the raised approach then goes up, across and down, stopping twice; to a pose 1-2 cm
        higher the straight line often keeps the floor, and the longer descent costs less than the stops
        (measured: a slide's approach and descent 2.79 -> 2.04 s from 1.5 cm higher; from 3 cm higher it
        never paid off).
        The descent is the same vertical line, only longer: flat, checked like every other."""
        if motion.segment("approach").straight_in_joint_space():
            return motion
        best = motion
        for dh in HIGHER_DESCENTS:
            h = min(lifts[0] + dh, LIFT_MAX)
            if h <= lifts[0] + 1e-9:
                continue
            other = self._with_branches(iron_plan(a, self.iron_tool, self.motion, (h, lifts[1])), q0,
                                        self.clearance, surface)
            if other.ok and other.duration < best.duration - 1e-9:
                best = other
        return best

    def _with_branches(self, plan: ActionPlan, q0, clearance, surface) -> MotionResult:
        """Run ``plan`` continuing from ``q0``; if it fails, again through each other IK branch of the
        pose above the start (reached by a joint-space transit). The first success wins; if none, the
        first failure is returned."""
        first = self._run_plan(plan, q0, min_clear_z=plan.floor_z, clearance=clearance, surface=surface)
        if first.ok:
            return first
        for q_goal in ik_solutions(self.reach, plan.tool, plan.above_start, self.home_configuration()):
            retry = self._run_plan(plan, q0, min_clear_z=plan.floor_z, approach_goal=q_goal, clearance=clearance,
                                   surface=surface)
            if retry.ok:
                return retry
        return first

    def _solve_anywhere(self, tool: Tool, T):
        """An IK solution of ``T`` on any branch (the reachability seeds), or None."""
        found = ik_solutions(self.reach, tool, T, self.home_configuration(), first_only=True)
        return found[0] if found else None

    # ---------------------------------------------------------------- machinery
    def _run_plan(self, plan: ActionPlan, q0, *, min_clear_z, clearance, surface,
                  approach_goal=None) -> MotionResult:
        """Solve and time every piece of every segment; the first failure aborts the whole motion.
        Each timed segment is checked for arm clearance and for the iron (:meth:`_sole_problem`; ``surface``
        None: the iron does not move); an approach whose joint-space route fails either check is rebuilt
        without it."""
        segments, q, t = [], q0, 0.0
        worst = (0.0, 0.0)
        for seg in plan.segments:
            built = self._segment(plan, seg, q, min_clear_z, approach_goal, allow_joint=True, surface=surface)
            if isinstance(built, Unreachable):
                return built
            traj, errs, joint_route = built
            where = f"{plan.label}: {seg.label}"
            clash = self._clash(clearance, traj, where, seg.label) or self._sole_problem(seg, traj, surface, where)
            if clash is not None and joint_route:
                built = self._segment(plan, seg, q, min_clear_z, approach_goal, allow_joint=False, surface=surface)
                if isinstance(built, Unreachable):
                    return built
                traj, errs, _ = built
                clash = self._clash(clearance, traj, where, seg.label) or self._sole_problem(seg, traj, surface, where)
            if clash is not None:
                return clash
            worst = (max(worst[0], errs[0]), max(worst[1], errs[1]))
            segments.append(MotionSegment(seg.label, traj, seg.contact, seg.gripper, t, plan.tool.arm, seg.sole))
            t += traj.duration
            q = traj.positions[-1]
        if self.blend and surface is not None:
            segments = self._blended(segments, clearance, surface, self.paths._floor(min_clear_z))
        return Motion(plan.label, tuple(segments), worst)

    def blend_steps(self, before: Motion, after: Motion, surface: ClothSurface | None = None) -> tuple[Motion, Motion] | None:
        """``before`` (an ironing action) and ``after`` (the next action or the iron's park, planned from where
        ``before`` ends) with ``before``'s lift blended into ``after``'s first segment (:mod:`.blend`): the transit
        starts while the lift still rises, where every blended sample keeps the joint limits, the speed caps, the
        transit floor, the sole's margin above ``surface`` (default: flat) and the arms' clearance. The blended
        samples are the transit's (a "clear" segment), the lift ends moving (its ``blend``) and is that much
        shorter. None: no blend (``blend`` off, not a lift into a transit of the iron, or no overlap keeps every
        check; ``blend_lifts`` off)."""
        if not (self.blend and self.blend_lifts) or not before.segments or not after.segments:
            return None
        surface = surface if surface is not None else ClothSurface(surface_z=self.motion.surface_z)
        last, first = before.segments[-1], after.segments[0]
        if last.label != "lift" or not last.contact or last.sole != "flat" or last.blend or last.arm != self.iron_arm \
                or first.contact or first.sole != "clear" or first.gripper is not None or first.blended_start or \
                first.arm != self.iron_arm:
            return None
        a, b = last.trajectory.positions, first.trajectory.positions
        if np.max(np.abs(a[-1] - b[0])) > 1e-9:
            return None
        dt = 1.0 / self.rate
        k = self._overlap(a, b, self.clearance, surface, self.paths._floor(self.motion.surface_z),
                          len(b) - 2 - first.blend)
        if k == 0:
            return None
        c = blended(a, b, k)
        v = np.gradient(c, dt, axis=0)
        v[0] = 0.0
        n_a = len(a)
        va = v[:n_a - k]
        vb = first.trajectory.velocities.copy() if first.trajectory.velocities is not None else np.gradient(b, dt, axis=0)
        vb[:k + 1] = v[n_a - 1 - k:n_a]
        lift = replace(last, trajectory=JointTrajectory(self.joint_names, np.arange(n_a - k) * dt, c[:n_a - k], va,
                                                        last.trajectory.label), blend=k)
        transit = replace(first, trajectory=JointTrajectory(self.joint_names, first.trajectory.times.copy(),
                                                            c[n_a - 1 - k:], vb, first.trajectory.label),
                          blended_start=k)
        return (replace(before, segments=before.segments[:-1] + (lift,)),
                replace(after, segments=(transit,) + after.segments[1:]))

    def _overlap(self, a, b, clearance, surface: ClothSurface, floor: float, most: int | None = None) -> int:
        """:func:`.blend.blend_overlap` of ``a`` into ``b`` with the iron's checks of every blended sample: the
        transit floor ``floor``, the sole's margin above ``surface``, the arms' clearance."""
        m = self.motion

        def xyz(qs):
            return np.array([self.model.pose(SOLE_FRAME, q)[:3, 3] for q in qs])

        def ok(window):
            return bool(xyz(window)[:, 2].min() >= floor - 1e-9) and \
                self.sole_clearance.first_violation(window, surface) is None and \
                clearance.first_violation(window, m.clearance_every) is None

        return blend_overlap(a, b, 1.0 / self.rate, self.model.velocity, self.model.acceleration, tool_xyz=xyz,
                             speed=m.transit_speed, vertical_speed=m.vertical_speed, check=ok, max_samples=most)

    def _blended(self, segments: list[MotionSegment], clearance, surface: ClothSurface,
                 floor: float) -> list[MotionSegment]:
        """``segments`` with each iron approach blended into the descent after it (:mod:`.blend`): the descent
        starts while the approach slows down, where every blended sample keeps the joint limits, the tool's
        speed caps, the transit floor (``floor``, table z: the blended samples are still the transit's), the
        sole's margin above ``surface`` and the arms' clearance. The approach then ends moving
        (its ``blend``: how many of its samples are blended), and the descent is its own samples from there on (the straight, flat line onto the cloth)."""
        out = list(segments)
        dt = 1.0 / self.rate
        for i in range(len(out) - 1):
            first, second = out[i], out[i + 1]
            # only a transit into the flat descent onto a planned contact with the cloth (not onto the iron rest)
            if first.label != "approach" or first.contact or first.sole != "clear" or not second.contact or \
                    second.sole != "flat" or second.gripper is not None:
                continue
            a, b = first.trajectory.positions, second.trajectory.positions
            k = self._overlap(a, b, clearance, surface, floor)
            if k == 0:
                continue
            c = blended(a, b, k)
            v = np.gradient(c, dt, axis=0)
            v[0] = v[-1] = 0.0
            n_a = len(a)
            ta = JointTrajectory(self.joint_names, np.arange(n_a) * dt, c[:n_a], v[:n_a], first.trajectory.label)
            tb = JointTrajectory(self.joint_names, np.arange(len(c) - n_a + 1) * dt, c[n_a - 1:], v[n_a - 1:],
                                 second.trajectory.label)
            out[i] = replace(first, trajectory=ta, blend=k)
            out[i + 1] = replace(second, trajectory=tb)
        t = 0.0  # the segments' start times within the motion, again
        for i, s in enumerate(out):
            out[i] = replace(s, start=t)
            t += s.duration
        return out

    def _segment(self, plan: ActionPlan, seg, q, min_clear_z, approach_goal, *, allow_joint: bool, surface=None):
        """One segment from ``q``: (trajectory, worst IK error, used a joint-space approach) or Unreachable.
        While a "clear" segment of the iron is solved, its joint-space moves keep the sole's footprint above
        ``surface`` at every waypoint (else a higher route is taken)."""
        if surface is not None and seg.sole == "clear":
            margin = self.sole_clearance.margin
            self.paths.footprint_ok = lambda w: self.sole_clearance.gap(w, surface)[0] >= margin
        try:
            return self._solve_segment(plan, seg, q, min_clear_z, approach_goal, allow_joint=allow_joint)
        finally:
            self.paths.footprint_ok = None

    def _solve_segment(self, plan: ActionPlan, seg, q, min_clear_z, approach_goal, *, allow_joint: bool):
        tool, where = plan.tool, f"{plan.label}: {seg.label}"
        parts = []
        worst = (0.0, 0.0)
        joint_route = False
        for piece in seg.pieces:
            if isinstance(piece, Hold):
                n = max(1, int(round(piece.seconds * self.rate)))
                parts.append((np.arange(n + 1) / self.rate, np.repeat(q[None], n + 1, axis=0)))
                continue
            if isinstance(piece, Approach):
                solved = None
                if allow_joint and approach_goal is None:
                    solved = self.paths.joint_approach(tool, q, piece.target, piece.speed, min_clear_z)
                    joint_route = solved is not None
                if solved is None:
                    solved = self.paths.approach(tool, q, piece.target, piece.speed, where, seg.label, min_clear_z,
                                                 approach_goal)
                    if allow_joint and approach_goal is None:  # the joint-space routes over the floor
                        others = self.paths.arched_approaches(tool, q, piece.target, piece.speed, min_clear_z) + \
                            [self.paths.raised_approach(tool, q, piece.target, piece.speed, min_clear_z)]
                        for other in others:
                            if other is not None and (isinstance(solved, Unreachable) or
                                                      self._seconds(other) < self._seconds(solved)):
                                solved, joint_route = other, True  # a failed check rebuilds it without
            elif isinstance(piece, ArmTransit):
                goal = q.copy()
                sl = self.model.arm_slice(piece.arm)
                goal[sl] = piece.q[sl]
                solved = self.paths.transit_to(tool, q, goal, piece.speed, where, seg.label, min_clear_z)
            elif isinstance(piece, Line):
                solved = self.paths.cartesian(tool, list(piece.corners), q, piece.speed, where, seg.label,
                                              None if seg.contact else min_clear_z)
            elif isinstance(piece, Rise):
                here = self.model.pose(tool.frame, q)
                if here[2, 3] >= piece.z - 1e-4:
                    continue
                up = here.copy()
                up[2, 3] = piece.z
                solved = self.paths.cartesian(tool, [here, up], q, piece.speed, where, seg.label, min_clear_z)
            else:
                raise TypeError(f"unknown motion piece {piece!r}")
            if isinstance(solved, Unreachable):
                return solved
            for part in solved:
                worst = (max(worst[0], part[3][0]), max(worst[1], part[3][1]))
                timed = self._time(part)
                parts.append(timed)
                q = timed[1][-1]
        return concatenate(parts, self.joint_names, where), worst, joint_route

    def _seconds(self, pieces) -> float:
        """How long solved pieces take once timed."""
        return float(sum(self._time(p)[0][-1] for p in pieces))

    def _time(self, piece) -> tuple[np.ndarray, np.ndarray]:
        """(times, positions) of a solved piece, within the joint limits and its Cartesian speed cap."""
        waypoints, lengths, speed, _ = piece
        times, pos, _, _ = time_parameterize(waypoints, self.model.velocity, self.model.acceleration, self.rate,
                                             cart_lengths=lengths, cart_speed=speed,
                                             cart_accel=self.motion.cartesian_accel, lower=self.model.lower,
                                             upper=self.model.upper)
        return times, pos

    def _sole_problem(self, seg: SegmentPlan, traj: JointTrajectory, surface: ClothSurface | None,
                      where: str) -> Unreachable | None:
        """Unreachable if, outside planned contact, the sole's footprint comes within the margin of the cloth
        ("clear" segments) or tilts on its way to or from a contact ("flat")."""
        if surface is None or seg.sole in ("contact", "free"):
            return None
        if seg.sole == "flat":
            for k in range(0, len(traj.positions), 5):
                T = self.model.pose(SOLE_FRAME, traj.positions[k])
                tilt = float(np.degrees(np.arccos(np.clip(T[2, 2], -1.0, 1.0))))
                if tilt > FLAT_TILT_DEG:
                    return Unreachable(f"{where}: the sole would tilt {tilt:.1f} deg on its way to the cloth at "
                                       f"t = {traj.times[k]:.2f} s", segment=seg.label)
            return None
        hit = self.sole_clearance.first_violation(traj.positions, surface)
        if hit is None:
            return None
        k, gap, (x, y), tilt = hit
        return Unreachable(f"{where}: the sole's footprint would come within {1000 * max(gap, 0.0):.0f} mm of the "
                           f"cloth (margin {1000 * self.sole_clearance.margin:.0f} mm) at ({x:.3f}, {y:.3f}), "
                           f"tilted {tilt:.0f} deg, at t = {traj.times[k]:.2f} s", segment=seg.label)

    def _clash(self, clearance, traj: JointTrajectory, where: str, name: str) -> Unreachable | None:
        """Unreachable if the arms (or the iron and the other arm) come closer than the margin."""
        hit = clearance.first_violation(traj.positions, self.motion.clearance_every)
        if hit is None:
            return None
        k, d, names = hit
        return Unreachable(f"{where}: the arms would come within {1000 * d:.0f} mm of each other ({names}) "
                           f"at t = {traj.times[k]:.2f} s", segment=name)
