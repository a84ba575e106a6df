import numpy as np
import pytest

from drivers.mount_model import MountModel, sweep_path


def test_zero_pose_looks_straight_down_from_below_the_pivot():
    model = MountModel(pivot=(0.0, 0.0, 0.9), pivot_to_camera=0.05)
    T = model.T_table_depth(0.0, 0.0)
    assert np.allclose(T[:3, 3], [0.0, 0.0, 0.85])
    assert np.allclose(T[:3, 2], [0.0, 0.0, -1.0])  # optical axis down
    assert np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3))
    assert np.linalg.det(T[:3, :3]) == pytest.approx(1.0)


def test_turning_both_axes_translates_the_optical_centre():
    model = MountModel(pivot_to_camera=0.06)
    centres = np.array([model.T_table_depth(p, t)[:3, 3] for p, t in sweep_path(12, 0.15)])
    spread = np.ptp(centres[:, :2], axis=0)
    assert (spread > 0.01).all()  # parallax in both x and y
    rays = [model.T_table_depth(p, t)[:3, 2] for p, t in sweep_path(12, 0.15)]
    assert all(r[2] < -0.9 for r in rays)  # still looking at the table


def test_color_camera_is_offset_by_the_baseline():
    model = MountModel(depth_to_color=(0.025, 0.0, 0.0))
    d = model.T_table_depth(0, 0)
    c = model.T_table_color(0, 0)
    assert np.linalg.norm(c[:3, 3] - d[:3, 3]) == pytest.approx(0.025)


def test_sweep_keeps_both_axes_moving():
    path = np.array(sweep_path(16, 0.1, turns=2))
    assert path.shape == (16, 2)
    assert np.abs(path).max() <= 0.1 + 1e-12
    assert len(set(np.sign(np.diff(path[:, 0])))) > 1 and len(set(np.sign(np.diff(path[:, 1])))) > 1
