"""Small pose helpers: tool poses over the table, pose errors, straight-line pose paths."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from drivers.mount_model import rot_x, rot_z


def sole_pose(x: float, y: float, z: float, yaw: float) -> np.ndarray:
    """The soleplate flat on the table plane at height ``z``: sole z up, x (V-point) at ``yaw``."""
    T = np.eye(4)
    T[:3, :3] = rot_z(yaw)
    T[:3, 3] = (x, y, z)
    return T


def gripper_down_pose(x: float, y: float, z: float, yaw: float) -> np.ndarray:
    """A gripper pointing straight down (its z axis along table -z), its x axis at ``yaw``."""
    T = np.eye(4)
    T[:3, :3] = rot_z(yaw) @ rot_x(np.pi)
    T[:3, 3] = (x, y, z)
    return T


def pose_error(T_actual: np.ndarray, T_target: np.ndarray) -> tuple[float, float]:
    """(position error in metres, rotation error in degrees) between two poses."""
    dp = float(np.linalg.norm(T_actual[:3, 3] - T_target[:3, 3]))
    R = T_actual[:3, :3].T @ T_target[:3, :3]
    angle = np.degrees(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)))
    return dp, float(angle)


def tilt_deg(T: np.ndarray) -> float:
    """Angle between the tool's z axis and the table's z axis, degrees (0 = sole flat)."""
    return float(np.degrees(np.arccos(np.clip(T[2, 2], -1.0, 1.0))))


def yaw_of(T: np.ndarray) -> float:
    """Direction of the tool's x axis projected on the table plane."""
    return float(np.arctan2(T[1, 0], T[0, 0]))


def line_path(T0: np.ndarray, T1: np.ndarray, *, step: float = 0.01, angle_step: float = 0.05) -> list[np.ndarray]:
    """Poses from ``T0`` to ``T1`` (both included): position on the straight line, rotation slerped.

    The number of intervals is chosen so that no step moves more than
    ``step`` metres or turns more than ``angle_step`` radians.
    """
    dp = np.linalg.norm(T1[:3, 3] - T0[:3, 3])
    R_rel = T0[:3, :3].T @ T1[:3, :3]
    dang = float(np.arccos(np.clip((np.trace(R_rel) - 1.0) / 2.0, -1.0, 1.0)))
    n = max(1, int(np.ceil(max(dp / step, dang / angle_step))))
    s = np.linspace(0.0, 1.0, n + 1)
    if dang < 1e-9:  # same orientation all along (slides, vertical moves): no slerp needed
        R = np.repeat(T0[None, :3, :3], n + 1, axis=0)
    else:
        rots = Rotation.from_matrix(np.stack([T0[:3, :3], T1[:3, :3]]))
        R = Slerp([0.0, 1.0], rots)(s).as_matrix()
    P = (1 - s)[:, None] * T0[:3, 3][None] + s[:, None] * T1[:3, 3][None]
    out = []
    for k in range(n + 1):
        T = np.eye(4)
        T[:3, :3] = R[k]
        T[:3, 3] = P[k]
        out.append(T)
    return out
