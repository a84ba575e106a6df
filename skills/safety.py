"""Keeping the hot iron off the cloth: the lift used by every halt and failure, ``LiftIron`` and ``SafeStop``.

:func:`lift_iron` is what ``terminate`` calls in every skill that can put the
iron down: it cancels the running trajectory and sends the iron straight up
to ``lift_height`` above the cloth. It never raises; it returns what it did,
so a lift that cannot be sent (an e-stop, a lost link) is reported rather
than hidden. Under an e-stop nothing is sent at all: the robot stays where
the e-stop stopped it until the operator's reset (:meth:`drivers.base.Robot.reset`,
docs/mission.md), which nothing here ever calls.
"""

from __future__ import annotations

from py_trees.common import Status

from drivers.base import TrajectoryState

from .base import Skill
from .planning.surface import LIFT_MAX
from .ports import Port
from .resources import controller_of

CONTACT_MARGIN = 0.002  # m: a sole lower than this above the cloth counts as on it
ESTOP_HOLD = "e-stop: the robot is stopped, nothing is sent until the operator's reset"


def sole_height(controller, robot) -> float:
    """Height of the soleplate centre above the flat cloth (table frame), from the measured joints."""
    return float(controller.soleplate_pose(robot.joint_state())[2, 3]) - controller.motion.surface_z


def robot_stopped(robot) -> bool:
    """True if the robot says an e-stop stopped it (until the operator's reset); False if it cannot say."""
    try:
        return bool(robot.estopped())
    except Exception:
        return False


def lift_iron(robot, controller, lift_height: float = LIFT_MAX) -> str:
    """Cancel the current motion and raise the iron straight up to ``lift_height`` above the cloth.

    Returns ``"clear"`` (already high enough), ``"lifting"`` (a lift was sent),
    or ``"failed: <reason>"``. Never raises: it runs inside ``terminate``.
    A robot stopped by an e-stop gets no lift (``"failed: e-stop ..."``); one
    whose e-stop state cannot be read is still sent the lift, which it
    refuses if it is stopped.
    """
    problems = []
    try:
        robot.cancel()
    except Exception as e:  # keep going: the lift itself may still be possible
        problems.append(f"cancel failed: {e}")
    try:
        stopped = bool(robot.estopped())
    except Exception as e:
        stopped = False
        problems.append(f"e-stop state unreadable: {e}")
    if stopped:
        return "failed: " + "; ".join(problems + [ESTOP_HOLD])
    try:
        with controller.lock:  # a planning job still running (abandoned: skills.background) ends first
            q = controller.as_q(robot.joint_state())
            if float(controller.soleplate_pose(q)[2, 3]) - controller.motion.surface_z >= lift_height - 1e-3:
                return "clear"
            motion = controller.lift_off(q, lift_height)
        if not motion.ok:
            problems.append(motion.reason)
            return "failed: " + "; ".join(problems)
        robot.execute(motion.joined())
        return "lifting"
    except Exception as e:
        problems.append(f"{type(e).__name__}: {e}")
        return "failed: " + "; ".join(problems)


class LiftIron(Skill):
    """Raise the iron to ``lift_height`` above the cloth and wait until it is there.

    - SUCCESS when the sole is at least ``lift_height`` (less 1 mm) above the cloth;
    - RUNNING while the lift runs;
    - FAILURE if the lift cannot be sent or does not finish (e-stop, lost link, no IK).
    """

    PORTS = (Port("lift_height", "param", float, LIFT_MAX, "height above the cloth, m"),)

    def setup(self, **kwargs):
        super().setup(**kwargs)
        self.robot = self.require("robot")
        self.controller = controller_of(self.drivers)

    def initialise(self) -> None:
        self._sent = False

    def update(self) -> Status:
        if not self._sent:
            outcome = lift_iron(self.robot, self.controller, self.param("lift_height"))
            self.feedback_message = outcome
            if outcome == "clear":
                return Status.SUCCESS
            if outcome.startswith("failed"):
                return Status.FAILURE
            self._sent = True
            return Status.RUNNING
        status = self.robot.poll_trajectory()
        if status.state is TrajectoryState.RUNNING:
            return Status.RUNNING
        if status.state is TrajectoryState.SUCCEEDED:
            return Status.SUCCESS
        self.feedback_message = f"lift {status.state.value}: {status.message}"
        return Status.FAILURE


class SafeStop(Skill):
    """Bring the rig to a safe rest: motion cancelled, iron lifted, gripper open, lamps off.

    Meant for a tree's failure branch. Each device is handled even if another
    fails; the errors are reported in the feedback message. Under an e-stop
    the robot gets no command at all (the e-stop has cut the iron's heat): it
    fails at once, saying so; getting the iron off the cloth is then the
    operator's step (release, reset, lift: docs/mission.md), never this skill's.

    - RUNNING while the iron is being lifted;
    - SUCCESS when the iron is off the cloth (or there is no robot);
    - FAILURE if the iron could not be lifted (it stays where it is: the
      feedback message says why, e.g. an e-stop) or the lift took longer than ``timeout``.
    """

    PORTS = (
        Port("lift_height", "param", float, LIFT_MAX, "height above the cloth, m"),
        Port("timeout", "param", float, 5.0, "seconds the lift may take"),
    )

    def setup(self, **kwargs):
        super().setup(**kwargs)
        self.robot = getattr(self.drivers, "robot", None)
        self.lights = getattr(self.drivers, "lights", None)
        self.controller = controller_of(self.drivers) if self.robot is not None else None

    def initialise(self) -> None:
        self._problems: list[str] = []
        self._start = self.clock.now()
        self._outcome = None
        if self.lights is not None:
            try:
                self.lights.only(None)
            except Exception as e:
                self._problems.append(f"lamps: {e}")
        if self.robot is None:
            return
        self._outcome = lift_iron(self.robot, self.controller, self.param("lift_height"))
        if not self._outcome.startswith("failed"):
            try:
                self.robot.set_gripper(self.controller.pull_arm, False)
            except Exception as e:
                self._problems.append(f"gripper: {e}")

    def update(self) -> Status:
        if self.robot is None or self._outcome == "clear":
            return self._finish(Status.SUCCESS)
        if self._outcome.startswith("failed"):
            self._problems.append(f"iron: {self._outcome}")
            return self._finish(Status.FAILURE)
        try:
            status = self.robot.poll_trajectory()
        except Exception as e:
            self._problems.append(f"iron: {e}")
            return self._finish(Status.FAILURE)
        if status.state is TrajectoryState.RUNNING:
            if self.clock.now() - self._start > self.param("timeout"):
                self._problems.append("iron: lift did not finish in time")
                return self._finish(Status.FAILURE)
            return Status.RUNNING
        if status.state is TrajectoryState.SUCCEEDED:
            return self._finish(Status.SUCCESS)
        self._problems.append(f"iron: lift {status.state.value}: {status.message}")
        return self._finish(Status.FAILURE)

    def _finish(self, status: Status) -> Status:
        self.feedback_message = "; ".join(self._problems) or "safe"
        return status
