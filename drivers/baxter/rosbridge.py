"""Baxter through rosbridge's WebSocket protocol v2 with ``roslibpy`` (driver type ``baxter_rosbridge``).

What goes over the wire is what the Baxter SDK (RethinkRobotics/baxter_interface)
sends and reads; :mod:`.topics` lists it with its sources.

- **State**: ``/robot/state`` (AssemblyState: ``enabled``, ``stopped``,
  ``error``, ``estop_button``, ``estop_source``). The e-stop is engaged while
  ``stopped`` (pressed, or released but not yet reset) or the button is pressed.
- **Enable** (``robot_enable._toggle_enabled``): ``std_msgs/Bool`` on
  ``/robot/set_super_enable``, published again every 0.1 s until
  ``/robot/state`` agrees (a first message may reach no subscriber yet), within
  ``enable_timeout``. A stopped robot is not enabled: that needs the reset.
- **Reset** after an e-stop release (``robot_enable.reset``): the operator's
  step, :meth:`reset`, never called by the driver itself. Refused while the
  button is pressed; ``std_msgs/Empty`` on ``/robot/set_super_reset`` until the
  state is "not enabled, not stopped, no error, button unpressed, no source"
  (``reset_timeout``), then enable.
- **Joint states**: ``/robot/joint_states`` (subscribed with queue length 1).
  A joint state counts only while it is younger than ``joint_state_timeout``
  on the driver's clock; an older one is waited for, up to ``fresh_wait``
  real seconds, then DeviceTimeout. Its time is when it arrived, under a wall
  clock (ROS time and the driver's clock have different zeros); under a
  simulated clock it is its header's stamp (only an emulated robot runs on
  that clock), so that a message the socket delivered late is not taken for
  a fresh one.
- **Trajectories**: ``baxter_core_msgs/JointCommand`` on
  ``/robot/limb/<side>/joint_command``, one per arm per period at ``rate`` Hz,
  the set-point linearly interpolated at the clock's now. ``command_mode``
  ``raw_position`` (RAW_POSITION_MODE, 4, the default: what the SDK's
  trajectory action server uses, ``mode='position_w_id'``) sends the set-points
  as they are; ``position`` (POSITION_MODE, 1) lets the robot's own speed
  ratio cap every joint (0.3 by default: a trajectory timed at the URDF's
  limits would lag), so the driver first sets ``/robot/limb/<side>/set_speed_ratio``
  to ``speed_ratio``. After the last set-point the trajectory is RUNNING
  until fresh joint states show every joint of it within
  ``arrival_tolerance`` of its last point (the SDK's JOINT_ANGLE_TOLERANCE,
  0.0087 rad, by default), SUCCEEDED then, FAILED with a DeviceTimeout naming
  the worst joint after ``arrival_timeout``.
- **Grippers** (``gripper.py``): per side in ``grippers`` (the iron arm usually
  has none). The hardware id comes from the gripper's own state
  (``/robot/end_effector/<side>_gripper/state``, ``id``), never a constant.
  At bring-up a gripper with ``calibrate: true`` is calibrated if its state
  says it is not (the SDK refuses position commands before), then configured
  with the SDK's default parameters. :meth:`set_gripper` sends ``go`` with
  ``{"position": 0}`` (closed) or ``{"position": 100}`` (open). ``finger_length``
  (m, the fingers fitted: 0.1127 for Rethink's extended narrow ones) gives
  :meth:`gripper_tip_offset`, the finger tips' distance along the hand's z axis
  from ``<side>_hand_link``. The controller grips at the URDF's
  ``<side>_gripper`` frame (0.1577 m): a profile whose fingers put the tips
  elsewhere is refused at validation (:func:`urdf_tip_offsets`), until the
  controller's model takes the profile's fingers.
- **rosbridge's own answers**: status messages (ROSBRIDGE_PROTOCOL.md 3.2,
  ``op: status``, level ``error`` by default) are read; an error about one of
  the driver's operations (a message type the server cannot load, a topic it
  does not know) fails ``configure`` when it comes during set-up and the next
  command afterwards (DeviceFault quoting it). rosbridge_server's own ROS 1
  implementation logs such errors to its console instead of sending them; the
  driver's confirmations (enable, reset, arrival) still catch a command that
  went nowhere, by their timeouts.
- Publishers advertise with ``queue_size`` 1: a command that cannot go out at
  once is replaced by the next, never queued behind it.

Checks before a trajectory is sent (CommandRefused, nothing sent): known
joint names, positions inside the URDF joint limits, velocities between
points within the velocity limits, and a first point within
``max_start_jump`` rad of a fresh joint state (no fresh one: DeviceTimeout).

Failures: a lost connection stops streaming and the next
``poll_trajectory`` raises DeviceTimeout and puts the device in ERROR
(``recover()`` then ``bring_up()`` reconnect); an engaged e-stop stops
streaming and raises DeviceFault (the device stays ACTIVE). Without a
rosbridge server, ``configure`` fails with DeviceUnavailable within
``connect_timeout`` (< 5 s). With ``simulate: true`` the driver first starts
an emulated Baxter behind a rosbridge protocol server on 127.0.0.1
(:mod:`drivers.baxter.sim`) bound to the simulated world, and talks to it as
to the robot.
"""

from __future__ import annotations

import json
import math
import threading
import time
import xml.etree.ElementTree as ET
from functools import lru_cache

import numpy as np

from ..base import JointLimits, JointState, JointTrajectory, Robot, TrajectoryState, TrajectoryStatus
from ..errors import CommandRefused, DeviceFault, DeviceTimeout, DeviceUnavailable
from . import topics as T
from .topics import JOINT_NAMES, SIDES

_FINITE = {"type": "number"}
_GRIPPER = {
    "type": "object", "additionalProperties": False,
    "properties": {"finger_length": {"type": "number", "minimum": 0, "maximum": 0.3},
                   "calibrate": {"type": "boolean"}},
}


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


@lru_cache(maxsize=1)
def urdf_tip_offsets() -> dict[str, float]:
    """Per side, metres from ``<side>_hand_link`` to the ``<side>_gripper`` frame of the Baxter URDF.

    That frame is where the controller (skills.control) plans a grip: the fingers a profile names must put
    their tips there (0.025 to the gripper base, 0.1327 on to the frame: 0.1127 m fingers plus 0.02).
    """
    from ..robot_model import baxter_urdf_text

    z = {}
    for joint in ET.fromstring(baxter_urdf_text()).iter("joint"):
        origin = joint.find("origin")
        if origin is not None:
            z[joint.get("name")] = float(origin.get("xyz", "0 0 0").split()[2])
    return {side: z[f"{side}_gripper_base_joint"] + z[f"{side}_endpoint"] for side in SIDES
            if f"{side}_gripper_base_joint" in z and f"{side}_endpoint" in z}


def _until(test, timeout: float, body=None, period: float = 0.1, wake: threading.Event | None = None) -> bool:
    """baxter_dataflow.wait_for: call ``body`` every ``period`` real s until ``test()`` or ``timeout``."""
    deadline = time.monotonic() + timeout
    next_body = time.monotonic()
    while True:
        if test():
            return True
        now = time.monotonic()
        if now >= deadline:
            return False
        if body is not None and now >= next_body:
            body()
            next_body = now + period
        wait = min(deadline, next_body if body is not None else deadline) - now
        if wake is not None:
            wake.wait(max(0.0, min(wait, 0.02)))
            wake.clear()
        else:
            time.sleep(max(0.0, min(wait, 0.02)))


class BaxterRosbridge(Robot):
    CONFIRM_STEP = 0.02  # s of the driver's clock between two looks at a confirmation (the robot's time passes)
    CONFIRM_WAIT = 0.05  # real s for the socket to deliver after each such step
    SETTLE_WAIT = 5.0  # real s for the server to answer a settling round trip (see _settle)

    PARAMS = {
        "type": "object",
        "additionalProperties": False,
        "properties": {
            "host": {"type": "string", "minLength": 1},
            "port": {"type": "integer", "minimum": 0, "maximum": 65535},
            "rate": {"type": "number", "minimum": 5, "maximum": 1000},
            "connect_timeout": {"type": "number", "exclusiveMinimum": 0, "maximum": 4.5},
            "enable_timeout": {"type": "number", "exclusiveMinimum": 0, "maximum": 10},
            "reset_timeout": {"type": "number", "exclusiveMinimum": 0, "maximum": 10},
            "max_start_jump": {"type": "number", "exclusiveMinimum": 0, "maximum": 0.5},
            "transport": {"enum": ["twisted", "asyncio"]},
            "command_mode": {"enum": ["raw_position", "position"]},
            "speed_ratio": {"type": "number", "exclusiveMinimum": 0, "maximum": 1},
            "arrival_tolerance": {"type": "number", "exclusiveMinimum": 0, "maximum": 0.2},
            "arrival_timeout": {"type": "number", "exclusiveMinimum": 0, "maximum": 10},
            "joint_state_timeout": {"type": "number", "exclusiveMinimum": 0, "maximum": 1},
            "fresh_wait": {"type": "number", "exclusiveMinimum": 0, "maximum": 5},
            "gripper_timeout": {"type": "number", "exclusiveMinimum": 0, "maximum": 30},
            "grippers": {"type": "object", "additionalProperties": False,
                         "properties": {side: _GRIPPER for side in SIDES}},
            "simulate": {"type": "boolean"},
        },
    }

    def __init__(self, name: str, host: str, context, *, port: int = 9090, rate: float = 100.0,
                 connect_timeout: float = 3.0, enable_timeout: float = 2.0, reset_timeout: float = 3.0,
                 max_start_jump: float = 0.05, transport: str | None = None, command_mode: str = "raw_position",
                 speed_ratio: float = 1.0, arrival_tolerance: float = T.JOINT_ANGLE_TOLERANCE,
                 arrival_timeout: float = 1.0, joint_state_timeout: float = 0.1, fresh_wait: float = 1.0,
                 gripper_timeout: float = 5.0, grippers: dict | None = None, simulate: bool = False) -> None:
        super().__init__(name, context.clock)
        self.context = context
        self.host, self.port = host, port
        self.period = 1.0 / rate
        self.connect_timeout, self.enable_timeout, self.reset_timeout = connect_timeout, enable_timeout, reset_timeout
        self.max_start_jump = max_start_jump
        self.transport = transport
        self.mode = T.RAW_POSITION_MODE if command_mode == "raw_position" else T.POSITION_MODE
        self.speed_ratio = speed_ratio
        self.arrival_tolerance, self.arrival_timeout = arrival_tolerance, arrival_timeout
        self.joint_state_timeout, self.fresh_wait = joint_state_timeout, fresh_wait
        self.gripper_timeout = gripper_timeout
        self.grippers = {side: dict(g) for side, g in (grippers if grippers is not None else
                                                       {"left": {"finger_length": 0.1127, "calibrate": True}}).items()}
        self.simulate = simulate
        self._simulated_clock = bool(getattr(context.clock, "simulated", False))
        self.emulator = None
        self.ros = None
        self._topics: dict[str, object] = {}
        self._subscriptions: list = []
        self._lock = threading.RLock()
        self._changed = threading.Event()
        self._link_lost = False
        self._assembly: dict | None = None
        self._joints: dict | None = None
        self._joints_stamp: float | None = None
        self._gripper_state: dict[str, dict] = {}
        self._sequence = 0
        self._bridge_errors: list[str] = []
        self._reported = 0
        # the running (or last) trajectory
        self._trajectory: JointTrajectory | None = None
        self._t0 = 0.0
        self._next_send = 0.0
        self._last_sent: dict[str, float] = {}
        self._sent_count = 0
        self._sent_all_at: float | None = None
        self._status = TrajectoryStatus(TrajectoryState.IDLE)
        self._failure: Exception | None = None
        self._unsubscribe_clock = None
        self._stream_thread = None
        self._stop_stream = threading.Event()

    @property
    def endpoint(self) -> str:
        return f"rosbridge ws://{self.host}:{self.port}"

    @classmethod
    def from_params(cls, name: str, params: dict, context) -> "BaxterRosbridge":
        p = dict(params)
        return cls(name, p.pop("host", "127.0.0.1"), context, **p)

    @classmethod
    def param_problems(cls, params: dict) -> list[tuple[tuple, str]]:
        """Contradictions the schema cannot express, for drivers.profile."""
        problems = []
        if not params.get("simulate") and "host" not in params:
            problems.append(((), "host is required (the robot's rosbridge server), unless simulate: true"))
        if params.get("command_mode") == "raw_position" and "speed_ratio" in params:
            problems.append((("speed_ratio",), "the speed ratio applies to command_mode: position only"))
        planned = urdf_tip_offsets()
        for side, spec in (params.get("grippers") or {}).items():
            if not isinstance(spec, dict) or not isinstance(spec.get("finger_length"), (int, float)) \
                    or side not in planned:
                continue
            tips = T.GRIPPER_BASE_OFFSET + float(spec["finger_length"]) + T.FINGER_TIP_EXTRA
            if abs(tips - planned[side]) > 1e-3:
                fits = planned[side] - T.GRIPPER_BASE_OFFSET - T.FINGER_TIP_EXTRA
                problems.append((("grippers", side, "finger_length"),
                                 f"{spec['finger_length']} m fingers put the tips {tips:.4f} m from the hand, but the "
                                 f"controller grips at the URDF's {side}_gripper frame, {planned[side]:.4f} m: "
                                 f"fit {fits:.4f} m fingers (a grip would be {abs(tips - planned[side]) * 100:.1f} cm "
                                 "off)"))
        return problems

    # -- lifecycle -----------------------------------------------------
    def on_configure(self) -> None:
        import roslibpy

        self._link_lost = False
        with self._lock:  # nothing from an earlier connection counts
            self._assembly, self._joints, self._joints_stamp = None, None, None
            self._gripper_state, self._bridge_errors, self._reported = {}, [], 0
        if self.simulate:
            from .sim import emulated_baxter

            self.emulator = emulated_baxter(self.context)
            self.host, self.port = "127.0.0.1", self.emulator.port
        try:
            self.ros = roslibpy.Ros(self.host, self.port, transport=self.transport)
            self.ros.run(timeout=self.connect_timeout)
        except Exception as e:  # roslibpy raises its own timeout, twisted/OS errors pass through
            ros, self.ros = self.ros, None
            self._close(ros)
            self._release_emulator()
            raise DeviceUnavailable(self.name, f"no {self.endpoint} within {self.connect_timeout:.1f} s "
                                               f"({type(e).__name__}): is rosbridge_server running on the "
                                               "robot's network?") from None
        try:
            self._set_up_topics(roslibpy)
        except BaseException:
            self.on_shutdown()
            raise

    def _set_up_topics(self, roslibpy) -> None:
        ros = self.ros
        ros.on("close", self._on_close)
        ros.factory.on_ready(self._hook_status)

        def publisher(name, kind):
            return roslibpy.Topic(ros, name, kind, queue_size=1)

        self._topics = {"enable": publisher(*T.ENABLE), "reset": publisher(*T.RESET)}
        for side in SIDES:
            self._topics[side] = publisher(T.joint_command(side), T.JOINT_COMMAND_TYPE)
            if self.mode == T.POSITION_MODE:
                self._topics[f"{side}_speed"] = roslibpy.Topic(ros, T.speed_ratio(side), T.FLOAT64, latch=True,
                                                               queue_size=1)
        for side in self.grippers:
            self._topics[f"{side}_gripper"] = publisher(T.gripper(side, "command"), T.END_EFFECTOR_COMMAND)
        for topic in self._topics.values():
            topic.advertise()

        def subscribe(name, kind, callback):
            topic = roslibpy.Topic(ros, name, kind, queue_length=1)
            topic.subscribe(callback)
            self._subscriptions.append(topic)

        subscribe(*T.STATE, self._on_assembly)
        subscribe(*T.JOINT_STATES, self._on_joint_states)
        for side in self.grippers:
            subscribe(T.gripper(side, "state"), T.END_EFFECTOR_STATE,
                      lambda msg, side=side: self._on_gripper_state(side, msg))
        # the first robot state proves the subscriptions work; errors the server reported by then are set-up errors
        if not _until(lambda: self._assembly is not None or self._bridge_errors, self.enable_timeout,
                      wake=self._changed):
            raise DeviceTimeout(self.name, f"no /robot/state from {self.endpoint} within {self.enable_timeout:.1f} s")
        self._raise_bridge_errors("setting up the topics")

    def on_activate(self) -> None:
        self.enable()
        if self.mode == T.POSITION_MODE:
            for side in SIDES:
                self._publish(f"{side}_speed", {"data": float(self.speed_ratio)})
        for side, spec in self.grippers.items():
            self._prepare_gripper(side, bool(spec.get("calibrate", True)))
        if getattr(self.clock, "simulated", False) and hasattr(self.clock, "subscribe"):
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
        try:
            if not self._link_lost:
                self.cancel()
        finally:
            self._end_trajectory(TrajectoryState.CANCELLED, "deactivated")
            self._stop_streaming_clock()

    def on_shutdown(self) -> None:
        self._stop_streaming_clock()
        ros, self.ros = self.ros, None
        self._close(ros)
        self._subscriptions = []
        self._release_emulator()

    def on_error(self) -> bool:
        self.on_shutdown()
        return True

    def _release_emulator(self) -> None:
        emulator, self.emulator = self.emulator, None
        if emulator is not None:
            emulator.release()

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
    def _hook_status(self, proto) -> None:
        """roslibpy 2.1 has no handler for ``op: status`` (it logs 'No handler'): this driver reads them."""
        proto._message_handlers["status"] = self._on_status

    def _on_status(self, message) -> None:
        level = message.get("level", "")
        if level in ("error", "warning"):
            text = f"{level}: {message.get('msg', '')}"
            if message.get("id"):
                text += f" (operation {message['id']})"
            with self._lock:
                self._bridge_errors.append(text)
            self._changed.set()

    def _raise_bridge_errors(self, doing: str) -> None:
        with self._lock:
            new = self._bridge_errors[self._reported:]
            self._reported = len(self._bridge_errors)
        if new:
            raise DeviceFault(self.name, f"{self.endpoint} refused an operation while {doing}: {'; '.join(new)}")

    def _on_close(self, *_args) -> None:
        with self._lock:
            self._link_lost = True
            if self._status.state is TrajectoryState.RUNNING:
                self._failure = DeviceTimeout(self.name, f"{self.endpoint} connection lost during trajectory "
                                                         f"{self._label()}: streaming stopped")
        self._changed.set()

    def _on_assembly(self, msg: dict) -> None:
        with self._lock:
            self._assembly = msg
        self._changed.set()

    def _on_joint_states(self, msg: dict) -> None:
        names, positions = msg.get("name", []), msg.get("position", [])
        velocities = msg.get("velocity") or [0.0] * len(names)
        stamp = (msg.get("header") or {}).get("stamp")
        if getattr(self.clock, "simulated", False) and isinstance(stamp, dict):
            at = float(stamp.get("secs", 0)) + float(stamp.get("nsecs", 0)) * 1e-9
        else:
            at = self.clock.now()
        with self._lock:
            if self._joints_stamp is not None and at < self._joints_stamp:
                return  # an older message than the one already taken
            joints = dict(self._joints or {})
            for n, p, v in zip(names, positions, velocities):
                joints[n] = (float(p), float(v))
            self._joints = joints
            self._joints_stamp = at
        self._changed.set()

    def _on_gripper_state(self, side: str, msg: dict) -> None:
        with self._lock:
            self._gripper_state[side] = msg
        self._changed.set()

    # -- outgoing ------------------------------------------------------
    def health(self) -> str | None:
        """What the robot and the bridge reported without being asked: a lost link, an error not yet raised."""
        if self.state.value == "active":
            if self._link_lost:
                return f"{self.name}: {self.endpoint} connection lost"
            with self._lock:
                pending = self._bridge_errors[self._reported:]
            if pending:
                return f"{self.name}: {self.endpoint} reported {pending[0]}"
        return super().health()

    def _publish(self, key: str, msg: dict, settle: bool = True) -> None:
        """Publish on the topic ``key``; under a SimClock (``settle``) also wait until the robot has taken it."""
        import roslibpy

        if self._link_lost or self.ros is None or not self.ros.is_connected:
            raise self.enter_error(DeviceTimeout(self.name, f"{self.endpoint} is not connected"))
        self._topics[key].publish(roslibpy.Message(msg))
        if settle:
            self._settle()

    def _settle(self) -> None:
        """Under a SimClock: a ``/rosapi/get_time`` round trip, so that the robot has taken what was sent.

        rosbridge reads a client's messages in order, so its answer comes after
        every message sent before it took effect, and after what the robot
        published before it (the emulated robot's state of the clock's now).
        Under a simulated clock the executive runs faster than real time: without
        this a command would take effect at whatever simulated time the socket
        happened to deliver it (a tick later, or two, with the machine's load), and
        a mission would not repeat. Under a wall clock the robot's time is real
        time: nothing to wait for. Must not be called holding ``_lock`` (the
        answer comes on the transport thread, which takes it).
        """
        if not self._simulated_clock or self.ros is None or self._link_lost:
            return
        import roslibpy

        try:
            roslibpy.Service(self.ros, *T.GET_TIME).call(roslibpy.ServiceRequest(), timeout=self.SETTLE_WAIT)
        except Exception as e:  # roslibpy's timeout, a ServiceException (no rosapi), a closed socket
            if self._link_lost:
                return  # the close handler reports it
            raise DeviceTimeout(self.name, f"{self.endpoint} did not answer {T.GET_TIME[0]} within "
                                           f"{self.SETTLE_WAIT:.0f} s ({type(e).__name__}: {e})") from None

    # -- Robot interface -----------------------------------------------
    @property
    def joint_names(self) -> tuple[str, ...]:
        return JOINT_NAMES

    def joint_limits(self) -> JointLimits:
        """The URDF's limits: what the driver checks every trajectory against (the controller should plan in them)."""
        return baxter_arm_limits()

    def gripper_tip_offset(self, side: str) -> float:
        """Metres from ``<side>_hand_link`` to the finger tips along its z axis, for the fingers the profile names."""
        if side not in self.grippers:
            raise CommandRefused(self.name, f"no gripper configured on the {side} arm")
        return T.GRIPPER_BASE_OFFSET + float(self.grippers[side].get("finger_length", 0.1127)) + T.FINGER_TIP_EXTRA

    def _fresh(self) -> tuple[dict, float]:
        """The newest joint state if it is younger than ``joint_state_timeout``, else DeviceTimeout (after a wait)."""
        def fresh() -> bool:
            stamp = self._joints_stamp
            return stamp is not None and self.clock.now() - stamp <= self.joint_state_timeout + 1e-9

        if not fresh():
            _until(lambda: fresh() or self._link_lost, self.fresh_wait, wake=self._changed)
        with self._lock:
            joints, stamp = self._joints, self._joints_stamp
        if joints is None:
            raise DeviceTimeout(self.name, f"no /robot/joint_states received within {self.fresh_wait:.1f} s")
        age = self.clock.now() - stamp
        if age > self.joint_state_timeout + 1e-9:
            raise DeviceTimeout(self.name, f"/robot/joint_states is {age:.2f} s old (limit "
                                           f"{self.joint_state_timeout:.2f} s)")
        return joints, stamp

    def joint_state(self) -> JointState:
        self.require_active("joint state")
        joints, stamp = self._fresh()
        missing = [n for n in JOINT_NAMES if n not in joints]
        if missing:
            raise DeviceFault(self.name, f"/robot/joint_states lacks {', '.join(missing)}")
        return JointState(JOINT_NAMES, np.array([joints[n][0] for n in JOINT_NAMES]),
                          np.array([joints[n][1] for n in JOINT_NAMES]), stamp)

    def _confirm(self, test, timeout: float, body=None, period: float = 0.1) -> bool:
        """Wait on the driver's clock (the robot's time passes: under a SimClock it is advanced) until ``test()``.

        ``body`` is sent again every ``period`` s (baxter_dataflow.wait_for), as the SDK does: a first message
        may reach no subscriber yet. Each step also waits (real time, briefly) for the socket to deliver.
        """
        start = self.clock.now()
        next_body = start
        while True:
            if test():
                return True
            now = self.clock.now()
            if now - start > timeout:
                return False
            if body is not None and now + 1e-9 >= next_body:
                body()
                next_body = now + period
            self._changed.clear()
            self.clock.sleep(self.CONFIRM_STEP)
            self._changed.wait(self.CONFIRM_WAIT)  # whatever the robot sent on that step, delivered

    def _state_says(self, **fields) -> bool:
        with self._lock:
            a = self._assembly
        return a is not None and all(a.get(k) == v for k, v in fields.items())

    def enable(self) -> None:
        """Enable and wait for /robot/state to say so; DeviceFault while stopped (e-stop): :meth:`reset` first."""
        self._raise_bridge_errors("enabling")
        with self._lock:
            a = dict(self._assembly or {})
        if a.get("stopped") or a.get("estop_button") == T.ESTOP_BUTTON_PRESSED:
            pressed = a.get("estop_button") == T.ESTOP_BUTTON_PRESSED
            raise DeviceFault(self.name, "cannot enable: e-stop engaged" if pressed else
                              "cannot enable: the robot is stopped after an e-stop; reset (the operator's step) first")
        if not self._confirm(lambda: self._state_says(enabled=True), self.enable_timeout,
                             body=lambda: self._publish("enable", {"data": True})):
            self._raise_bridge_errors("enabling")
            raise DeviceTimeout(self.name, f"/robot/state did not report enabled within {self.enable_timeout:.1f} s")

    def reset(self) -> None:
        """The operator's step after an e-stop release: /robot/set_super_reset until the stop is cleared, then enable.

        Refused (CommandRefused) while the e-stop button is pressed. As
        ``baxter_interface.RobotEnable.reset``: the robot is reset when its state
        reads not enabled, not stopped, no error, button unpressed, no e-stop source.
        """
        self.require_active("reset")
        with self._lock:
            a = dict(self._assembly or {})
        if a.get("estop_button") == T.ESTOP_BUTTON_PRESSED:
            raise CommandRefused(self.name, "reset refused: the e-stop button is still pressed; release it first")
        self._raise_bridge_errors("resetting")

        def is_reset() -> bool:
            return self._state_says(enabled=False, stopped=False, error=False, estop_button=T.ESTOP_BUTTON_UNPRESSED,
                                    estop_source=T.ESTOP_SOURCE_NONE)

        if not self._confirm(is_reset, self.reset_timeout, body=lambda: self._publish("reset", {})):
            self._raise_bridge_errors("resetting")
            with self._lock:
                a = dict(self._assembly or {})
            if a.get("error") and not a.get("stopped"):
                raise DeviceFault(self.name, "reset cleared the stop but the robot reports an error (a non-fatal "
                                             "error persists: see the robot's diagnostics)")
            raise DeviceTimeout(self.name, f"/robot/state did not clear the stop within {self.reset_timeout:.1f} s "
                                           f"(state {a})")
        self.enable()

    def disable(self) -> None:
        self.cancel()
        self._publish("enable", {"data": False})

    def estopped(self) -> bool:
        with self._lock:
            a = self._assembly
        return bool(a and (a.get("stopped") or a.get("estop_button") == T.ESTOP_BUTTON_PRESSED))

    # -- grippers ------------------------------------------------------
    def _gripper_command(self, side: str, command: str, args: dict | None = None) -> None:
        with self._lock:
            state = self._gripper_state.get(side)
            self._sequence = self._sequence % 0x7FFFFFFF + 1
            sequence = self._sequence
        self._publish(f"{side}_gripper", {"id": int(state["id"]), "command": command,
                                          "args": json.dumps(args) if args is not None else "",
                                          "sender": f"ironing_{command}", "sequence": sequence})

    def _prepare_gripper(self, side: str, calibrate: bool) -> None:
        """Wait for the gripper's state (its id), calibrate it if asked and needed, set the SDK's parameters."""
        if not _until(lambda: side in self._gripper_state, self.gripper_timeout, wake=self._changed):
            raise DeviceTimeout(self.name, f"no {T.gripper(side, 'state')} within {self.gripper_timeout:.1f} s")
        if calibrate and self._gripper_state[side].get("calibrated") != T.STATE_TRUE:
            done = self._confirm(lambda: self._gripper_state[side].get("calibrated") == T.STATE_TRUE
                                 and self._gripper_state[side].get("ready") == T.STATE_TRUE, self.gripper_timeout,
                                 body=lambda: self._gripper_command(side, T.CMD_CALIBRATE),
                                 period=self.gripper_timeout)
            if not done:
                raise DeviceTimeout(self.name, f"{side} gripper not calibrated within {self.gripper_timeout:.1f} s")
        self._gripper_command(side, T.CMD_CONFIGURE, T.ELECTRIC_DEFAULTS)
        self._raise_bridge_errors(f"preparing the {side} gripper")

    def set_gripper(self, side: str, closed: bool) -> None:
        """``go`` to fully closed (0) or open (100), the SDK's command_position; refused before calibration."""
        self.require_active("gripper")
        if side not in SIDES:
            raise CommandRefused(self.name, f"no {side!r} gripper; sides are left and right")
        if side not in self.grippers:
            raise CommandRefused(self.name, f"no gripper configured on the {side} arm (grippers: in the profile)")
        if self.estopped():
            raise DeviceFault(self.name, "e-stop engaged")
        self._raise_bridge_errors(f"commanding the {side} gripper")
        with self._lock:
            state = dict(self._gripper_state.get(side) or {})
        if state.get("calibrated") != T.STATE_TRUE:
            raise DeviceFault(self.name, f"{side} gripper is not calibrated (the SDK refuses position commands)")
        self._gripper_command(side, T.CMD_GO, {"position": T.POSITION_CLOSED if closed else T.POSITION_OPEN})

    # -- trajectories --------------------------------------------------
    def execute(self, trajectory: JointTrajectory) -> None:
        """Check the trajectory (see the module docstring), then start streaming it."""
        self.require_active("execute")
        with self._lock:
            if self._status.state is TrajectoryState.RUNNING:
                raise CommandRefused(self.name, f"trajectory {self._label()} is still running")
        self._raise_bridge_errors("starting a trajectory")
        self._check(trajectory)
        if self.estopped():
            raise DeviceFault(self.name, "e-stop engaged")
        with self._lock:
            self._trajectory = trajectory
            self._failure = None
            self._t0 = self.clock.now()
            self._next_send = self._t0
            self._sent_all_at = None
            self._status = TrajectoryStatus(TrajectoryState.RUNNING, 0.0, trajectory.duration, trajectory.label)
        self._stream(self._t0)
        self._settle()

    def _check(self, tr: JointTrajectory) -> None:
        limits = self.joint_limits()
        unknown = [n for n in tr.names if n not in JOINT_NAMES]
        if unknown:
            raise CommandRefused(self.name, f"unknown joints {', '.join(unknown)}")
        times, q = np.asarray(tr.times, float), np.asarray(tr.positions, float)
        if q.ndim != 2 or q.shape != (len(times), len(tr.names)) or len(times) == 0:
            raise CommandRefused(self.name, f"trajectory shape {q.shape} does not match {len(times)} times x "
                                            f"{len(tr.names)} joints")
        if not (np.all(np.isfinite(times)) and np.all(np.isfinite(q))):
            raise CommandRefused(self.name, "trajectory has non-finite times or positions")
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
        joints, _ = self._fresh()  # no fresh joint state: DeviceTimeout, nothing is sent
        missing = [n for n in tr.names if n not in joints]
        if missing:
            raise DeviceFault(self.name, f"/robot/joint_states lacks {', '.join(missing)}")
        jump = max(abs(q[0, j] - joints[n][0]) for j, n in enumerate(tr.names))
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

    def _send(self, names, positions, settle: bool = True) -> None:
        for side in SIDES:
            cols = [j for j, n in enumerate(names) if n.startswith(side + "_")]
            if cols:
                self._publish(side, {"mode": self.mode, "command": [float(positions[j]) for j in cols],
                                     "names": [names[j] for j in cols]}, settle=False)
        self._last_sent.update({n: float(p) for n, p in zip(names, positions)})
        self._sent_count += 1
        if settle:
            self._settle()

    def _stream(self, now: float) -> None:
        """Send the command due at ``now`` (at most one per period); after the last one, watch the arrival."""
        with self._lock:
            if self._status.state is not TrajectoryState.RUNNING or self._failure is not None:
                return
            if self.estopped():
                self._failure = DeviceFault(self.name, f"e-stop engaged during trajectory {self._label()}")
                return
            if self._sent_all_at is not None:
                return  # every set-point is out: poll_trajectory watches the arrival
            tr = self._trajectory
            t = now - self._t0
            done = t >= tr.duration - 1e-9
            if not done and now + 1e-9 < self._next_send:
                return
            try:
                self._send(tr.names, self._setpoint(min(t, tr.duration)), settle=False)  # _stream holds the lock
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
                self._sent_all_at = now

    def _on_clock(self, now: float) -> None:
        """Under a SimClock: the robot's state of ``now`` delivered, then the command of ``now`` taken at ``now``.

        The emulated robot publishes its state as the clock moves; a settling round trip (:meth:`_settle`)
        before the command makes the driver see it, one after the command makes the robot act on it at the
        simulated instant it was meant for, whatever the machine's load.
        """
        if self._link_lost or self.state.value != "active":
            return
        try:
            self._settle()
            sent = self._sent_count
            self._stream(now)
            if self._sent_count != sent:
                self._settle()
        except DeviceTimeout as e:
            with self._lock:
                if self._status.state is TrajectoryState.RUNNING and self._failure is None:
                    self._failure = e

    def _run_stream(self) -> None:
        while not self._stop_stream.wait(self.period / 4):
            self._stream(self.clock.now())

    def _arrival(self) -> TrajectoryStatus | None:
        """SUCCEEDED once a joint state measured after the last set-point shows the arm there; None on the way."""
        tr = self._trajectory
        sent = self._sent_all_at

        def measured_since() -> bool:
            return self._joints_stamp is not None and self._joints_stamp > sent + 1e-9

        if not measured_since() and self.clock.now() > sent + 1e-9:  # one can exist: wait for the socket
            _until(lambda: measured_since() or self._link_lost, self.fresh_wait, wake=self._changed)
        with self._lock:
            joints = self._joints or {}
        final = np.asarray(tr.positions, float)[-1]
        errors = {n: abs(final[j] - joints[n][0]) if n in joints else math.inf for j, n in enumerate(tr.names)}
        worst = max(errors, key=errors.get)
        if measured_since() and errors[worst] <= self.arrival_tolerance:
            return TrajectoryStatus(TrajectoryState.SUCCEEDED, self.clock.now() - self._t0, tr.duration, tr.label)
        if self.clock.now() - self._sent_all_at > self.arrival_timeout + 1e-9:
            raise DeviceTimeout(self.name, f"trajectory {self._label()} sent, but the arm did not arrive within "
                                           f"{self.arrival_timeout:.1f} s: {worst} is {errors[worst]:.4f} rad from "
                                           f"its last point (tolerance {self.arrival_tolerance:.4f})")
        return None

    def poll_trajectory(self) -> TrajectoryStatus:
        """State of the trajectory; DeviceTimeout: a lost link or an arm that does not arrive; DeviceFault: e-stop."""
        self.require_active("poll trajectory")
        with self._lock:
            failure = self._failure
            running = self._status.state is TrajectoryState.RUNNING
            if failure is None and running:
                if self._link_lost:
                    failure = DeviceTimeout(self.name, f"{self.endpoint} connection lost during trajectory "
                                                       f"{self._label()}: streaming stopped")
                elif self.estopped():
                    failure = DeviceFault(self.name, f"e-stop engaged during trajectory {self._label()}")
                elif len(self._bridge_errors) > self._reported:
                    try:
                        self._raise_bridge_errors(f"streaming trajectory {self._label()}")
                    except DeviceFault as e:
                        failure = e
        if failure is None and running and self._sent_all_at is not None:
            try:
                arrived = self._arrival()
            except DeviceTimeout as e:
                failure = e
            else:
                if arrived is not None:
                    with self._lock:
                        self._status = arrived
                    return arrived
        with self._lock:
            if failure is not None:
                self._status = TrajectoryStatus(TrajectoryState.FAILED, self.clock.now() - self._t0,
                                                self._status.duration, failure.message)
                self._failure = None
                if isinstance(failure, DeviceTimeout) and self._link_lost:  # recover() + bring_up() reconnect
                    self.enter_error(failure)
                raise failure
            if self._status.state is TrajectoryState.RUNNING:
                message = "arriving" if self._sent_all_at is not None else self._status.message
                return TrajectoryStatus(TrajectoryState.RUNNING, self.clock.now() - self._t0,
                                        self._status.duration, message)
            return self._status

    def _end_trajectory(self, state: TrajectoryState, message: str) -> None:
        with self._lock:
            if self._status.state is TrajectoryState.RUNNING:
                self._status = TrajectoryStatus(state, self.clock.now() - self._t0, self._status.duration, message)

    def cancel(self) -> None:
        """Stop streaming and hold the arms where they are measured (a joint not measured: its last set-point)."""
        with self._lock:
            running = self._status.state is TrajectoryState.RUNNING
            self._end_trajectory(TrajectoryState.CANCELLED, "cancelled")
            joints = dict(self._joints or {})
            names = self._trajectory.names if self._trajectory is not None else ()
        if running and not self._link_lost:
            held = [joints[n][0] if n in joints else self._last_sent[n] for n in names
                    if n in joints or n in self._last_sent]
            self._send([n for n in names if n in joints or n in self._last_sent], held)
