"""Simulated drivers: the four driver interfaces as views of one :class:`~drivers.sim.world.World`.

Each class has ``role``, ``PARAMS`` (JSON Schema of its profile params) and
``from_params(name, params, context)``; ``context.world`` must be the world
(DeviceUnavailable naming the device otherwise). Faults from the scenario
surface here exactly as a real driver would report them:

- mount: ``timeout`` -> every call raises DeviceTimeout while the drives are
  silent (and ``health()`` says so, as a missing heartbeat would); ``fault`` -> ``poll`` raises DeviceFault (axes stopped) until
  ``reset_fault`` succeeds; a move that outlives its timeout -> DeviceTimeout;
- lights: a dead lamp reads back ON (the output follows the switch): ``set``
  cannot see it, the images show it, and ``health()`` reports it as the
  module's open-load diagnostic would;
- camera: ``drop_frames`` -> DeviceTimeout for each lost frame;
- robot: ``estop`` -> the trajectory stops, ``poll_trajectory``, ``execute``,
  ``enable`` and ``set_gripper`` raise DeviceFault while it is engaged and,
  after its release, until the operator's :meth:`SimRobot.reset` (as Baxter
  stays stopped until ``/robot/set_super_reset``); ``estopped()`` is True
  all that time.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from ..base import (Camera, ColorFrame, DepthFrame, Intrinsics, JointLimits, JointState, JointTrajectory, Lights,
                    Mount, MountState, Robot, TrajectoryState, TrajectoryStatus)
from ..errors import CommandRefused, DeviceFault, DeviceTimeout, DeviceUnavailable
from ..mount_model import MountModel
from .render import DEFAULT_COLOR_INTRINSICS, DEFAULT_DEPTH_INTRINSICS
from .robot import ARM_JOINTS, SIDES, check_trajectory

_ANGLES = {"type": "array", "items": {"type": "number", "minimum": -3.1416, "maximum": 3.1416},
           "minItems": 2, "maxItems": 2}
_XYZ = {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}
_INTRINSICS = {
    "type": "object", "additionalProperties": False,
    "required": ["width", "height", "fx", "fy", "cx", "cy"],
    "properties": {"width": {"type": "integer", "minimum": 8}, "height": {"type": "integer", "minimum": 8},
                   "fx": {"type": "number", "exclusiveMinimum": 0}, "fy": {"type": "number", "exclusiveMinimum": 0},
                   "cx": {"type": "number"}, "cy": {"type": "number"}},
}


def _world(cls_name: str, name: str, context: Any):
    world = getattr(context, "world", None)
    if world is None:
        raise DeviceUnavailable(name, f"{cls_name} needs a simulated world (run with a scenario: --scenario FILE)")
    return world


class SimMount(Mount):
    """The mount's two axes moved directly on the world's mechanics (no CAN)."""

    NEEDS_WORLD = True  # a view of the simulated world: a sim-clock run builds one for it

    PARAMS: ClassVar[dict] = {
        "type": "object", "additionalProperties": False,
        "properties": {
            "velocity": {"type": "number", "exclusiveMinimum": 0, "maximum": 10.0},  # rad/s
            "acceleration": {"type": "number", "exclusiveMinimum": 0, "maximum": 100.0},  # rad/s^2
            "limits": {"type": "object", "additionalProperties": False,
                       "properties": {"pan": _ANGLES, "tilt": _ANGLES}},
            "home": _ANGLES,
        },
    }

    @classmethod
    def param_problems(cls, params: dict) -> list[tuple[tuple, str]]:
        """Inverted soft limits, and a home pose outside them (drivers.profile reports each at its line)."""
        limits = {"pan": (-0.5, 0.5), "tilt": (-0.5, 0.5), **(params.get("limits") or {})}
        out = [(("limits", axis), f"{axis} limits [{lo}, {hi}] are inverted") for axis, (lo, hi) in limits.items()
               if lo >= hi]
        home = params.get("home", (0.0, 0.0))
        out += [(("home", k), f"home {axis} {home[k]} rad is outside its limits {list(limits[axis])}")
                for k, axis in enumerate(("pan", "tilt")) if not limits[axis][0] <= home[k] <= limits[axis][1]]
        return out

    def __init__(self, name: str, world, velocity: float = 1.0, acceleration: float = 4.0,
                 limits: dict | None = None, home: tuple[float, float] = (0.0, 0.0)) -> None:
        super().__init__(name, world.clock)
        self.world = world
        self.velocity = velocity
        self.acceleration = acceleration
        self.limits = {"pan": (-0.5, 0.5), "tilt": (-0.5, 0.5), **{k: tuple(v) for k, v in (limits or {}).items()}}
        self.home_angles = tuple(home)
        self._deadline: float | None = None
        self._goal: tuple[float, float] | None = None

    @classmethod
    def from_params(cls, name: str, params: dict, context: Any) -> "SimMount":
        p = dict(params or {})
        return cls(name, _world(cls.__name__, name, context), **p)

    def _check_link(self) -> None:
        f = self.world.faults.active("mount", "timeout")
        if f is not None:
            raise DeviceTimeout(self.name, f"drives not answering (since t = {f.at_s:.2f} s)")

    def _check_fault(self) -> None:
        f = self.world.faults.active("mount", "fault")
        if f is not None:
            self._deadline = None
            raise DeviceFault(self.name, f"drive in FAULT since t = {f.at_s:.2f} s (axes stopped); reset_fault to clear")

    def on_configure(self) -> None:
        self._check_link()

    def health(self) -> str | None:
        """What the drives report without being asked (their heartbeat, a latched FAULT), as the guard sees it."""
        if self.world.faults.active("mount", "timeout") is not None:
            return f"{self.name}: drives not answering (no heartbeat)"
        if self.world.faults.active("mount", "fault") is not None:
            return f"{self.name}: drive in FAULT"
        return super().health()

    def on_deactivate(self) -> None:
        for axis in self.axes:
            self.world.mount.stop(axis)
        self._deadline = None

    def start_move(self, pan: float, tilt: float, timeout: float) -> None:
        self.require_active("start_move")
        for axis, value in zip(self.axes, (pan, tilt)):
            lo, hi = self.limits[axis]
            if not (np.isfinite(value) and lo <= value <= hi):
                raise CommandRefused(self.name, f"{axis} = {value} rad is outside the soft limits [{lo}, {hi}]")
        if not timeout > 0:
            raise CommandRefused(self.name, f"move timeout must be > 0 s, got {timeout}")
        self._check_link()
        self._check_fault()
        for axis, value in zip(self.axes, (pan, tilt)):
            self.world.mount.command(axis, float(value), self.velocity, self.acceleration)
        self._goal = (float(pan), float(tilt))
        self._deadline = self.clock.now() + timeout

    def start_home(self, timeout: float) -> None:
        self.start_move(*self.home_angles, timeout)

    def poll(self) -> MountState:
        self.require_active("poll")
        self._check_link()
        self._check_fault()
        m = self.world.mount
        moving = not (m.at_target("pan") and m.at_target("tilt"))
        if moving and self._deadline is not None and self.clock.now() > self._deadline:
            self._deadline = None
            raise DeviceTimeout(self.name, f"move to pan {self._goal[0]:.3f}, tilt {self._goal[1]:.3f} rad "
                                           f"not finished in time")
        if not moving:
            self._deadline = None
        return MountState(m.position("pan"), m.position("tilt"), moving)

    def positions(self) -> tuple[float, float]:
        self.require_active("positions")
        self._check_link()
        return self.world.mount.angles()

    def reset_fault(self) -> None:
        self.require_active("reset_fault")
        self._check_link()
        f = self.world.faults.active("mount", "fault")
        if f is not None and not self.world.faults.clear(f):
            raise DeviceFault(self.name, f"drive fault persists (until t = {f.until:.2f} s)")


class SimLights(Lights):
    """The two lamps switched directly on the world (no CAN)."""

    NEEDS_WORLD = True  # a view of the simulated world: a sim-clock run builds one for it

    PARAMS: ClassVar[dict] = {"type": "object", "additionalProperties": False, "properties": {}}

    def __init__(self, name: str, world) -> None:
        super().__init__(name, world.clock)
        self.world = world

    @classmethod
    def from_params(cls, name: str, params: dict, context: Any) -> "SimLights":
        return cls(name, _world(cls.__name__, name, context))

    def on_deactivate(self) -> None:
        for k in (1, 2):
            self.world.lamps.set(k, False)

    def health(self) -> str | None:
        """A dead lamp (open filament) as the output module's open-load diagnostic reports it, on or off.

        The read-back of :meth:`set` still follows the switch (the driver cannot
        tell a dead lamp from it); this diagnostic is what the safety guard sees.
        """
        dead = [k for k in (1, 2) if self.world.faults.active("lights", "dead", light=k) is not None]
        if dead:
            return f"{self.name}/light {dead[0]}: open load (dead lamp)"
        return super().health()

    def set(self, light: int, on: bool) -> None:
        self.require_active("set")
        if light not in (1, 2):
            raise CommandRefused(self.name, f"lights are 1 and 2, not {light!r}")
        self.world.lamps.set(light, on)
        if self.world.lamps.is_on(light) != bool(on):
            raise DeviceFault(self.name, f"light {light} did not follow the command (reads back {not on})")

    def states(self) -> tuple[bool, bool]:
        self.require_active("states")
        return self.world.lamps.is_on(1), self.world.lamps.is_on(2)


class SimCamera(Camera):
    """The Kinect-class camera on the mount.

    Renders at the world's TRUE mount angles and geometry, but reports the
    pose its own (possibly mis-calibrated) ``mount_model`` computes from the
    angles the caller passes, as a real calibrated camera would.
    """

    NEEDS_WORLD = True  # a view of the simulated world: a sim-clock run builds one for it

    PARAMS: ClassVar[dict] = {
        "type": "object", "additionalProperties": False,
        "properties": {
            "mount_model": {"type": "object", "additionalProperties": False,
                            "properties": {"pivot": _XYZ, "pivot_to_camera": {"type": "number", "minimum": 0},
                                           "camera_rpy": _XYZ, "depth_to_color": _XYZ}},
            "depth_intrinsics": _INTRINSICS,
            "color_intrinsics": _INTRINSICS,
        },
    }

    def __init__(self, name: str, world, mount_model: MountModel | None = None,
                 depth_intrinsics: Intrinsics = DEFAULT_DEPTH_INTRINSICS,
                 color_intrinsics: Intrinsics = DEFAULT_COLOR_INTRINSICS) -> None:
        super().__init__(name, world.clock)
        self.world = world
        self.mount_model = mount_model or MountModel()
        self._depth_K = depth_intrinsics
        self._color_K = color_intrinsics

    @classmethod
    def from_params(cls, name: str, params: dict, context: Any) -> "SimCamera":
        p = params or {}
        kw = {}
        if "depth_intrinsics" in p:
            kw["depth_intrinsics"] = Intrinsics(**p["depth_intrinsics"])
        if "color_intrinsics" in p:
            kw["color_intrinsics"] = Intrinsics(**p["color_intrinsics"])
        return cls(name, _world(cls.__name__, name, context), MountModel.from_params(p.get("mount_model")), **kw)

    @property
    def depth_intrinsics(self) -> Intrinsics:
        return self._depth_K

    @property
    def color_intrinsics(self) -> Intrinsics:
        return self._color_K

    def _frame_arrives(self, what: str) -> None:
        f = self.world.faults.active("camera", "drop_frames")
        if f is not None and f.consume(self.clock.now()):
            raise DeviceTimeout(self.name, f"{what} frame did not arrive (dropped; {f.remaining} more to drop)")

    def capture_depth(self, mount: tuple[float, float]) -> DepthFrame:
        self.require_active("capture_depth")
        self._frame_arrives("depth")
        depth = self.world.render_depth(self._depth_K)
        pan, tilt = float(mount[0]), float(mount[1])
        return DepthFrame(depth, self._depth_K, self.mount_model.T_table_depth(pan, tilt), self.clock.now(),
                          (pan, tilt))

    def capture_color(self, mount: tuple[float, float] = (0.0, 0.0)) -> ColorFrame:
        self.require_active("capture_color")
        self._frame_arrives("colour")
        img = self.world.render_color(self._color_K)
        lamps = self.world.lamps
        return ColorFrame(np.rint(img * 65535).astype(np.uint16), self._color_K,
                          self.mount_model.T_table_color(float(mount[0]), float(mount[1])), self.clock.now(),
                          (lamps.is_on(1), lamps.is_on(2)))

    def reference_color(self, light: int) -> ColorFrame:
        """Simulation only: the bare-table reference image under ``light`` at the mount's home pose.

        On a real rig the references are taken once with the table empty; the
        simulator renders them on demand so a scan can be written.
        """
        self.require_active("reference_color")
        if light not in (1, 2):
            raise CommandRefused(self.name, f"lights are 1 and 2, not {light!r}")
        img = self.world.render_reference(light, self._color_K)
        return ColorFrame(np.rint(img * 65535).astype(np.uint16), self._color_K, self.mount_model.T_table_color(),
                          self.clock.now(), (light == 1, light == 2))


class SimRobot(Robot):
    """Baxter's two arms in the world: limits from the real URDF, trajectories refused rather than clipped."""

    NEEDS_WORLD = True  # a view of the simulated world: a sim-clock run builds one for it

    PARAMS: ClassVar[dict] = {
        "type": "object", "additionalProperties": False,
        "properties": {
            "start_posture": {"type": "object", "additionalProperties": False,
                              "properties": {n: {"type": "number"} for n in ARM_JOINTS}},
        },
    }

    def __init__(self, name: str, world, start_posture: dict | None = None) -> None:
        super().__init__(name, world.clock)
        self.world = world
        if start_posture:
            limits = world.kinematics.limits
            for n, v in start_posture.items():
                j = ARM_JOINTS.index(n)
                if not limits.lower[j] <= v <= limits.upper[j]:
                    raise CommandRefused(name, f"start_posture {n} = {v} is outside [{limits.lower[j]:.3f}, "
                                               f"{limits.upper[j]:.3f}]")
            world.set_joints(start_posture)

    @classmethod
    def from_params(cls, name: str, params: dict, context: Any) -> "SimRobot":
        return cls(name, _world(cls.__name__, name, context), (params or {}).get("start_posture"))

    # lifecycle
    def on_activate(self) -> None:
        self.enable()

    def on_deactivate(self) -> None:
        self.cancel_quietly()
        self.world.arms.enabled = False

    def cancel_quietly(self) -> None:
        self.world.arms.halt(self.clock.now(), TrajectoryState.CANCELLED, "cancelled")

    def _check_estop(self) -> None:
        if self.world.estop:
            raise DeviceFault(self.name, "e-stop engaged: motion stopped")
        if self.world.robot_stopped:
            raise DeviceFault(self.name, "stopped by an e-stop (released): the operator's reset is needed first")

    # interface
    @property
    def joint_names(self) -> tuple[str, ...]:
        return ARM_JOINTS

    def joint_limits(self) -> JointLimits:
        return self.world.kinematics.limits

    def joint_state(self) -> JointState:
        arms = self.world.arms
        t = self.clock.now()
        v = np.zeros(len(ARM_JOINTS))
        tr = arms.trajectory
        if tr is not None and arms.running():
            h = 1e-3
            v = (tr.at(t + h) - tr.at(t - h)) / (2 * h)
        return JointState(ARM_JOINTS, arms.q.copy(), v, t)

    def execute(self, trajectory: JointTrajectory) -> None:
        self.require_active("execute")
        self._check_estop()
        arms = self.world.arms
        if not arms.enabled:
            raise CommandRefused(self.name, "execute refused: robot is disabled (enable() first)")
        if arms.running():
            raise CommandRefused(self.name, f"execute refused: trajectory {arms.status.message!r} is running")
        times, positions = check_trajectory(trajectory, arms.as_dict(), self.joint_limits(), self.name)
        with self.world._lock:
            arms.start(times, positions, self.clock.now(), trajectory.label)

    def poll_trajectory(self) -> TrajectoryStatus:
        self._check_estop()
        return self.world.arms.status

    def cancel(self) -> None:
        self.cancel_quietly()

    def set_gripper(self, side: str, closed: bool) -> None:
        self.require_active("set_gripper")
        if side not in SIDES:
            raise CommandRefused(self.name, f"gripper side is left or right, not {side!r}")
        self._check_estop()
        try:
            self.world.set_gripper(side, closed)
        except ValueError as e:
            raise CommandRefused(self.name, f"{side} gripper: {e}") from None

    def enable(self) -> None:
        self._check_estop()
        self.world.arms.enabled = True

    def disable(self) -> None:
        self.cancel_quietly()
        self.world.arms.enabled = False

    def estopped(self) -> bool:
        """True from an e-stop until the operator's reset (engaged, or released but not reset)."""
        return self.world.estop or self.world.robot_stopped

    def reset(self) -> None:
        """The operator's step after an e-stop release: the robot is no longer stopped, the heater returns,
        the arms are enabled. Refused while the e-stop is engaged."""
        self.require_active("reset")
        if not self.world.reset_robot():
            raise CommandRefused(self.name, "reset refused: the e-stop is still engaged (release it first)")
        self.world.arms.enabled = True
