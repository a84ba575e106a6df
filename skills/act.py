"""Acting on an analysis: plan the iteration (pull, or iron), then run its actions one segment at a time.

``PlanActions`` makes the iteration's plan with :func:`skills.planning.plan_iteration` -- the
same function ``ironing plan`` calls -- every action with its motion. ``ExecutePull`` and
``ExecuteIron`` send those motions segment by segment (approach, descend, press or slide, lift
...), polling them on later ticks; their feedback names the action and segment. An ironing action
stops at press depth before and after its press or slide, and back up at the lift height: the
descent goes on into the cloth and the lift starts in it, without stopping at the surface; where the
controller blended the approach into the descent (:mod:`skills.control.blend`, ``MotionSegment.blend``)
the two are sent as one trajectory (with ``blend_lifts``, a lift and the next action's approach or the
park too), and each tick is watched by the rule of the segment its time falls in (of the action it
belongs to). A motion is computed again only when the robot is not where the plan has it start (after a
pause).

While the iron moves, every tick compares the measured posture with the cloth's bound
(:mod:`skills.control.contact`): outside a planned contact the sole's footprint must stay above
it, or the behaviour fails and the iron is lifted (an unplanned contact is a planner failure,
never ironing). ``contacts`` counts the planned contacts made (a run of consecutive contact
segments -- descend, press or slide, lift -- is one).
"""

from __future__ import annotations

import numpy as np
from py_trees.common import Status

from drivers.base import TrajectoryState
from drivers.errors import DeviceFault

from .background import Background
from .base import SetupError, Skill
from .planning import PlannerConfig, Targets, plan_iteration
from .planning.iteration import ironings_tried, pulls_tried
from .planning.actions import PullAction, RestAction
from .planning.config import MAX_PASSES, MAX_PRESS_TIME, press_protected
from .ports import Port
from .planning.surface import LIFT_MAX
from .resources import controller_of, rig_of
from .safety import lift_iron, robot_stopped

START_TOLERANCE = 1e-3  # rad: a planned motion is sent as it is when the robot is this close to its start
ON_CLOTH = 0.005  # m: on its way down to or up from a contact, a sole this low counts as resting on the cloth

PLANNER_PORTS = (
    Port("order", "param", str, "optimal", "ironing order: optimal | greedy"),
    Port("press_depth", "param", float, 0.010, "m into the foam (<= 15 mm)"),
    Port("press_time", "param", float, 1.0, "s held for a static press"),
    Port("slide_speed", "param", float, 0.10, "m/s along a slide"),
    Port("slide_overrun", "param", float, -1.0,
         "m a slide runs past each end of its wrinkle so the ends get a full pass; -1 = half the iron"),
    Port("max_pull", "param", float, 0.08, "longest pull, m"),
    Port("iron_arm_pulls", "param", bool, True, "the iron arm may set the iron on its rest and pull"),
    Port("park", "param", bool, True, "end the ironing with the iron back at its park"),
    Port("iron_tries", "param", int, 2,
         "a wrinkle still seen where this many earlier iterations ironed it is left (check tried)"),
    Port("repass_height", "param", float, 0.0,
         "m: a wrinkle standing this high in the fused height map is pressed twice as long; 0 = one pass"),
    Port("repass_slide_height", "param", float, 0.0,
         "m: a wrinkle standing this high in the fused height map is slid there and back; 0 = one pass"),
)


def planner_settings(params: dict, rig, thresholds=None, **overrides) -> tuple[PlannerConfig, dict]:
    """The planner config and the plan options (order, park) from ``PlanActions``' params (a node's, or the
    defaults for what is missing), then ``overrides``, with ``thresholds`` (an analysis'; default the
    defaults). ValueError names a setting out of its bounds. The mission and ``ironing plan`` both use it."""
    p = {port.name: port.default for port in PLANNER_PORTS}
    p.update({k: v for k, v in params.items() if k in p})
    p.update(overrides)
    extra = {} if thresholds is None else {"thresholds": thresholds}
    config = PlannerConfig.for_rig(rig, press_depth=float(p["press_depth"]), press_time=float(p["press_time"]),
                                   slide_speed=float(p["slide_speed"]), max_pull=float(p["max_pull"]),
                                   slide_overrun=None if p["slide_overrun"] < 0 else float(p["slide_overrun"]),
                                   iron_arm_pulls=bool(p["iron_arm_pulls"]), iron_tries=p["iron_tries"],
                                   repass_height=float(p["repass_height"]),
                                   repass_slide_height=float(p["repass_slide_height"]), **extra)
    if p["order"] not in ("optimal", "greedy"):
        raise ValueError(f"order must be 'optimal' or 'greedy', not {p['order']!r}")
    return config, {"order": p["order"], "park": bool(p["park"])}


class PlanActions(Skill):
    """Plan the iteration: pull the bumps, or else iron every wrinkle that can be ironed; say what is left.

    See :mod:`skills.planning.iteration`: bumps above the pulling threshold are pulled first (the
    other arm parked clear, or the iron set on its rest and its arm pulling); when none can be, the
    wrinkles outside the keep-out of the bumps still standing are ironed. Every action gets its
    motion now, from where the robot is (seconds of computing: in one tick on the fast clock, on a
    thread of its own in a real-time run, :mod:`skills.background`; the robot stands still meanwhile).

    - RUNNING while the planning runs (real time only; the feedback says for how long);
    - SUCCESS with ``plan`` (a :class:`skills.planning.IterationPlan`), ``pull_plan`` (its
      :class:`~skills.planning.PullPlan` when the iteration pulls, else None) and ``iron_plan``
      (its :class:`~skills.planning.IroningPlan` when it irons, else None);
    - FAILURE if the analysis cannot be planned from. The settings are checked when the tree is
      built (``ironing validate`` names a bad one, and a press time the iron's dwell watchdog
      could not protect).
    """

    PORTS = PLANNER_PORTS + (
        Port("analysis", "in", object, doc="the analysis"),
        Port("history", "in", list, [], "the earlier iterations' details (a pull that left its bump is not "
             "redone; a wrinkle ironed iron_tries times and still there is left)"),
        Port("plan", "out", object, doc="the iteration's plan"),
        Port("pull_plan", "out", object, doc="the pulls, when the iteration pulls"),
        Port("iron_plan", "out", object, doc="the ironing, when the iteration irons"),
    )

    def __init__(self, name: str, **values):
        super().__init__(name, **values)
        from drivers.rig import Rig

        self._config, self._options = planner_settings(self._params, Rig())  # bounds checked at build time
        self._planning = Background(self, "planning")

    @classmethod
    def tree_problems(cls, node, others) -> list[tuple[str, str]]:
        """(port, message) for each ExecuteIron of the same tree whose dwell watchdog cannot protect this
        node's presses (``executive.builder`` asks every skill class for these after building a tree)."""
        out = []
        for other in others:
            if isinstance(other, ExecuteIron) and not other._dwell_problem():
                passes = MAX_PASSES if node.param("repass_height") > 0 else 1
                why = press_protected(passes * node.param("press_time"), other.param("dwell_limit"),
                                      other.param("lift_margin"))
                if why and passes > 1:
                    why = f"{why} ({passes} passes of {node.param('press_time'):g} s: repass_height)"
                if why:
                    out.append(("press_time", f"{why} ({other.path})"))
        return out

    def setup(self, **kwargs):
        super().setup(**kwargs)
        self.rig = rig_of(self.drivers)
        self.controller = controller_of(self.drivers)
        self._config, self._options = planner_settings(self._params, self.rig)

    def update(self) -> Status:
        if self._planning.idle:
            targets = Targets.of(self.read("analysis"))
            config, _ = planner_settings(self._params, self.rig, targets.thresholds)
            start = self.controller.as_q(self.require("robot").joint_state())
            tried, ironed = pulls_tried(self.read("history")), ironings_tried(self.read("history"))
            controller, rig, options = self.controller, self.rig, self._options

            def plan():
                with controller.lock:
                    return plan_iteration(targets, config, rig, order=options["order"], reach=controller.reach,
                                          motions=controller, start=start, park=options["park"], tried=tried,
                                          ironed=ironed)
            self._planning.start(plan)
        if self._planning.running:
            self.feedback_message = f"planning ({self._planning.elapsed:.1f} s)"
            return Status.RUNNING
        plan = self._planning.take()
        self.write("plan", plan)
        self.write("pull_plan", plan.pulls if plan.kind == "pull" else None)
        self.write("iron_plan", plan.ironing if plan.kind == "iron" else None)
        counts = {"pull": len(plan.pulls.actions) if plan.pulls else 0,
                  "iron": len(plan.ironing.actions) if plan.ironing else 0}
        self.feedback_message = (f"{plan.kind}: {counts['pull']} pulls, {counts['iron']} ironing actions, "
                                 f"{len(plan.left)} left")
        return Status.SUCCESS

    def terminate(self, new_status: Status) -> None:
        self._planning.abandon()  # halted mid-planning: its plan is not wanted


def _time_by_kind(segments) -> dict[str, float]:
    """Robot time (s) of an action's segments by their label (approach, press, pull, ...), for the report."""
    out: dict[str, float] = {}
    for s in segments:
        out[s.label] = round(out.get(s.label, 0.0) + s.duration, 3)
    return out


class _ExecuteActions(Skill):
    """Runs a plan's steps through the controller, one segment at a time (see the module doc).

    Subclasses say where the plan is (``plan`` port) and what to do on a halt.
    """

    def setup(self, **kwargs):
        super().setup(**kwargs)
        self.robot = self.require("robot")
        self.controller = controller_of(self.drivers)

    def initialise(self) -> None:
        plan = self.read("plan")
        self._plan = plan
        self._steps = plan.sequence()
        self._index = 0
        self._segments: list = []
        self._segment = -1
        self._done: list[dict] = []
        self._skipped: list[dict] = []
        self._contacts = 0
        self._resuming = False
        self._ended = False
        # the trajectory sent: its (step, segment) pairs, their end times in it, which one runs (see _follow_chain)
        self._chain, self._chain_ends, self._chain_pos, self._sent_at = [], [], 0, 0.0

    def pause(self) -> None:
        """Make the rig safe mid-action (as on a halt); the action starts again from its approach on resume."""
        if getattr(self, "_steps", None) is None or self.status != Status.RUNNING:
            return
        self.make_safe()
        self._segments, self._segment = [], -1
        self._resuming = True

    @property
    def _current(self):
        return self._segments[self._segment] if 0 <= self._segment < len(self._segments) else None

    @property
    def action(self):
        """The action running now (None between actions)."""
        return self._steps[self._index][0] if self._segments and self._index < len(self._steps) else None

    def update(self) -> Status:
        if self.robot.estopped():
            raise DeviceFault(self.robot.name, "e-stop engaged")
        if self._resuming:  # after a pause: let the safety motion finish, then redo the action
            if self.robot.poll_trajectory().state is TrajectoryState.RUNNING:
                return Status.RUNNING
            self._resuming = False
        segment = self._current
        if segment is not None:
            status = self.robot.poll_trajectory()
            if status.state is TrajectoryState.RUNNING:
                self._follow_chain(self.clock.now() - self._sent_at)
                self.watch(self._current)
                return Status.RUNNING
            if status.state is not TrajectoryState.SUCCEEDED:
                raise DeviceFault(self.robot.name, f"{segment.trajectory.label}: {status.state.value} "
                                                   f"{status.message}".strip())
            self._follow_chain(float("inf"))
            self.segment_done(self._current)
        return self._next()

    def _follow_chain(self, elapsed: float) -> None:
        """Within segments sent as one trajectory (each but the last blending into the next,
        ``MotionSegment.blend``; the lift of one action into the next action's approach too): make the segment
        the robot is in ``elapsed`` s after the trajectory was sent the current one (and its action the current
        one), so that the contact monitor and the dwell watchdog check every tick by the rules of the segment
        it falls in."""
        while self._chain_pos < len(self._chain) - 1 and elapsed >= self._chain_ends[self._chain_pos] - 1e-9:
            self.segment_done(self._segments[self._segment])
            self._chain_pos += 1
            index, k = self._chain[self._chain_pos]
            if index != self._index:  # on into the next action
                self._finish_step()
                self._use(self._steps[index][1])
            self._segment = k
            self._begin(self._segments[self._segment])

    def _finish_step(self) -> None:
        self._done.append({"action": self._steps[self._index][0].label,
                           "robot_time": round(self._segments[-1].end, 3),
                           "segments": _time_by_kind(self._segments),
                           **self._note})
        self._index += 1

    def _use(self, motion) -> None:
        self._segments = list(motion.segments)
        self._note = {"note": motion.note} if getattr(motion, "note", "") else {}

    def _chain_from_here(self) -> list[tuple[int, int]]:
        """(step, segment) of the current segment and of those it blends into, in order: what is sent as one
        trajectory. Past the end of an action's motion only into the next action's planned motion, which starts
        where this one ends."""
        chain = [(self._index, self._segment)]
        index, k, segments = self._index, self._segment, self._segments
        while segments[k].blend:
            if k + 1 < len(segments):
                k += 1
            else:
                planned = self._steps[index + 1][1] if index + 1 < len(self._steps) else None
                end = segments[k].trajectory.positions[-1]
                if planned is None or not planned.ok or \
                        np.max(np.abs(planned.segments[0].trajectory.positions[0] - end)) > START_TOLERANCE:
                    raise ValueError(f"{segments[k].trajectory.label} ends moving, and no planned motion goes on "
                                     f"from there")
                index, k, segments = index + 1, 0, list(planned.segments)
            if segments[k].gripper is not None:
                raise ValueError(f"{segments[k].trajectory.label}: a segment blended into sets the gripper")
            chain.append((index, k))
        return chain

    def _motion_now(self, action, planned):
        """``planned`` if the robot is where it starts, else the action's motion from where the robot is."""
        q = self.controller.as_q(self.robot.joint_state())
        if planned is not None and np.max(np.abs(planned.segments[0].trajectory.positions[0] - q)) <= START_TOLERANCE:
            return planned
        return self.controller.trajectory_for(action, q, surface=getattr(self._plan, "surface", None))

    def _next(self) -> Status:
        """Start the next segment, or the next action's first one (with the segments it blends into, as one
        trajectory); SUCCESS after the last."""
        from .control.motions import chained  # here, not at the top: the control package loads PlaCo

        self._segment += 1
        while self._segment >= len(self._segments):
            if self._segments:
                self._finish_step()
            self._segments, self._segment = [], 0
            if self._index >= len(self._steps):
                self.feedback_message = f"{len(self._done)} done, {len(self._skipped)} skipped"
                return Status.SUCCESS
            action, planned = self._steps[self._index]
            motion = self._motion_now(action, planned)
            if not motion.ok:
                self._skipped.append({"action": action.label, "reason": motion.reason})
                self._index += 1
                continue
            self._use(motion)
        segment = self._segments[self._segment]
        if segment.gripper is not None:
            self.robot.set_gripper(segment.arm or self.controller.pull_arm, segment.gripper == "closed")
            self.gripper_set(self._steps[self._index][0], segment)
        self._chain = self._chain_from_here()
        parts = [(self._steps[i][1].segments[k] if i != self._index else self._segments[k]) for i, k in self._chain]
        self._chain_ends = list(np.cumsum([p.duration for p in parts]))
        self._chain_pos = 0
        self.robot.execute(segment.trajectory if len(parts) == 1 else chained(parts))
        self._sent_at = self.clock.now()
        self._begin(segment)
        return Status.RUNNING

    def _begin(self, segment) -> None:
        """The robot is in ``segment`` (the current one) now: count its contact, tell the hooks, say so."""
        from .control.motions import starts_contact  # here, not at the top: the control package loads PlaCo

        if starts_contact(self._segments, self._segment):
            self._contacts += 1
        self.segment_started(segment)
        self.feedback_message = f"{self._steps[self._index][0].label}: {segment.label}"

    def terminate(self, new_status: Status) -> None:
        """Publish what was done and skipped (on any ending), then let the subclass make the rig safe."""
        if not hasattr(self, "_done"):
            return  # never initialised
        if new_status == Status.INVALID and self._ended:
            return  # an ended node being reset: it already published and made the rig safe
        self._ended = True
        self.write("done", list(self._done))
        self.write("skipped", list(self._skipped))
        self.write("contacts", int(self.read("contacts_before") or 0) + self._contacts)
        if new_status != Status.SUCCESS:
            self.make_safe()

    # hooks
    def make_safe(self) -> None:
        """Called on FAILURE or halt (INVALID): leave the rig safe. Must not raise."""

    def watch(self, segment) -> None:
        """Called on every tick while ``segment`` runs: the contact monitor (see the module doc)."""
        surface = getattr(self._plan, "surface", None)
        if surface is None or segment.sole != "clear" or self.controller.iron_on_rest:
            return
        gap, xy, tilt = self.controller.sole_clearance.gap(self.controller.as_q(self.robot.joint_state()), surface)
        if gap < 0.0:
            raise DeviceFault(self.robot.name, f"unplanned contact: during {segment.label} the sole's lowest corner "
                                               f"is {-1000 * gap:.0f} mm into the cloth's bound at ({xy[0]:.3f}, "
                                               f"{xy[1]:.3f}), tilted {tilt:.0f} deg")

    def gripper_set(self, action, segment) -> None:
        """Called when a segment's gripper command has been sent."""

    def segment_started(self, segment) -> None:
        pass

    def segment_done(self, segment) -> None:
        pass


_RESULT_PORTS = (
    Port("done", "out", list, doc="the actions done: {action, robot_time}"),
    Port("skipped", "out", list, doc="actions not done, with the reason"),
    Port("contacts_before", "in", int, 0, "planned contacts of the iron made before this node"),
    Port("contacts", "out", int, doc="contacts_before plus the planned contacts this node made"),
)


class ExecutePull(_ExecuteActions):
    """Pull the cloth edge for each planned pull (grasp, pull, release, retreat), the iron set down and taken back
    around pulls by the iron arm.

    - RUNNING while a step runs (feedback: which step, which segment);
    - SUCCESS when all are done (``done``, and ``skipped`` with reasons for steps the controller could
      not do after all);
    - FAILURE on a robot fault, an e-stop or an unplanned contact. On any halt or failure the motion is
      cancelled and the gripper holding cloth opened (never the hand holding the iron); a FAILURE fails
      the iteration: nothing is ironed over a bump that a failed pull left.
    """

    PORTS = (Port("plan", "in", object, doc="a PullPlan"),) + _RESULT_PORTS

    def gripper_set(self, action, segment) -> None:
        if isinstance(action, RestAction):
            self.controller.iron_on_rest = segment.gripper == "open"  # set down: open; taken back: closed

    def make_safe(self) -> None:
        steps = [self.robot.cancel]
        action = self._steps[self._index][0] if self._index < len(getattr(self, "_steps", [])) else None
        if isinstance(action, PullAction) and not robot_stopped(self.robot):  # an e-stopped robot gets nothing
            steps.append(lambda: self.robot.set_gripper(action.arm, False))
        for step in steps:
            try:
                step()
            except Exception as e:
                self.record_error(e, "terminate")


class ExecuteIron(_ExecuteActions):
    """Iron each planned action (approach, descend, press or slide, lift), watching the contact and the dwell.

    The dwell watchdog: while the sole is on the cloth (in a press or slide, or less than
    ``ON_CLOTH`` above it on its way down into or up out of one), the time it stays within
    ``dwell_radius`` of one spot is measured on the
    executive's clock; when it reaches ``dwell_limit`` less ``lift_margin`` (the time a lift takes
    to clear the cloth) the iron is lifted and the behaviour fails, so the rest never exceeds
    ``dwell_limit``.

    - RUNNING while an action runs (feedback: which wrinkle, which segment);
    - SUCCESS when all are done (``done``; ``skipped`` lists the actions the controller could not
      do after all, with the reason);
    - FAILURE on a robot fault, an e-stop or the watchdog. On any halt
      (INVALID) or failure the iron is lifted first (:func:`skills.safety.lift_iron`). An unplanned
      contact (the contact monitor, see the module doc) is such a fault.
    """

    PORTS = (
        Port("dwell_limit", "param", float, 6.0, "longest rest of the hot iron on one spot, s"),
        Port("dwell_radius", "param", float, 0.01, "m: moving less than this is resting"),
        Port("lift_margin", "param", float, 1.0, "s kept for the lift within the dwell limit"),
        Port("lift_height", "param", float, LIFT_MAX, "lift on halt or failure, m"),
        Port("plan", "in", object, doc="an IroningPlan"),
    ) + _RESULT_PORTS

    def _dwell_problem(self) -> str:
        limit, margin = self.param("dwell_limit"), self.param("lift_margin")
        if not (np.isfinite(limit) and np.isfinite(margin) and 0.0 < margin < limit <= MAX_PRESS_TIME):
            return (f"dwell_limit {limit} s and lift_margin {margin} s must satisfy "
                    f"0 < lift_margin < dwell_limit <= {MAX_PRESS_TIME:.0f} s")
        return ""

    @classmethod
    def tree_problems(cls, node, others) -> list[tuple[str, str]]:
        """A watchdog that cannot protect the cloth, found when the tree is built (``ironing validate``)."""
        why = node._dwell_problem()
        return [("dwell_limit", why)] if why else []

    def setup(self, **kwargs):
        super().setup(**kwargs)
        why = self._dwell_problem()
        if why:
            raise SetupError(f"{self.path}: {why}")

    def initialise(self) -> None:
        super().initialise()
        self._anchor = None
        self._anchor_time = 0.0
        self.last_lift: str | None = None

    def watch(self, segment) -> None:
        super().watch(segment)
        T = self.controller.soleplate_pose(self.robot.joint_state())
        on_cloth = segment.sole == "contact" or (
            segment.sole == "flat" and T[2, 3] - self.controller.motion.surface_z < ON_CLOTH)
        if not on_cloth:
            self._anchor = None
            return
        xy = T[:2, 3]
        now = self.clock.now()
        if self._anchor is None or np.hypot(*(xy - self._anchor)) > self.param("dwell_radius"):
            self._anchor, self._anchor_time = xy, now
        elif now - self._anchor_time >= self.param("dwell_limit") - self.param("lift_margin"):
            raise DeviceFault(self.robot.name, f"dwell watchdog: the iron rested {now - self._anchor_time:.1f} s on "
                                               f"one spot (limit {self.param('dwell_limit'):.1f} s)")

    def make_safe(self) -> None:
        self.last_lift = lift_iron(self.robot, self.controller, self.param("lift_height"))
        if self.last_lift.startswith("failed"):
            self.record_error(RuntimeError(f"iron not lifted: {self.last_lift}"), "terminate")
