"""Acting on an analysis: plan the pulls and the ironing, then run them one action at a time.

Every action is its own tick-visible step: the behaviour asks the
controller for the action's motion, sends its segments (approach, descend,
press or slide, lift ...) one after the other to the robot, and polls them
on later ticks. Its feedback message names the action and segment.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from py_trees.common import Status

from drivers.base import TrajectoryState
from drivers.errors import DeviceFault

from .base import SetupError, Skill
from .planning import BumpTarget, PlannerConfig, WrinkleTarget, plan_ironing, plan_pulls
from .planning.config import MAX_PRESS_TIME
from .ports import Port
from .resources import analysis_dict, controller_of, rig_of
from .safety import lift_iron


class PlanPulls(Skill):
    """Plan one pull of the cloth edge per bump above the pulling threshold.

    - SUCCESS with ``pull_plan`` (a :class:`skills.planning.PullPlan`; bumps it
      could not plan are in its ``rejected`` list with the reason);
    - FAILURE if the analysis cannot be planned from.
    """

    PORTS = (
        Port("max_pull", "param", float, 0.08, "longest pull, m"),
        Port("analysis", "in", object, doc="the analysis"),
        Port("pull_plan", "out", object, doc="the pulls in order"),
    )

    def setup(self, **kwargs):
        super().setup(**kwargs)
        self.rig = rig_of(self.drivers)
        self.controller = controller_of(self.drivers)

    def update(self) -> Status:
        data = analysis_dict(self.read("analysis"))
        config = PlannerConfig.for_rig(self.rig, max_pull=self.param("max_pull"),
                                       pull_min_height=float(data.get("pull_height", 0.005)))
        plan = plan_pulls(BumpTarget.from_analysis(data), None, config, self.rig, reach=self.controller.reach)
        self.write("pull_plan", plan)
        self.feedback_message = f"{len(plan.actions)} pulls, {len(plan.rejected)} dropped"
        return Status.SUCCESS


class PlanIroning(Skill):
    """Plan the ironing of every wrinkle at or above the ironing threshold.

    Static press or slide by length (70% of the iron), long wrinkles split at
    twice the iron's length, iron yaw on the wrinkle axis with the V-point
    leading, order chosen by ``order`` (``optimal`` or the paper's ``greedy``).

    - SUCCESS with ``iron_plan`` (a :class:`skills.planning.IroningPlan`; what
      could not be planned is in its ``rejected`` list with the reason);
    - FAILURE if the analysis cannot be planned from.
    """

    PORTS = (
        Port("order", "param", str, "optimal", "optimal | greedy"),
        Port("press_depth", "param", float, 0.010, "m into the foam (<= 15 mm)"),
        Port("press_time", "param", float, 1.0, "s held for a static press"),
        Port("slide_speed", "param", float, 0.10, "m/s along a slide"),
        Port("slide_overrun", "param", float, -1.0,
             "m a slide runs past each end of its wrinkle so the ends get a full pass; -1 = half the iron"),
        Port("analysis", "in", object, doc="the analysis"),
        Port("iron_plan", "out", object, doc="the ironing actions in order"),
    )

    def setup(self, **kwargs):
        super().setup(**kwargs)
        self.rig = rig_of(self.drivers)
        self.controller = controller_of(self.drivers)
        # validated here, so a bad value fails at setup with the node's name rather than mid-mission
        self.config = PlannerConfig.for_rig(self.rig, press_depth=self.param("press_depth"),
                                            press_time=self.param("press_time"),
                                            slide_speed=self.param("slide_speed"),
                                            slide_overrun=None if self.param("slide_overrun") < 0
                                            else self.param("slide_overrun"))

    def update(self) -> Status:
        data = analysis_dict(self.read("analysis"))
        config = replace(self.config, iron_threshold=float(data.get("threshold", self.config.iron_threshold)))
        wrinkles = [w for w in WrinkleTarget.from_analysis(data) if w.probability >= config.iron_threshold]
        start = self.controller.soleplate_pose(self.require("robot").joint_state())[:2, 3]
        plan = plan_ironing(wrinkles, config, self.rig, order=self.param("order"), reach=self.controller.reach,
                            start=tuple(start), avoid=BumpTarget.from_analysis(data))
        self.write("iron_plan", plan)
        self.feedback_message = f"{len(plan.actions)} actions, {len(plan.rejected)} dropped, travel {plan.travel:.2f} m"
        return Status.SUCCESS


def _time_by_kind(segments) -> dict[str, float]:
    """Robot time (s) of an action's segments by their label (approach, press, pull, ...), for the report."""
    out: dict[str, float] = {}
    for s in segments:
        out[s.label] = round(out.get(s.label, 0.0) + s.duration, 3)
    return out


class _ExecuteActions(Skill):
    """Runs a plan's actions through the controller, one segment at a time (see the module doc).

    Subclasses say where the plan is (``plan`` port) and what to do on a halt.
    """

    def setup(self, **kwargs):
        super().setup(**kwargs)
        self.robot = self.require("robot")
        self.controller = controller_of(self.drivers)

    def initialise(self) -> None:
        plan = self.read("plan")
        self._actions = list(plan.actions)
        self._index = 0
        self._segments: list = []
        self._segment = -1
        self._done: list[str] = []
        self._skipped: list[dict] = []
        self._resuming = False
        self._ended = False

    def pause(self) -> None:
        """Make the rig safe mid-action (as on a halt); the action starts again from its approach on resume."""
        if getattr(self, "_actions", None) is None or self.status != Status.RUNNING:
            return
        self.make_safe()
        self._segments, self._segment = [], -1
        self._resuming = True

    @property
    def _current(self):
        return self._segments[self._segment] if 0 <= self._segment < len(self._segments) else None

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
                self.watch(segment)
                return Status.RUNNING
            if status.state is not TrajectoryState.SUCCEEDED:
                raise DeviceFault(self.robot.name, f"{segment.trajectory.label}: {status.state.value} "
                                                   f"{status.message}".strip())
            self.segment_done(segment)
        return self._next()

    def _next(self) -> Status:
        """Start the next segment, or the next action's first one; SUCCESS after the last."""
        self._segment += 1
        while self._segment >= len(self._segments):
            if self._segments:
                self._done.append({"action": self._actions[self._index].label,
                                   "robot_time": round(self._segments[-1].end, 3),
                                   "segments": _time_by_kind(self._segments),
                                   **self._note})
                self._index += 1
            self._segments, self._segment = [], 0
            if self._index >= len(self._actions):
                self.feedback_message = f"{len(self._done)} done, {len(self._skipped)} skipped"
                return Status.SUCCESS
            action = self._actions[self._index]
            motion = self.controller.trajectory_for(action, self.robot.joint_state())
            if not motion.ok:
                self._skipped.append({"action": action.label, "reason": motion.reason})
                self._index += 1
                continue
            self._segments = list(motion.segments)
            self._note = {"note": motion.note} if getattr(motion, "note", "") else {}
        segment = self._segments[self._segment]
        if segment.gripper is not None:
            self.robot.set_gripper(self.controller.pull_arm, segment.gripper == "closed")
        self.robot.execute(segment.trajectory)
        self.segment_started(segment)
        self.feedback_message = f"{self._actions[self._index].label}: {segment.label}"
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        """Publish what was done and skipped (on any ending), then let the subclass make the rig safe."""
        if not hasattr(self, "_done"):
            return  # never initialised
        if new_status == Status.INVALID and self._ended:
            return  # an ended node being reset: it already published and made the rig safe
        self._ended = True
        self.write("done", list(self._done))
        self.write("skipped", list(self._skipped))
        if new_status != Status.SUCCESS:
            self.make_safe()

    # hooks
    def make_safe(self) -> None:
        """Called on FAILURE or halt (INVALID): leave the rig safe. Must not raise."""

    def watch(self, segment) -> None:
        """Called on every tick while ``segment`` runs."""

    def segment_started(self, segment) -> None:
        pass

    def segment_done(self, segment) -> None:
        pass


class ExecutePull(_ExecuteActions):
    """Pull the cloth edge for each planned pull with the free arm (grasp, pull, release, retreat).

    - RUNNING while a pull runs (feedback: which pull, which segment);
    - SUCCESS when all are done (``done``, and ``skipped`` with reasons for
      pulls the controller could not reach);
    - FAILURE on a robot fault or e-stop. On any halt or failure the motion is
      cancelled and the gripper opened.
    """

    PORTS = (
        Port("plan", "in", object, doc="a PullPlan"),
        Port("done", "out", list, doc="the pulls done: {action, robot_time}"),
        Port("skipped", "out", list, doc="pulls not done, with the reason"),
    )

    def make_safe(self) -> None:
        for step in (self.robot.cancel, lambda: self.robot.set_gripper(self.controller.pull_arm, False)):
            try:
                step()
            except Exception as e:
                self.record_error(e, "terminate")


class ExecuteIron(_ExecuteActions):
    """Iron each planned action (approach, descend, press or slide, lift), watching the dwell.

    The dwell watchdog: while the sole is on the cloth, the time it stays
    within ``dwell_radius`` of one spot is measured on the executive's clock;
    when it reaches ``dwell_limit`` less ``lift_margin`` (the time a lift
    takes to clear the cloth) the iron is lifted and the behaviour fails, so
    the rest never exceeds ``dwell_limit``.

    - RUNNING while an action runs (feedback: which wrinkle, which segment);
    - SUCCESS when all are done (``done``; ``skipped`` lists the actions the
      controller could not reach, with the residual);
    - FAILURE on a robot fault, an e-stop or the watchdog. On any halt
      (INVALID) or failure the iron is lifted first (:func:`skills.safety.lift_iron`).
    """

    PORTS = (
        Port("dwell_limit", "param", float, 6.0, "longest rest of the hot iron on one spot, s"),
        Port("dwell_radius", "param", float, 0.01, "m: moving less than this is resting"),
        Port("lift_margin", "param", float, 1.0, "s kept for the lift within the dwell limit"),
        Port("lift_height", "param", float, 0.05, "lift on halt or failure, m"),
        Port("plan", "in", object, doc="an IroningPlan"),
        Port("done", "out", list, doc="the actions done: {action, robot_time}"),
        Port("skipped", "out", list, doc="actions not done, with the reason"),
    )

    def setup(self, **kwargs):
        super().setup(**kwargs)
        limit, margin = self.param("dwell_limit"), self.param("lift_margin")
        if not (np.isfinite(limit) and np.isfinite(margin) and 0.0 < margin < limit <= MAX_PRESS_TIME):
            raise SetupError(f"{self.path}: dwell_limit {limit} s and lift_margin {margin} s must satisfy "
                             f"0 < lift_margin < dwell_limit <= {MAX_PRESS_TIME:.0f} s")

    def initialise(self) -> None:
        super().initialise()
        self._anchor = None
        self._anchor_time = 0.0
        self.last_lift: str | None = None

    def watch(self, segment) -> None:
        if not segment.contact:
            self._anchor = None
            return
        xy = self.controller.soleplate_pose(self.robot.joint_state())[:2, 3]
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
