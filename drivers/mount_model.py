"""Kinematics of the two-axis camera mount: (pan, tilt) -> ``T_table_camera``.

The mount hangs above the table. Its pan axis is parallel to the table's x
axis and its tilt axis to the table's y axis (two orthogonal horizontal axes,
as in the paper's mount); the camera looks straight down at (0, 0) and its
optical centre sits ``pivot_to_camera`` metres below the pivot along the
optical axis, so turning the axes both rotates and translates the camera and
frames taken while both turn have parallax.

At (0, 0) the camera frame maps to the table as: camera x -> table x,
camera y -> table -y, camera z (optical axis) -> table -z.
The same model serves the simulated camera (with the true parameters) and
real cameras (with calibrated ones), so a calibration error can be simulated
by giving the two different parameters.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Camera axes expressed in the table frame at the mount's zero pose.
_R_TABLE_CAMERA0 = np.diag([1.0, -1.0, -1.0])


def rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]], dtype=float)


def rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]], dtype=float)


def rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], dtype=float)


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    return rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)


@dataclass(frozen=True)
class MountModel:
    pivot: tuple[float, float, float] = (0.0, 0.0, 0.86)
    pivot_to_camera: float = 0.06
    # Small fixed rotation of the camera in the mount (calibration), roll/pitch/yaw in radians.
    camera_rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    # Colour camera relative to the depth camera, in the depth camera frame (Kinect: ~2.5 cm baseline).
    depth_to_color: tuple[float, float, float] = (0.025, 0.0, 0.0)

    @classmethod
    def from_params(cls, params: dict | None) -> "MountModel":
        params = dict(params or {})
        return cls(
            pivot=tuple(params.pop("pivot", cls.pivot)),
            pivot_to_camera=float(params.pop("pivot_to_camera", cls.pivot_to_camera)),
            camera_rpy=tuple(params.pop("camera_rpy", cls.camera_rpy)),
            depth_to_color=tuple(params.pop("depth_to_color", cls.depth_to_color)),
        )

    def T_table_depth(self, pan: float, tilt: float) -> np.ndarray:
        """Pose of the depth camera in the table frame at the given mount angles."""
        R_axes = rot_x(pan) @ rot_y(tilt)
        R = R_axes @ _R_TABLE_CAMERA0 @ rpy_matrix(*self.camera_rpy)
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = np.asarray(self.pivot, float) + R @ np.array([0.0, 0.0, self.pivot_to_camera])
        return T

    def T_table_color(self, pan: float = 0.0, tilt: float = 0.0) -> np.ndarray:
        T_depth_color = np.eye(4)
        T_depth_color[:3, 3] = self.depth_to_color
        return self.T_table_depth(pan, tilt) @ T_depth_color


def sweep_path(n_frames: int, amplitude: float, turns: float = 2.0) -> list[tuple[float, float]]:
    """Both axes turning together: pan = A sin(phi), tilt = A cos(phi) over ``turns`` turns.

    The paper starts both motors together for two full rotations; a circle in
    (pan, tilt) keeps both axes moving, which is what gives parallax.
    """
    phis = np.linspace(0.0, 2 * np.pi * turns, n_frames, endpoint=False)
    return [(float(amplitude * np.sin(p)), float(amplitude * np.cos(p))) for p in phis]
