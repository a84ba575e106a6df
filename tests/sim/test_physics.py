"""The cloth rules (docs/simulation.md), each on poses given directly to ClothPhysics."""

from __future__ import annotations

import numpy as np
import pytest

from drivers.mount_model import rot_z
from drivers.rig import Rig
from drivers.sim import parse_scenario
from drivers.sim.cloth import Cloth
from drivers.sim.physics import ClothPhysics

SCENARIO = """
format: ironing-scenario/1
cloth: {size: [0.6, 0.5]}
bumps:
  - {center: [-0.15, 0.10], sigma: [0.05, 0.02], angle_deg: 0, height: 0.015}
wrinkles:
  - {p0: [0.05, 0.0], p1: [0.15, 0.0], height: 0.003, width: 0.006}    # 10 cm: under the iron
  - {p0: [0.05, -0.15], p1: [0.15, -0.15], height: 0.003, width: 0.006}  # 15 cm beside it
  - {p0: [-0.25, -0.05], p1: [0.05, -0.05], height: 0.003, width: 0.006}  # 30 cm: longer than the iron
  - {p0: [-0.15, 0.08], p1: [-0.15, 0.12], height: 0.002, width: 0.005}   # rides on the bump
"""

HIGH = np.array([0.0, 0.0, 0.3])


def _world():
    sc = parse_scenario(SCENARIO)
    cloth = Cloth.from_scenario(sc)
    return sc, cloth, ClothPhysics(cloth, sc.physics, Rig())


def _sole(x: float, y: float, depth: float, yaw: float = 0.0, thickness: float = 0.001) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = rot_z(yaw)
    T[:3, 3] = (x, y, thickness - depth)
    return T


def _hold(ph: ClothPhysics, T: np.ndarray, t0: float, t1: float, hot: bool = True, dt: float = 0.1) -> None:
    for a in np.arange(t0, t1 - 1e-9, dt):
        ph.step(a, min(a + dt, t1), T, HIGH, False, hot)


def _heights(cloth: Cloth, i: int) -> np.ndarray:
    return cloth.wrinkle_heights(cloth.wrinkles[i])


def test_static_press_removes_the_wrinkle_under_the_sole_only():
    sc, cloth, ph = _world()
    _hold(ph, _sole(0.10, 0.0, 0.005), 0.0, 5.0)
    assert _heights(cloth, 0).max() < 0.003 * np.exp(-4.5 / sc.physics.press_tau_s)
    assert np.allclose(_heights(cloth, 1), 0.003)  # 15 cm beside
    assert ph.contact.touching and ph.contact.pressed and ph.contact.depth == pytest.approx(0.005)
    # the long wrinkle at y = -0.05 is under the sole's edge only (width 13 cm: |y| <= 0.065) between x in
    # [-0.02, 0.05]: there it is removed, further along it is not -> partial removal
    h = _heights(cloth, 2)
    assert h.min() < 0.0005 and h.max() == pytest.approx(0.003)
    xs = cloth.wrinkles[2].samples()[:, 0]
    assert np.all(h[xs < -0.03] == pytest.approx(0.003))


def test_a_light_touch_or_a_cold_iron_removes_nothing():
    sc, cloth, ph = _world()
    _hold(ph, _sole(0.10, 0.0, 0.001), 0.0, 5.0)  # 1 mm: below the 3 mm threshold
    assert np.allclose(_heights(cloth, 0), 0.003) and ph.contact.touching and not ph.contact.pressed
    _hold(ph, _sole(0.10, 0.0, 0.006), 5.0, 10.0, hot=False)
    assert np.allclose(_heights(cloth, 0), 0.003)


def test_slide_removes_a_pass_factor_per_pass():
    sc, cloth, ph = _world()
    # slide along the long wrinkle's line, 4 cm/s, from x = -0.40 to 0.20 (the sole fully passes every sample)
    t = 0.0
    for x in np.arange(-0.40, 0.20, 0.002):
        ph.step(t, t + 0.05, _sole(x, -0.05, 0.005), HIGH, False, True)
        t += 0.05
    h = _heights(cloth, 2) / 0.003
    mid = h[(cloth.wrinkles[2].samples()[:, 0] > -0.2) & (cloth.wrinkles[2].samples()[:, 0] < 0.0)]
    # one pass of about one iron length under the sole -> about slide_pass_factor left
    assert np.all(mid < sc.physics.slide_pass_factor * 1.3)
    assert np.all(mid > sc.physics.slide_pass_factor * 0.6)
    assert ph.max_dwell < 1.0  # it never rested


def test_ironing_a_bump_flattens_it_and_leaves_a_crease():
    sc, cloth, ph = _world()
    n0 = len(cloth.wrinkles)
    _hold(ph, _sole(-0.15, 0.10, 0.005), 0.0, 4.0)
    assert cloth.bumps[0].height < 0.015 * 0.2
    assert len(cloth.wrinkles) == n0  # the crease appears when the iron leaves
    _hold(ph, _sole(-0.15, 0.10, -0.05), 4.0, 4.5)  # lifted
    assert len(cloth.wrinkles) == n0 + 1
    crease = cloth.wrinkles[-1]
    assert crease.origin == "crease" and crease.on_bump is None
    assert abs(crease.p1[1] - crease.p0[1]) < 1e-9  # along the bump's long axis (x)
    assert 0.002 < crease.height <= 0.005
    assert ph.contacts_on_bumps and ph.contacts_on_bumps[0]["bump"] == 0


def _pull(ph: ClothPhysics, start: np.ndarray, direction: np.ndarray, distance: float, t0: float = 0.0) -> float:
    tip = np.array([start[0], start[1], 0.01])
    ph.step(t0, t0, _sole(0.1, 0.0, -0.2), tip, True, True)  # close on the edge
    steps = 50
    for k in range(1, steps + 1):
        p = tip.copy()
        p[:2] = start + direction * distance * k / steps
        ph.step(t0 + 0.02 * (k - 1), t0 + 0.02 * k, _sole(0.1, 0.0, -0.2), p, True, True)
    ph.step(t0 + 1.0, t0 + 1.0, _sole(0.1, 0.0, -0.2), p, False, True)
    return t0 + 1.0


def test_perpendicular_pull_lowers_a_bump_much_more_than_a_parallel_one():
    # bump 0 is elongated along x: across it is y
    _, cloth_a, ph_a = _world()
    _pull(ph_a, np.array([-0.15, 0.25]), np.array([0.0, 1.0]), 0.003)  # far edge, outward along +y
    _, cloth_b, ph_b = _world()
    _pull(ph_b, np.array([-0.30, 0.10]), np.array([-1.0, 0.0]), 0.003)  # left edge, outward along -x
    h_perp, h_par = cloth_a.bumps[0].height, cloth_b.bumps[0].height
    assert h_perp < 0.015 * 0.7  # 3 mm of a 5 mm excess taken up: sqrt(0.4) of the height left
    assert h_par > 0.015 * 0.9
    assert (0.015 - h_perp) > 4 * (0.015 - h_par)
    # a pull long enough takes the bump out completely; the fold riding on it goes too
    _pull(ph_a, np.array([-0.15, 0.25]), np.array([0.0, 1.0]), 0.01, t0=2.0)
    assert cloth_a.bumps[0].height == 0.0
    assert _heights(cloth_a, 3).max() == 0.0
    # ... and no permanent wrinkle changed
    for i in (0, 1, 2):
        assert np.allclose(_heights(cloth_a, i), 0.003)


def test_pushing_or_grasping_away_from_the_edge_does_nothing():
    _, cloth, ph = _world()
    _pull(ph, np.array([-0.15, 0.25]), np.array([0.0, -1.0]), 0.01)  # towards the bump
    assert cloth.bumps[0].height == pytest.approx(0.015)
    _pull(ph, np.array([-0.15, 0.15]), np.array([0.0, 1.0]), 0.01, t0=2.0)  # 10 cm inside the edge
    assert cloth.bumps[0].height == pytest.approx(0.015)
    assert len(ph.pulls) == 1  # the push was a grasp; the inner closing was not


def test_resting_past_the_scorch_time_scorches():
    sc, cloth, ph = _world()
    _hold(ph, _sole(0.0, 0.15, 0.004), 0.0, sc.physics.scorch_time_s - 1.0)
    assert not ph.scorch_marks
    _hold(ph, _sole(0.0, 0.15, -0.05), 7.0, 8.0)  # lifted: the dwell restarts
    _hold(ph, _sole(0.0, 0.15, 0.004), 8.0, 8.0 + sc.physics.scorch_time_s + 0.5)
    assert len(ph.scorch_marks) == 1
    mark = ph.scorch_marks[0]
    assert mark["position"] == pytest.approx([0.0, 0.15]) and mark["at_s"] == pytest.approx(8.0 + sc.physics.scorch_time_s)
    assert ph.max_dwell >= sc.physics.scorch_time_s
    assert len(ph.episodes) == 2
