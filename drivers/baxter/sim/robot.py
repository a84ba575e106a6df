"""An emulated Baxter on the ROS side of a rosbridge server: the robot's state machine, arms and grippers.

As the Baxter SDK (RethinkRobotics/baxter_interface) sees the real robot:

- **Assembly state** (``/robot/state``, AssemblyState, at 10 Hz and on every
  change; like every state topic here, a new subscriber gets the latest at
  once, as from a robot that publishes all the time): ``enabled`` follows
  ``/robot/set_super_enable`` unless the robot is stopped. An e-stop
  press (:meth:`press_estop`, or the simulated world's
  ``robot/estop``) stops it: ``stopped``, button PRESSED, source USER, not
  enabled. Releasing the button leaves it stopped with the button RELEASED
  (AssemblyState's comment: "was pressed, is now known to be released, but
  robot is still stopped") until ``/robot/set_super_reset``, which clears the
  stop (not enabled, button UNPRESSED, source NONE); a reset while the button
  is pressed does nothing. ``/robot/set_super_stop`` stops it as an unknown
  source would.
- **Arms**: JointCommand on ``/robot/limb/<side>/joint_command`` while
  enabled; RAW_POSITION_MODE goes to the set-point at the joints' URDF
  velocity limits, POSITION_MODE at those limits times the speed ratio
  (``set_speed_ratio``, 0.3 until set). Commands while disabled or stopped
  are ignored, as are joints of the other arm. Joint states go out at 100 Hz
  of the clock (``/robot/joint_states``, stamped with the clock).
- **Grippers** (electric, ``/robot/end_effector/<side>_gripper/...``): state
  at 10 Hz and on change, with their hardware ``id``; calibrated at start
  only those in ``calibrated`` (the iron hand's: calibrating opens a gripper
  fully, so it was done before the iron was fitted); a command for another
  id is ignored. ``calibrate`` takes ``calibration_time`` (not ready
  meanwhile), ``go`` with ``{"position": p}`` needs a calibration (else the
  command is ignored and the state reports ``missed``: the SDK's
  command_position refuses it on its side), ``configure``, ``reset`` and
  ``stop`` are accepted. Closing (position < 50) closes the world's gripper.
- **World**: with a simulated world the arms are the world's
  (``world.arms``: a command becomes a short segment the world integrates
  with its physics), the grippers its grippers, the e-stop its
  ``robot/estop`` fault.

``/rosapi/get_time`` answers with the clock's time (rosapi runs beside every
rosbridge server).

Everything steps on the clock (SimClock listener, or a thread every 10 ms
under a wall clock); command callbacks come from the server's thread and
take effect at the clock's time they arrive.
"""

from __future__ import annotations

import json
import threading

import numpy as np

from .. import topics as T
from ..topics import JOINT_NAMES, SIDES

JOINT_STATE_PERIOD, STATE_PERIOD = 0.01, 0.1


class EmulatedBaxter:
    def __init__(self, server, clock, world=None, *, start: dict | None = None,
                 gripper_ids: dict | None = None, calibration_time: float = 0.5,
                 calibrated: tuple[str, ...] = ("right",)) -> None:
        from ..rosbridge import baxter_arm_limits

        self.server = server
        self.clock = clock
        self.world = world
        self.limits = baxter_arm_limits()
        self.lock = threading.RLock()
        self.enabled = self.stopped = self.error = False
        self.estop_button, self.estop_source = T.ESTOP_BUTTON_UNPRESSED, T.ESTOP_SOURCE_NONE
        self.speed_ratio = {side: T.DEFAULT_SPEED_RATIO for side in SIDES}
        self.command_timeout = {side: T.DEFAULT_COMMAND_TIMEOUT for side in SIDES}
        self.commands: list[dict] = []  # every joint command taken, for tests
        # fault injection for tests: an arm that cannot move (blocked), joint states not published or partial,
        # a robot that ignores the enable
        self.blocked = False
        self.publish_joint_states = True
        self.published_joints: tuple[str, ...] = JOINT_NAMES
        self.answer_enable = True
        self.calibration_time = calibration_time
        ids = gripper_ids or {"left": 65664, "right": 65665}
        closed = dict(getattr(getattr(world, "arms", None), "grippers", None) or {})
        self.grippers = {side: {"id": ids[side], "enabled": T.STATE_TRUE,
                                "calibrated": T.STATE_TRUE if side in calibrated else T.STATE_FALSE,
                                "ready": T.STATE_TRUE, "moving": T.STATE_FALSE,
                                "gripping": T.STATE_TRUE if closed.get(side) else T.STATE_FALSE,
                                "missed": T.STATE_FALSE, "error": T.STATE_FALSE, "reverse": T.STATE_FALSE,
                                "position": T.POSITION_CLOSED if closed.get(side) else T.POSITION_OPEN, "force": 0.0,
                                "state": "{}", "command": "", "command_sender": "", "command_sequence": 0}
                         for side in SIDES}
        self._calibrating: dict[str, float] = {}
        self._q = np.array([(start or {}).get(n, 0.0) for n in JOINT_NAMES], float)
        self._target = self._q.copy()
        self._commanded = self._q.copy()  # the latest set-point of every joint
        self._holding_command = False  # False: no set-point since the last hold (the arms stay where they are)
        self._speed = np.asarray(self.limits.velocity, float).copy()
        self._t = clock.now()
        self._next_joints = self._next_state = self._t
        self._world_estop = False
        self._seq = 0
        self._unsubscribe = None
        self._stop_thread = threading.Event()
        self._thread = None
        self._wire()
        self._publish_state()  # the robot publishes all the time: a subscriber gets its latest state at once
        self._publish_joints(self._t)
        for side in SIDES:
            self._publish_gripper(side)
        if getattr(clock, "simulated", False) and hasattr(clock, "subscribe"):
            self._unsubscribe = clock.subscribe(self.tick)
        else:
            self._thread = threading.Thread(target=self._run, name="emulated-baxter", daemon=True)
            self._thread.start()

    def _wire(self) -> None:
        s = self.server
        s.ros_subscribe(*T.ENABLE, self._on_enable)
        s.ros_subscribe(*T.RESET, self._on_reset)
        s.ros_subscribe(*T.STOP, lambda msg: self._stop(T.ESTOP_BUTTON_UNKNOWN, T.ESTOP_SOURCE_UNKNOWN))
        s.ros_advertise(*T.STATE)
        s.ros_advertise(*T.JOINT_STATES)
        s.ros_service(*T.GET_TIME, lambda args: {"time": self._stamp(self.clock.now())})
        for side in SIDES:
            s.ros_subscribe(T.joint_command(side), T.JOINT_COMMAND_TYPE, lambda m, side=side: self._on_command(side, m))
            s.ros_subscribe(T.speed_ratio(side), T.FLOAT64, lambda m, side=side: self._on_speed(side, m))
            s.ros_subscribe(T.command_timeout(side), T.FLOAT64,
                            lambda m, side=side: self.command_timeout.__setitem__(side, float(m["data"])))
            s.ros_subscribe(T.gripper(side, "command"), T.END_EFFECTOR_COMMAND,
                            lambda m, side=side: self._on_gripper(side, m))
            s.ros_advertise(T.gripper(side, "state"), T.END_EFFECTOR_STATE)
            s.ros_publish(T.gripper(side, "properties"), {
                "id": self.grippers[side]["id"], "ui_type": T.ELECTRIC_GRIPPER,
                "manufacturer": "Rethink Research Robot",
                "product": "Electric Gripper", "has_calibration": True, "controls_grip": True, "senses_grip": True,
                "controls_position": True, "senses_position": True}, latch=True)
            s.ros_advertise(T.gripper(side, "properties"), T.END_EFFECTOR_PROPERTIES)

    # ------------------------------------------------------------ e-stop
    def press_estop(self) -> None:
        self._stop(T.ESTOP_BUTTON_PRESSED, T.ESTOP_SOURCE_USER)

    def release_estop(self) -> None:
        with self.lock:
            if self.estop_button == T.ESTOP_BUTTON_PRESSED:
                self.estop_button = T.ESTOP_BUTTON_RELEASED
        self._publish_state()

    def _stop(self, button: int, source: int) -> None:
        with self.lock:
            self.stopped, self.enabled = True, False
            self.estop_button, self.estop_source = button, source
            self._hold()
        self._publish_state()

    # ------------------------------------------------------------ ROS callbacks (server thread)
    def _on_enable(self, msg: dict) -> None:
        with self.lock:
            if not self.stopped and self.answer_enable:
                self.enabled = bool(msg["data"])
                if self.world is not None:
                    self.world.arms.enabled = self.enabled
                if not self.enabled:
                    self._hold()
        self._publish_state()

    def _on_reset(self, msg: dict) -> None:
        with self.lock:
            if self.estop_button == T.ESTOP_BUTTON_PRESSED:
                return
            self.stopped = self.enabled = self.error = False
            self.estop_button, self.estop_source = T.ESTOP_BUTTON_UNPRESSED, T.ESTOP_SOURCE_NONE
            reset = getattr(self.world, "reset_robot", None)  # the world's own reset (its heater), if it has one
            if callable(reset):
                reset()
        self._publish_state()

    def _on_speed(self, side: str, msg: dict) -> None:
        with self.lock:
            self.speed_ratio[side] = min(max(float(msg["data"]), 0.0), 1.0)

    def _on_command(self, side: str, msg: dict) -> None:
        with self.lock:
            if not self.enabled or self.stopped or msg["mode"] not in (T.POSITION_MODE, T.RAW_POSITION_MODE):
                return
            ratio = 1.0 if msg["mode"] == T.RAW_POSITION_MODE else self.speed_ratio[side]
            if not self._holding_command:  # the set-points of both arms: a command for one keeps the other's
                self._commanded = self._current().copy()
                self._holding_command = True
            for name, value in zip(msg["names"], msg["command"]):
                if name in JOINT_NAMES and name.startswith(side + "_"):
                    j = JOINT_NAMES.index(name)
                    self._commanded[j] = min(max(float(value), self.limits.lower[j]), self.limits.upper[j])
            self.commands.append({"t": self.clock.now(), "side": side, "mode": msg["mode"]})
            if self.blocked:
                return
            self._go(self._commanded.copy(), np.asarray(self.limits.velocity, float) * max(ratio, 1e-6))

    def _on_gripper(self, side: str, msg: dict) -> None:
        with self.lock:
            g = self.grippers[side]
            if int(msg["id"]) != g["id"]:
                return  # a command for another end effector
            g.update(command=msg["command"], command_sender=msg["sender"], command_sequence=msg["sequence"],
                     missed=T.STATE_FALSE)
            command = msg["command"]
            if command == T.CMD_CALIBRATE:
                g.update(ready=T.STATE_FALSE, calibrated=T.STATE_FALSE)
                self._calibrating[side] = self.clock.now() + self.calibration_time
            elif command == T.CMD_GO:
                if g["calibrated"] != T.STATE_TRUE:
                    g["missed"] = T.STATE_TRUE
                else:
                    position = float(json.loads(msg["args"] or "{}").get("position", T.POSITION_OPEN))
                    g["position"] = min(max(position, T.POSITION_CLOSED), T.POSITION_OPEN)
                    closed = g["position"] < 50.0
                    g["gripping"] = T.STATE_TRUE if closed else T.STATE_FALSE
                    if self.world is not None:
                        self.world.set_gripper(side, closed)
            elif command == T.CMD_RESET:
                g.update(error=T.STATE_FALSE, ready=T.STATE_TRUE)
        self._publish_gripper(side)

    # ------------------------------------------------------------ arms
    def _current(self) -> np.ndarray:
        if self.world is not None:
            return np.asarray(self.world.arms.q, float)
        return self._q

    def _go(self, target: np.ndarray, speed: np.ndarray) -> None:
        if self.world is None:
            self._target, self._speed = target, speed
            return
        from ...base import TrajectoryState

        arms = self.world.arms
        with self.world._lock:
            now = self.clock.now()
            q = np.asarray(arms.q, float).copy()
            duration = float(np.max(np.abs(target - q) / speed))
            if duration <= 1e-9:
                arms.halt(now, TrajectoryState.SUCCEEDED, "emulated baxter")
                return
            arms.start(np.array([0.0, duration]), np.vstack([q, target]), now, "emulated baxter")

    def _hold(self) -> None:
        self._holding_command = False
        if self.world is None:
            self._target = self._q.copy()
            return
        from ...base import TrajectoryState

        with self.world._lock:
            self.world.arms.halt(self.clock.now(), TrajectoryState.CANCELLED, "emulated baxter: hold")

    # ------------------------------------------------------------ time
    def tick(self, now: float) -> None:
        with self.lock:
            dt, self._t = max(0.0, now - self._t), now
            if self.world is None and dt > 0:
                step = np.clip(self._target - self._q, -self._speed * dt, self._speed * dt)
                self._q = self._q + step
            if self.world is not None and bool(self.world.estop) != self._world_estop:
                self._world_estop = bool(self.world.estop)
                if self._world_estop:
                    self.press_estop()
                else:
                    self.release_estop()
            for side, done in list(self._calibrating.items()):
                if now + 1e-9 >= done:
                    del self._calibrating[side]
                    self.grippers[side].update(calibrated=T.STATE_TRUE, ready=T.STATE_TRUE)
                    self._publish_gripper(side)
            joints_due, state_due = now + 1e-9 >= self._next_joints, now + 1e-9 >= self._next_state
            if joints_due:
                self._next_joints = max(self._next_joints + JOINT_STATE_PERIOD, now)
            if state_due:
                self._next_state = max(self._next_state + STATE_PERIOD, now)
        if joints_due:
            self._publish_joints(now)
        if state_due:
            self._publish_state()
            for side in SIDES:
                self._publish_gripper(side)

    def _run(self) -> None:
        while not self._stop_thread.wait(JOINT_STATE_PERIOD):
            self.tick(self.clock.now())

    def _stamp(self, t: float) -> dict:
        return {"secs": int(t), "nsecs": int(round((t - int(t)) * 1e9)) % 1_000_000_000}

    def _publish_joints(self, now: float) -> None:
        with self.lock:
            if not self.publish_joint_states:
                return
            q = self._current().copy()
            self._seq += 1
            seq = self._seq
            names = [n for n in JOINT_NAMES if n in self.published_joints]
        positions = [float(q[JOINT_NAMES.index(n)]) for n in names]
        self.server.ros_publish(T.JOINT_STATES[0], {
            "header": {"seq": seq, "stamp": self._stamp(now), "frame_id": ""}, "name": names,
            "position": positions, "velocity": [0.0] * len(names), "effort": [0.0] * len(names)}, latch=True)

    def _publish_state(self) -> None:
        with self.lock:
            msg = {"ready": self.enabled and not self.stopped, "enabled": self.enabled, "stopped": self.stopped,
                   "error": self.error, "estop_button": self.estop_button, "estop_source": self.estop_source}
        self.server.ros_publish(T.STATE[0], msg, latch=True)

    def _publish_gripper(self, side: str) -> None:
        with self.lock:
            msg = dict(self.grippers[side], timestamp=self._stamp(self.clock.now()))
        self.server.ros_publish(T.gripper(side, "state"), msg, latch=True)

    def close(self) -> None:
        if self._unsubscribe is not None:
            self._unsubscribe()
            self._unsubscribe = None
        self._stop_thread.set()
        if self._thread is not None:
            self._thread.join(1.0)
