"""Baxter through rosbridge's WebSocket protocol v2 with ``roslibpy`` (driver type ``baxter_rosbridge``).

What goes over the wire (Baxter SDK topics):

- enable / disable: ``std_msgs/Bool`` on ``/robot/set_super_enable``; the
  robot's answer is ``/robot/state`` (``baxter_core_msgs/AssemblyState``:
  ``enabled``, ``stopped``, ``estop_button``), which also gives the e-stop
  state (engaged while ``stopped`` or ``estop_button`` is pressed, 1);
- joint states: ``/robot/joint_states`` (``sensor_msgs/JointState``);
- trajectories: ``baxter_core_msgs/JointCommand`` in position mode
  (``mode: 1``) on ``/robot/limb/<side>/joint_command``, one message per
  arm per period at ``rate`` Hz, the set-point linearly interpolated in the
  trajectory at the clock's now; the last point is sent once more at the end;
- grippers: ``baxter_core_msgs/EndEffectorCommand`` (``grip`` / ``release``)
  on ``/robot/end_effector/<side>_gripper/command``.

Streaming follows the driver's clock: under a SimClock one period's command
is sent whenever simulated time crosses it (``clock.subscribe``), so a
simulated mission streams deterministically; under a wall clock a thread
sends them in real time.

Checks before a trajectory is sent (CommandRefused, nothing sent): known
joint names, positions inside the URDF joint limits, velocities between
points within the velocity limits, and a first point within
``max_start_jump`` rad of the measured joint state.

Failures: a lost connection stops streaming and the next
``poll_trajectory`` raises DeviceTimeout (the iron skill then treats the iron
as not lifted) and puts the device in ERROR (``recover()`` then
``bring_up()`` reconnect); an engaged e-stop stops streaming and raises
DeviceFault (the device stays ACTIVE: ``enable()`` once it is released).
Without a rosbridge server, ``configure`` fails with DeviceUnavailable within
``connect_timeout`` (< 5 s).
"""

from __future__ import annotations

import threading
import time
import xml.etree.ElementTree as ET
from functools import lru_cache

import numpy as np

from ..base import JointLimits, JointState, JointTrajectory, Robot, TrajectoryState, TrajectoryStatus
from ..errors import CommandRefused, DeviceFault, DeviceTimeout, DeviceUnavailable

SIDES = ("left", "right")
ARM_JOINTS = ("s0", "s1", "e0", "e1", "w0", "w1", "w2")
JOINT_NAMES = tuple(f"{side}_{j}" for side in SIDES for j in ARM_JOINTS)
POSITION_MODE = 1
GRIPPER_ID = 65538  # Baxter's electric gripper hardware id

ENABLE_TOPIC = ("/robot/set_super_enable", "std_msgs/Bool")
STATE_TOPIC = ("/robot/state", "baxter_core_msgs/AssemblyState")
JOINT_STATES_TOPIC = ("/robot/joint_states", "sensor_msgs/JointState")
COMMAND_TYPE = "baxter_core_msgs/JointCommand"
GRIPPER_TYPE = "baxter_core_msgs/EndEffectorCommand"


def command_topic(side: str) -> str:
    return f"/robot/limb/{side}/joint_command"


def gripper_topic(side: str) -> str:
    return f"/robot/end_effector/{side}_gripper/command"


@lru_cache(maxsize=1)
def baxter_arm_limits() -> JointLimits:
    """Position and velocity limits of the 14 arm joints, read from the Baxter URDF."""
    from ..robot_model import baxter_urdf_text

    root = ET.fromstring(baxter_urdf_text())
    found = {}
    for joint in root.iter("joint"):
        limit = joint.find("limit")
        if joint.get("name") in JOINT_NAMES and limit is not None:
            found[joint.get("name")] = (float(limit.get("lower")), float(limit.get("upper")),
                                        float(limit.get("velocity")))
    missing = [n for n in JOINT_NAMES if n not in found]
    if missing:
        raise DeviceUnavailable("robot", f"Baxter URDF has no limits for {', '.join(missing)}")
    lo, hi, vel = (np.array([found[n][i] for n in JOINT_NAMES]) for i in range(3))
    return JointLimits(JOINT_NAMES, lo, hi, vel)


class BaxterRosbridge(Robot):
    PARAMS = {
        "type": "object",
        "additionalProperties": False,
        "required": ["host"],
        "properties": {
            "host": {"type": "string", "minLength": 1},
            "port": {"type": "integer", "minimum": 1, "maximum": 65535},
            "rate": {"type": "number", "minimum": 5, "maximum": 1000},
            "connect_timeout": {"type": "number", "exclusiveMinimum": 0, "maximum": 4.5},
            "enable_timeout": {"type": "number", "exclusiveMinimum": 0, "maximum": 5},
            "max_start_jump": {"type": "number", "exclusiveMinimum": 0},
            "transport": {"enum": ["twisted", "asyncio"]},
        },
    }

    def __init__(self, name: str, host: str, context, *, port: int = 9090, rate: float = 100.0,
                 connect_timeout: float = 3.0, enable_timeout: float = 2.0, max_start_jump: float = 0.05,
                 transport: str | None = None) -> None:
        super().__init__(name, context.clock)
        self.host, self.port = host, port
        self.endpoint = f"rosbridge ws://{host}:{port}"
        self.period = 1.0 / rate
        self.connect_timeout = connect_timeout
        self.enable_timeout = enable_timeout
        self.max_start_jump = max_start_jump
        self.transport = transport
        self.ros = None
        self._topics: dict[str, object] = {}
        self._lock = threading.RLock()
        self._link_lost = False
        self._assembly: dict | None = None
        self._assembly_event = threading.Event()
        self._joints: dict | None = None
        self._joints_stamp: float | None = None
        # the running (or last) trajectory
        self._trajectory: JointTrajectory | None = None
        self._t0 = 0.0
        self._next_send = 0.0
        self._status = TrajectoryStatus(TrajectoryState.IDLE)
        self._failure: Exception | None = None
        self._unsubscribe_clock = None
        self._stream_thread = None
        self._stop_stream = threading.Event()

    @classmethod
    def from_params(cls, name: str, params: dict, context) -> "BaxterRosbridge":
        p = dict(params)
        return cls(name, p.pop("host"), context, **p)

    # -- lifecycle -----------------------------------------------------
    def on_configure(self) -> None:
        import roslibpy

        self._link_lost = False
        with self._lock:  # nothing from an earlier connection counts
            self._assembly, self._joints, self._joints_stamp = None, None, None
        try:
            self.ros = roslibpy.Ros(self.host, self.port, transport=self.transport)
            self.ros.run(timeout=self.connect_timeout)
        except Exception as e:  # roslibpy raises its own timeout, twisted/OS errors pass through
            ros, self.ros = self.ros, None
            self._close(ros)
            raise DeviceUnavailable(self.name, f"no {self.endpoint} within {self.connect_timeout:.1f} s "
                                               f"({type(e).__name__}): is rosbridge_server running on the "
                                               "robot's network?") from None
        self.ros.on("close", self._on_close)
        self._topics = {
            "enable": roslibpy.Topic(self.ros, *ENABLE_TOPIC),
            "left": roslibpy.Topic(self.ros, command_topic("left"), COMMAND_TYPE),
            "right": roslibpy.Topic(self.ros, command_topic("right"), COMMAND_TYPE),
            "left_gripper": roslibpy.Topic(self.ros, gripper_topic("left"), GRIPPER_TYPE),
            "right_gripper": roslibpy.Topic(self.ros, gripper_topic("right"), GRIPPER_TYPE),
        }
        for topic in self._topics.values():
            topic.advertise()
        self._state_topic = roslibpy.Topic(self.ros, *STATE_TOPIC)
        self._state_topic.subscribe(self._on_assembly)
        self._joint_topic = roslibpy.Topic(self.ros, *JOINT_STATES_TOPIC)
        self._joint_topic.subscribe(self._on_joint_states)

    def on_activate(self) -> None:
        self.enable()
        if hasattr(self.clock, "subscribe") and getattr(self.clock, "simulated", False):
            self._unsubscribe_clock = self.clock.subscribe(self._on_clock)
        else:
            self._stop_stream.clear()
            self._stream_thread = threading.Thread(target=self._run_stream, name=f"{self.name}-stream", daemon=True)
            self._stream_thread.start()

    def on_deactivate(self) -> None:
        """Stop streaming and hold the arms where they are; the robot stays enabled.

        Disabling Baxter unpowers its arms, which then sag: an arm holding the
        iron would come down onto the cloth. Disabling is left to an explicit
        :meth:`disable`, once the arms are somewhere safe.
        """
        if not self._link_lost:
            try:
                self.cancel()
            except DeviceTimeout:
                pass  # the link went down meanwhile: nothing can be sent
        self._end_trajectory(TrajectoryState.CANCELLED, "deactivated")
        self._stop_streaming_clock()

    def on_shutdown(self) -> None:
        self._stop_streaming_clock()
        ros, self.ros = self.ros, None
        self._close(ros)

    def on_error(self) -> bool:
        self.on_shutdown()
        return True

    def _stop_streaming_clock(self) -> None:
        if self._unsubscribe_clock is not None:
            self._unsubscribe_clock()
            self._unsubscribe_clock = None
        if self._stream_thread is not None:
            self._stop_stream.set()
            self._stream_thread.join(1.0)
            self._stream_thread = None

    @staticmethod
    def _close(ros) -> None:
        if ros is None:
            return
        stop_trying = getattr(ros.factory, "stopTrying", None)  # no reconnect attempts after we leave
        try:
            if stop_trying is not None:
                stop_trying()
            ros.close(timeout=1.0)
        except Exception:  # already gone: nothing left to close
            pass

    # -- incoming (transport thread) -----------------------------------
    def _on_close(self, *_args) -> None:
        with self._lock:
            self._link_lost = True
            if self._status.state is TrajectoryState.RUNNING:
                self._failure = DeviceTimeout(self.name, f"{self.endpoint} connection lost during trajectory "
                                                         f"{self._label()}: streaming stopped")

    def _on_assembly(self, msg: dict) -> None:
        with self._lock:
            self._assembly = msg
        self._assembly_event.set()

    def _on_joint_states(self, msg: dict) -> None:
        names, positions = msg.get("name", []), msg.get("position", [])
        velocities = msg.get("velocity") or [0.0] * len(names)
        with self._lock:
            joints = dict(self._joints or {})
            for n, p, v in zip(names, positions, velocities):
                joints[n] = (float(p), float(v))
            self._joints = joints
            self._joints_stamp = self.clock.now()

    # -- outgoing ------------------------------------------------------
    def _publish(self, key: str, msg: dict) -> None:
        import roslibpy

        if self._link_lost or self.ros is None or not self.ros.is_connected:
            raise self.enter_error(DeviceTimeout(self.name, f"{self.endpoint} is not connected"))
        self._topics[key].publish(roslibpy.Message(msg))

    # -- Robot interface -----------------------------------------------
    @property
    def joint_names(self) -> tuple[str, ...]:
        return JOINT_NAMES

    def joint_limits(self) -> JointLimits:
        return baxter_arm_limits()

    def joint_state(self) -> JointState:
        self.require_active("joint state")
        with self._lock:
            joints, stamp = self._joints, self._joints_stamp
        if joints is None:
            raise DeviceTimeout(self.name, "no /robot/joint_states received yet")
        missing = [n for n in JOINT_NAMES if n not in joints]
        if missing:
            raise DeviceFault(self.name, f"/robot/joint_states lacks {', '.join(missing)}")
        return JointState(JOINT_NAMES, np.array([joints[n][0] for n in JOINT_NAMES]),
                          np.array([joints[n][1] for n in JOINT_NAMES]), stamp)

    def enable(self) -> None:
        """Publish enable and wait (real time, ``enable_timeout``) for /robot/state to say enabled."""
        if self.estopped():
            raise DeviceFault(self.name, "cannot enable: e-stop engaged")
        self._assembly_event.clear()
        self._publish("enable", {"data": True})
        deadline = time.monotonic() + self.enable_timeout
        while True:
            with self._lock:
                enabled = bool(self._assembly and self._assembly.get("enabled"))
            if enabled:
                return
            left = deadline - time.monotonic()
            if left <= 0:
                raise DeviceTimeout(self.name, f"/robot/state did not report enabled within "
                                               f"{self.enable_timeout:.1f} s")
            self._assembly_event.wait(min(left, 0.05))
            self._assembly_event.clear()

    def disable(self) -> None:
        self.cancel()
        self._publish("enable", {"data": False})

    def estopped(self) -> bool:
        with self._lock:
            a = self._assembly
        return bool(a and (a.get("stopped") or a.get("estop_button") == 1))

    def set_gripper(self, side: str, closed: bool) -> None:
        self.require_active("gripper")
        if side not in SIDES:
            raise CommandRefused(self.name, f"no {side!r} gripper; sides are left and right")
        self._publish(f"{side}_gripper", {"id": GRIPPER_ID, "command": "grip" if closed else "release",
                                          "args": "", "sender": "ironing", "sequence": 0})

    def execute(self, trajectory: JointTrajectory) -> None:
        """Check the trajectory (see the module docstring), then start streaming it."""
        self.require_active("execute")
        with self._lock:
            if self._status.state is TrajectoryState.RUNNING:
                raise CommandRefused(self.name, f"trajectory {self._label()} is still running")
        self._check(trajectory)
        if self.estopped():
            raise DeviceFault(self.name, "e-stop engaged")
        with self._lock:
            self._trajectory = trajectory
            self._failure = None
            self._t0 = self.clock.now()
            self._next_send = self._t0
            self._status = TrajectoryStatus(TrajectoryState.RUNNING, 0.0, trajectory.duration, trajectory.label)
        self._stream(self._t0)

    def _check(self, tr: JointTrajectory) -> None:
        limits = self.joint_limits()
        unknown = [n for n in tr.names if n not in JOINT_NAMES]
        if unknown:
            raise CommandRefused(self.name, f"unknown joints {', '.join(unknown)}")
        times, q = np.asarray(tr.times, float), np.asarray(tr.positions, float)
        if q.ndim != 2 or q.shape != (len(times), len(tr.names)) or len(times) == 0:
            raise CommandRefused(self.name, f"trajectory shape {q.shape} does not match {len(times)} times x "
                                            f"{len(tr.names)} joints")
        if np.any(np.diff(times) <= 0):
            raise CommandRefused(self.name, "trajectory times must increase")
        idx = [JOINT_NAMES.index(n) for n in tr.names]
        lo, hi, vmax = limits.lower[idx], limits.upper[idx], limits.velocity[idx]
        bad = np.argwhere((q < lo - 1e-9) | (q > hi + 1e-9))
        if len(bad):
            k, j = bad[0]
            raise CommandRefused(self.name, f"{tr.names[j]} = {q[k, j]:.3f} rad at t = {times[k]:.2f} s is outside "
                                            f"its limits [{lo[j]:.3f}, {hi[j]:.3f}]")
        if len(times) > 1:
            v = np.abs(np.diff(q, axis=0)) / np.diff(times)[:, None]
            bad = np.argwhere(v > vmax * (1 + 1e-6))
            if len(bad):
                k, j = bad[0]
                raise CommandRefused(self.name, f"{tr.names[j]} needs {v[k, j]:.2f} rad/s at t = {times[k]:.2f} s, "
                                                f"over its limit {vmax[j]:.2f} rad/s")
        with self._lock:
            joints = self._joints
        if joints is not None:
            jump = max(abs(q[0, j] - joints[n][0]) for j, n in enumerate(tr.names) if n in joints)
            if jump > self.max_start_jump:
                raise CommandRefused(self.name, f"trajectory starts {jump:.3f} rad away from the measured joint "
                                                f"state (limit {self.max_start_jump:.3f} rad)")

    def _label(self) -> str:
        tr = self._trajectory
        return repr(tr.label) if tr is not None and tr.label else "(unlabelled)"

    def _setpoint(self, t: float) -> np.ndarray:
        tr = self._trajectory
        times, q = np.asarray(tr.times, float), np.asarray(tr.positions, float)
        return np.array([np.interp(t, times, q[:, j]) for j in range(q.shape[1])])

    def _send(self, positions: np.ndarray) -> None:
        tr = self._trajectory
        for side in SIDES:
            cols = [j for j, n in enumerate(tr.names) if n.startswith(side + "_")]
            if cols:
                self._publish(side, {"mode": POSITION_MODE, "command": [float(positions[j]) for j in cols],
                                     "names": [tr.names[j] for j in cols]})

    def _stream(self, now: float) -> None:
        """Send the command due at ``now`` (at most one per period); finish the trajectory at its end."""
        with self._lock:
            if self._status.state is not TrajectoryState.RUNNING or self._failure is not None:
                return
            if self.estopped():
                self._failure = DeviceFault(self.name, f"e-stop engaged during trajectory {self._label()}")
                return
            tr = self._trajectory
            t = now - self._t0
            done = t >= tr.duration - 1e-9
            if not done and now + 1e-9 < self._next_send:
                return
            try:
                self._send(self._setpoint(min(t, tr.duration)))
            except DeviceTimeout as e:
                self._failure = DeviceTimeout(self.name, f"{e.message} during trajectory {self._label()}: "
                                                         "streaming stopped")
                return
            except Exception as e:  # the socket went away mid-send: same outcome, never a dead thread
                self._failure = DeviceTimeout(self.name, f"{type(e).__name__}: {e} during trajectory "
                                                         f"{self._label()}: streaming stopped")
                return
            self._next_send += self.period
            if self._next_send <= now:  # fell behind (a long clock step): no burst of stale commands
                self._next_send = now + self.period
            if done:
                self._status = TrajectoryStatus(TrajectoryState.SUCCEEDED, tr.duration, tr.duration, tr.label)

    def _on_clock(self, now: float) -> None:
        self._stream(now)

    def _run_stream(self) -> None:
        while not self._stop_stream.wait(self.period / 4):
            self._stream(self.clock.now())

    def poll_trajectory(self) -> TrajectoryStatus:
        """State of the trajectory; DeviceTimeout once the link was lost, DeviceFault on an e-stop."""
        self.require_active("poll trajectory")
        with self._lock:
            failure = self._failure
            if failure is None and self._status.state is TrajectoryState.RUNNING:
                if self._link_lost:
                    failure = self._failure = DeviceTimeout(self.name, f"{self.endpoint} connection lost during "
                                                                       f"trajectory {self._label()}: streaming stopped")
                elif self.estopped():
                    failure = self._failure = DeviceFault(self.name, f"e-stop engaged during trajectory "
                                                                     f"{self._label()}")
            if failure is not None:
                self._status = TrajectoryStatus(TrajectoryState.FAILED, self.clock.now() - self._t0,
                                                self._status.duration, failure.message)
                self._failure = None
                if isinstance(failure, DeviceTimeout):  # the link is gone: recover() + bring_up() reconnect
                    self.enter_error(failure)
                raise failure
            if self._status.state is TrajectoryState.RUNNING:
                return TrajectoryStatus(TrajectoryState.RUNNING, self.clock.now() - self._t0,
                                        self._status.duration, self._status.message)
            return self._status

    def _end_trajectory(self, state: TrajectoryState, message: str) -> None:
        with self._lock:
            if self._status.state is TrajectoryState.RUNNING:
                self._status = TrajectoryStatus(state, self.clock.now() - self._t0, self._status.duration, message)

    def cancel(self) -> None:
        """Stop streaming and hold the arms where they are (their measured position)."""
        with self._lock:
            running = self._status.state is TrajectoryState.RUNNING
            self._end_trajectory(TrajectoryState.CANCELLED, "cancelled")
            joints = self._joints
        if running and joints is not None and not self._link_lost:
            held = np.array([joints.get(n, (0.0, 0.0))[0] for n in self._trajectory.names])
            self._send(held)
