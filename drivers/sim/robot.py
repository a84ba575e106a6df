"""The simulated Baxter: pinocchio kinematics of the real URDF and the arm state the world integrates.

:class:`BaxterKinematics` loads ``baxter.urdf`` (example-robot-data, via
drivers/robot_model.py) with pinocchio and gives frame poses in the robot
base frame. :class:`ArmState` holds the 14 arm joints, the grippers and the
running trajectory; :func:`check_trajectory` refuses (CommandRefused, with
the joint, the sample and the limit) a trajectory that leaves a joint's
position range, exceeds its velocity limit between consecutive points (or
in given velocities), is not time-ordered, or starts away from where the arm
is. Nothing is clipped. Between points positions are interpolated linearly,
which is what the velocity check assumes.

The iron and its rest: the iron hand holds the iron until its gripper opens
with the soleplate on the rig's iron rest (:func:`on_rest`: within
``REST_TOLERANCE`` / ``REST_ANGLE_DEG`` of the rest's pose); the iron then
stays there (``ArmState.iron_on_rest``), hot and harmless, off the cloth,
until the gripper closes again with the bare hand where the sole would be
on the rest. Opening the iron hand anywhere else is refused: it would drop
the iron (:func:`iron_hand_change`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..base import JointLimits, JointTrajectory, TrajectoryState, TrajectoryStatus
from ..errors import CommandRefused, DeviceUnavailable
from ..robot_model import baxter_urdf_path

SIDES = ("left", "right")
JOINTS = ("s0", "s1", "e0", "e1", "w0", "w1", "w2")
ARM_JOINTS = tuple(f"{side}_{j}" for side in SIDES for j in JOINTS)
START_TOLERANCE = 1e-3  # rad: a trajectory's first point must be this close to the arm, if it starts at t = 0
REST_TOLERANCE = 0.01  # m: a sole this close to the iron rest's pose (and turned at most REST_ANGLE_DEG) is on it
REST_ANGLE_DEG = 5.0
# A ready posture on the default rig: the iron's sole (right hand) flat, 12 cm above (0.10, 0) in the
# table frame, its long axis along +y; the left gripper pointing down 15 cm above (-0.20, -0.10).
# Found by least squares (tests/sim/test_robot.py checks these poses).
READY_POSTURE = {
    "left_s0": -0.984, "left_s1": -1.064, "left_e0": -0.458, "left_e1": 2.366, "left_w0": 0.619,
    "left_w1": 0.379, "left_w2": 0.0,
    "right_s0": 1.126, "right_s1": -0.761, "right_e0": -0.399, "right_e1": 2.18, "right_w0": 0.99,
    "right_w1": 0.343, "right_w2": 2.237,
}


class BaxterKinematics:
    """Forward kinematics of Baxter's arms (pinocchio on the real URDF); poses in the base frame."""

    def __init__(self) -> None:
        try:
            import pinocchio as pin
        except ImportError as e:  # pragma: no cover - pinned dependency
            raise DeviceUnavailable("robot model", f"pinocchio is not importable: {e}") from None
        self._pin = pin
        self.model = pin.buildModelFromUrdf(str(baxter_urdf_path()))
        self.data = self.model.createData()
        self._q = pin.neutral(self.model)
        self._index = np.array([self.model.joints[self.model.getJointId(n)].idx_q for n in ARM_JOINTS])
        self.limits = JointLimits(
            names=ARM_JOINTS,
            lower=self.model.lowerPositionLimit[self._index].copy(),
            upper=self.model.upperPositionLimit[self._index].copy(),
            velocity=self.model.velocityLimit[self._index].copy(),
        )
        self._frames: dict[str, int] = {}

    def frame_id(self, frame: str) -> int:
        if frame not in self._frames:
            if not self.model.existFrame(frame):
                raise ValueError(f"Baxter has no frame {frame!r}")
            self._frames[frame] = self.model.getFrameId(frame)
        return self._frames[frame]

    def poses(self, q_arms: np.ndarray, frames: tuple[str, ...]) -> list[np.ndarray]:
        """4x4 poses of ``frames`` in the base frame for the 14 arm joints ``q_arms`` (ARM_JOINTS order)."""
        pin = self._pin
        self._q[self._index] = q_arms
        pin.forwardKinematics(self.model, self.data, self._q)
        out = []
        for f in frames:
            fid = self.frame_id(f)
            pin.updateFramePlacement(self.model, self.data, fid)
            out.append(self.data.oMf[fid].homogeneous.copy())
        return out


def on_rest(T_sole: np.ndarray, T_rest: np.ndarray) -> bool:
    """Whether a soleplate at ``T_sole`` lies on the rest at ``T_rest`` (both 4x4, table frame)."""
    R = T_sole[:3, :3].T @ T_rest[:3, :3]
    angle = np.degrees(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)))
    return bool(np.linalg.norm(T_sole[:3, 3] - T_rest[:3, 3]) <= REST_TOLERANCE and angle <= REST_ANGLE_DEG)


def iron_hand_change(iron_on_rest: bool, closed: bool, T_hand_sole: np.ndarray, rest) -> tuple[bool, str]:
    """What the iron hand's gripper opening or closing does: (iron on its rest afterwards, event or "").

    Raises ValueError when opening it would drop the iron (held away from the rest, or no rest)."""
    if not closed and not iron_on_rest:
        if rest is None or not on_rest(T_hand_sole, rest.T_table_sole()):
            raise ValueError("the iron hand opens only with the iron on its rest: here it would drop the hot iron")
        return True, "iron set on its rest"
    if closed and iron_on_rest and on_rest(T_hand_sole, rest.T_table_sole()):
        return False, "iron taken from its rest"
    return iron_on_rest, ""


def check_trajectory(traj: JointTrajectory, q_now: dict[str, float], limits: JointLimits,
                     device: str = "robot") -> tuple[np.ndarray, np.ndarray]:
    """Validate ``traj`` against the limits; returns (times, positions over all 14 joints) or raises CommandRefused."""
    names = tuple(traj.names)
    unknown = [n for n in names if n not in ARM_JOINTS]
    if unknown:
        raise CommandRefused(device, f"trajectory {traj.label!r}: unknown joints {unknown}; joints are {list(ARM_JOINTS)}")
    if len(set(names)) != len(names):
        raise CommandRefused(device, f"trajectory {traj.label!r}: a joint is named twice")
    times = np.asarray(traj.times, float)
    pos = np.asarray(traj.positions, float)
    if times.ndim != 1 or len(times) == 0 or pos.shape != (len(times), len(names)):
        raise CommandRefused(device, f"trajectory {traj.label!r}: positions must be ({len(times)}, {len(names)}), "
                                     f"got {pos.shape}")
    if not (np.all(np.isfinite(times)) and np.all(np.isfinite(pos))):
        raise CommandRefused(device, f"trajectory {traj.label!r}: not finite")
    if times[0] < 0 or np.any(np.diff(times) <= 0):
        raise CommandRefused(device, f"trajectory {traj.label!r}: times must start at >= 0 and increase strictly")
    col = {n: i for i, n in enumerate(ARM_JOINTS)}
    full = np.tile([q_now[n] for n in ARM_JOINTS], (len(times), 1))
    full[:, [col[n] for n in names]] = pos
    lo, hi, vmax = limits.lower, limits.upper, limits.velocity
    for j, n in enumerate(ARM_JOINTS):
        bad = np.flatnonzero((full[:, j] < lo[j] - 1e-9) | (full[:, j] > hi[j] + 1e-9))
        if len(bad):
            k = bad[0]
            raise CommandRefused(device, f"trajectory {traj.label!r}: {n} = {full[k, j]:.4f} rad at t = {times[k]:.3f} s "
                                         f"is outside its limits [{lo[j]:.4f}, {hi[j]:.4f}]")
    start = np.array([q_now[n] for n in ARM_JOINTS])
    if times[0] == 0.0:
        off = np.abs(full[0] - start)
        if off.max() > START_TOLERANCE:
            j = int(off.argmax())
            raise CommandRefused(device, f"trajectory {traj.label!r} starts at {ARM_JOINTS[j]} = {full[0, j]:.4f} rad "
                                         f"but the arm is at {start[j]:.4f} (a jump)")
        t_all, q_all = times, full
    else:  # the arm moves from where it is to the first point
        t_all, q_all = np.concatenate([[0.0], times]), np.vstack([start, full])
    speed = np.abs(np.diff(q_all, axis=0)) / np.diff(t_all)[:, None]
    over = speed > vmax[None, :] * (1 + 1e-6)
    if over.any():
        k, j = np.argwhere(over)[0]
        raise CommandRefused(device, f"trajectory {traj.label!r}: {ARM_JOINTS[j]} moves at {speed[k, j]:.3f} rad/s "
                                     f"between t = {t_all[k]:.3f} and {t_all[k + 1]:.3f} s, limit {vmax[j]:.3f}")
    if traj.velocities is not None:
        v = np.asarray(traj.velocities, float)
        if v.shape != pos.shape:
            raise CommandRefused(device, f"trajectory {traj.label!r}: velocities must match positions' shape")
        vm = vmax[[col[n] for n in names]]
        over = np.abs(v) > vm[None, :] * (1 + 1e-6)
        if over.any():
            k, j = np.argwhere(over)[0]
            raise CommandRefused(device, f"trajectory {traj.label!r}: velocity of {names[j]} {v[k, j]:.3f} rad/s "
                                         f"at t = {times[k]:.3f} s exceeds its limit {vm[j]:.3f}")
    return t_all, q_all


@dataclass
class RunningTrajectory:
    times: np.ndarray
    positions: np.ndarray  # (N, 14)
    t_start: float
    label: str

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    def at(self, t: float) -> np.ndarray:
        s = t - self.t_start
        q = np.empty(self.positions.shape[1])
        for j in range(self.positions.shape[1]):
            q[j] = np.interp(s, self.times, self.positions[:, j])
        return q


@dataclass
class ArmState:
    """The arms as the world integrates them: joints, grippers, trajectory, enable and its status."""

    q: np.ndarray = field(default_factory=lambda: np.array([READY_POSTURE[n] for n in ARM_JOINTS]))
    grippers: dict = field(default_factory=lambda: {"left": False, "right": False})  # True = closed
    enabled: bool = False
    iron_on_rest: bool = False  # the iron lies on the rig's iron rest (else the iron hand holds it)
    trajectory: RunningTrajectory | None = None
    status: TrajectoryStatus = field(default_factory=lambda: TrajectoryStatus(TrajectoryState.IDLE))
    moved_at: float = 0.0  # sim time of the last change of q or a gripper

    def as_dict(self) -> dict[str, float]:
        return {n: float(v) for n, v in zip(ARM_JOINTS, self.q)}

    def running(self) -> bool:
        return self.status.state is TrajectoryState.RUNNING

    def start(self, times: np.ndarray, positions: np.ndarray, t: float, label: str) -> None:
        self.trajectory = RunningTrajectory(times, positions, t, label)
        self.status = TrajectoryStatus(TrajectoryState.RUNNING, 0.0, float(times[-1]), label)

    def advance(self, t: float) -> None:
        """Move the joints to where the trajectory is at ``t``; mark it done at its end."""
        tr = self.trajectory
        if tr is None or not self.running():
            return
        self.q = tr.at(t)
        elapsed = t - tr.t_start
        if elapsed >= tr.duration:
            self.q = tr.positions[-1].copy()
            self.status = TrajectoryStatus(TrajectoryState.SUCCEEDED, tr.duration, tr.duration, tr.label)
            self.trajectory = None
        else:
            self.status = TrajectoryStatus(TrajectoryState.RUNNING, elapsed, tr.duration, tr.label)

    def halt(self, t: float, state: TrajectoryState, message: str) -> None:
        """Stop where the arm is now (cancel, e-stop, disable)."""
        tr = self.trajectory
        if tr is not None and self.running():
            self.q = tr.at(t)
            self.status = TrajectoryStatus(state, t - tr.t_start, tr.duration, message or tr.label)
        self.trajectory = None
