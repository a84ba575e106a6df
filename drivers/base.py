"""The driver interfaces: one small class per role.

Skills use only these classes (and the data types here), never a concrete
driver. Every command checks :meth:`Device.require_active` first, raises
:class:`~drivers.errors.DeviceTimeout` / :class:`~drivers.errors.DeviceFault`
/ :class:`~drivers.errors.DeviceUnavailable` naming the device, and refuses
(:class:`~drivers.errors.CommandRefused`) what breaks a limit instead of
clipping it.

Motion commands are asynchronous so that a behaviour can start them in one
tick and poll them in later ones (``start_move`` / ``poll``,
``execute`` / ``poll_trajectory``); ``move_to`` and ``wait`` are blocking
conveniences built on them and on the device's clock.
"""

from __future__ import annotations

import abc
import enum
from dataclasses import dataclass, field
from typing import ClassVar, Sequence

import numpy as np

from .errors import DeviceTimeout, DeviceUnavailable, ShutdownError
from .lifecycle import Device, State

ROLES = ("mount", "lights", "camera", "robot")


# ---------------------------------------------------------------- data types
@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics (OpenCV convention, undistorted)."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def as_dict(self) -> dict:
        return {"width": self.width, "height": self.height, "fx": self.fx,
                "fy": self.fy, "cx": self.cx, "cy": self.cy}


@dataclass(frozen=True)
class DepthFrame:
    """One depth image: metres along the optical axis, 0 where there is no reading."""

    depth: np.ndarray  # (H, W) float32
    intrinsics: Intrinsics
    T_table_camera: np.ndarray  # (4, 4): camera frame -> table frame
    stamp: float
    mount: tuple[float, float] | None = None  # (pan, tilt) the pose was computed from


@dataclass(frozen=True)
class ColorFrame:
    """One image of the colour camera: (H, W) gray or (H, W, 3) BGR, uint8 or uint16."""

    image: np.ndarray
    intrinsics: Intrinsics
    T_table_camera: np.ndarray
    stamp: float
    lights: tuple[bool, bool] = (False, False)  # which lights were on when it was taken


@dataclass(frozen=True)
class MountState:
    pan: float
    tilt: float
    moving: bool
    fault: str | None = None


@dataclass(frozen=True)
class JointLimits:
    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray | None = None


@dataclass(frozen=True)
class JointState:
    names: tuple[str, ...]
    positions: np.ndarray
    velocities: np.ndarray
    stamp: float


@dataclass(frozen=True)
class JointTrajectory:
    """Time-stamped joint positions: ``times`` (N,) seconds from start, ``positions`` (N, J)."""

    names: tuple[str, ...]
    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray | None = None
    label: str = ""  # what the motion is for, in logs ("iron 2: slide")

    @property
    def duration(self) -> float:
        return float(self.times[-1]) if len(self.times) else 0.0


class TrajectoryState(enum.Enum):
    IDLE = "idle"
    RUNNING = "running"
    SUCCEEDED = "succeeded"
    CANCELLED = "cancelled"
    FAILED = "failed"


@dataclass(frozen=True)
class TrajectoryStatus:
    state: TrajectoryState
    elapsed: float = 0.0
    duration: float = 0.0
    message: str = ""


# ---------------------------------------------------------------- interfaces
class Mount(Device, abc.ABC):
    """The two-axis (pan, tilt) camera mount. Angles in radians."""

    role: ClassVar[str] = "mount"
    axes: ClassVar[tuple[str, str]] = ("pan", "tilt")
    poll_period: float = 0.01

    @abc.abstractmethod
    def start_move(self, pan: float, tilt: float, timeout: float) -> None:
        """Start moving both axes together; refuse angles outside the soft limits."""

    @abc.abstractmethod
    def start_home(self, timeout: float) -> None:
        """Start homing both axes."""

    @abc.abstractmethod
    def poll(self) -> MountState:
        """Current state. Raises DeviceTimeout once a move outlives its timeout, DeviceFault on a drive fault."""

    @abc.abstractmethod
    def positions(self) -> tuple[float, float]:
        """Measured (pan, tilt)."""

    @abc.abstractmethod
    def reset_fault(self) -> None:
        """Try to clear a drive fault (once); raises DeviceFault if it stays."""

    def move_to(self, pan: float, tilt: float, timeout: float) -> MountState:
        """Blocking: move and wait on the device clock until both axes are there."""
        self.start_move(pan, tilt, timeout)
        return self._wait_settled()

    def home(self, timeout: float) -> MountState:
        self.start_home(timeout)
        return self._wait_settled()

    def _wait_settled(self) -> MountState:
        while True:
            state = self.poll()  # raises on timeout or fault
            if not state.moving:
                return state
            self.clock.sleep(self.poll_period)


class Lights(Device, abc.ABC):
    """The two lamps on adjacent sides of the table, numbered 1 and 2."""

    role: ClassVar[str] = "lights"
    count: ClassVar[int] = 2

    @abc.abstractmethod
    def set(self, light: int, on: bool) -> None:
        """Switch one lamp and confirm it by reading the output back (DeviceFault if it does not follow)."""

    @abc.abstractmethod
    def states(self) -> tuple[bool, bool]:
        """Read back (light 1 on, light 2 on)."""

    def only(self, light: int | None) -> None:
        """Exactly ``light`` on (None: all off)."""
        for i in range(1, self.count + 1):
            if i != light:
                self.set(i, False)
        if light is not None:
            self.set(light, True)


class Camera(Device, abc.ABC):
    """An RGB-D camera on the mount.

    The depth camera's pose follows the mount: callers pass the mount angles
    they measured, and the driver turns them into ``T_table_camera`` through
    its calibrated mount model. The colour camera is used at the mount's home
    pose unless angles are given.
    """

    role: ClassVar[str] = "camera"

    @property
    @abc.abstractmethod
    def depth_intrinsics(self) -> Intrinsics: ...

    @property
    @abc.abstractmethod
    def color_intrinsics(self) -> Intrinsics: ...

    @abc.abstractmethod
    def capture_depth(self, mount: tuple[float, float]) -> DepthFrame:
        """One depth frame; DeviceTimeout if the frame does not come (a dropped frame)."""

    @abc.abstractmethod
    def capture_color(self, mount: tuple[float, float] = (0.0, 0.0)) -> ColorFrame:
        """One colour image under the lights as they are now."""

    def reference_color(self, light: int) -> ColorFrame:
        """The bare table under ``light`` alone, from the camera's calibration (the paper's I_ref).

        Drivers that hold reference images override this; the default has none.
        """
        raise DeviceUnavailable(self.name, f"no reference image for light {light}: "
                                           "give the camera driver its reference images")


class Robot(Device, abc.ABC):
    """A position-controlled robot with grippers (Baxter: arms ``left`` and ``right``)."""

    role: ClassVar[str] = "robot"
    poll_period: float = 0.01

    @property
    @abc.abstractmethod
    def joint_names(self) -> tuple[str, ...]: ...

    @abc.abstractmethod
    def joint_limits(self) -> JointLimits: ...

    @abc.abstractmethod
    def joint_state(self) -> JointState: ...

    @abc.abstractmethod
    def execute(self, trajectory: JointTrajectory) -> None:
        """Start a trajectory. Refused (CommandRefused) if it leaves the joint or velocity limits, or one is running."""

    @abc.abstractmethod
    def poll_trajectory(self) -> TrajectoryStatus:
        """State of the current or last trajectory; DeviceFault on e-stop, DeviceTimeout on a lost link."""

    @abc.abstractmethod
    def cancel(self) -> None:
        """Stop the current trajectory where it is (holding position)."""

    @abc.abstractmethod
    def set_gripper(self, side: str, closed: bool) -> None: ...

    @abc.abstractmethod
    def enable(self) -> None: ...

    @abc.abstractmethod
    def disable(self) -> None: ...

    @abc.abstractmethod
    def estopped(self) -> bool:
        """True while the e-stop is engaged."""

    def reset(self) -> None:
        """The operator's step after an e-stop has been released: clear the robot's stopped state, then enable.

        Baxter stays stopped after a release until ``/robot/set_super_reset``
        is sent; other robots have their own reset. The executive never calls
        this by itself: only an explicit operator command does (the CLI's and
        the debugger's reset, docs/mission.md). Refused (CommandRefused) while the
        e-stop is still engaged. Drivers without a reset refuse it.
        """
        from .errors import CommandRefused

        raise CommandRefused(self.name, "this robot driver has no reset after an e-stop")

    def wait(self, timeout: float | None = None) -> TrajectoryStatus:
        """Blocking: poll on the device clock until the trajectory ends."""
        start = self.clock.now()
        while True:
            status = self.poll_trajectory()
            if status.state is not TrajectoryState.RUNNING:
                return status
            if timeout is not None and self.clock.now() - start > timeout:
                self.cancel()
                raise DeviceTimeout(self.name, f"trajectory {status.message or ''} not done after {timeout:.1f} s")
            self.clock.sleep(self.poll_period)


@dataclass
class DriverSet:
    """The drivers of one rig, handed to every behaviour by ``tree.setup(drivers=...)``."""

    mount: Mount | None = None
    lights: Lights | None = None
    camera: Camera | None = None
    robot: Robot | None = None
    clock: object | None = None
    world: object | None = None  # the simulated world, for ground-truth reports only; None on hardware
    extra: dict = field(default_factory=dict)

    def devices(self) -> Sequence[Device]:
        return [d for d in (self.mount, self.lights, self.camera, self.robot) if d is not None]

    def bring_up(self) -> None:
        for d in self.devices():
            d.bring_up()

    def shutdown(self) -> None:
        """Shut every device down, in reverse order; every device is tried, whatever the others did.

        Raises :class:`~drivers.errors.ShutdownError` listing each device that
        failed with its error (``errors``: (device name, exception) pairs).
        """
        errors = []
        for d in reversed(self.devices()):
            try:
                d.shutdown()
            except Exception as e:  # keep shutting the others down
                errors.append((d.name, e))
        if errors:
            raise ShutdownError(errors)

    def stop_motion(self) -> list[tuple[str, Exception]]:
        """After an e-stop: no device may move or switch again until the operator's reset.

        The mount and the lights are deactivated: their ``on_deactivate``
        stops the axes and switches the lamps off, and every later command is
        refused (:meth:`Device.require_active`). The robot's own e-stop has
        stopped it; its trajectory is cancelled and it stays ACTIVE so that
        its state can be read and the operator can reset it
        (:meth:`Robot.reset`). The camera moves nothing and is left alone.
        Returns (device name, error) for every step that failed; never raises.
        """
        failed = []
        for d in (self.mount, self.lights):
            if d is not None and d.state is State.ACTIVE:
                try:
                    d.deactivate()
                except Exception as e:
                    failed.append((d.name, e))
        if self.robot is not None:
            try:
                self.robot.cancel()
            except Exception as e:
                failed.append((self.robot.name, e))
        return failed
