"""Time parameterisation: limits hold on the samples, ends at rest and exact, on random smooth paths."""

from __future__ import annotations

import numpy as np

from skills.control.timing import time_parameterize

VMAX = np.array([1.5, 1.5, 1.5, 1.5, 4.0, 4.0, 4.0])
AMAX = np.array([2.0, 2.0, 2.0, 2.0, 4.0, 4.0, 4.0])


def _check(times, q, waypoints, rate=100.0):
    np.testing.assert_allclose(np.diff(times), 1.0 / rate, atol=1e-12)
    np.testing.assert_allclose(q[0], waypoints[0], atol=1e-12)
    np.testing.assert_allclose(q[-1], waypoints[-1], atol=1e-12)
    v = np.diff(q, axis=0) * rate
    assert np.all(np.abs(v) <= VMAX + 1e-9)
    if len(q) > 2:
        a = np.diff(q, 2, axis=0) * rate * rate
        assert np.all(np.abs(a) <= AMAX + 1e-6)


def test_random_paths_respect_velocity_and_acceleration_limits():
    rng = np.random.default_rng(11)
    for _ in range(20):
        m = int(rng.integers(2, 40))
        steps = rng.normal(0.0, 0.03, size=(m - 1, 7)).cumsum(axis=0) * 0.2 + rng.normal(0, 0.02, size=(m - 1, 7))
        waypoints = np.vstack([np.zeros(7), np.cumsum(steps, axis=0)])
        times, q, vel, s = time_parameterize(waypoints, VMAX, AMAX, 100.0)
        _check(times, q, waypoints)
        assert np.all(np.diff(s) >= -1e-12)  # never runs backwards along the path
        assert np.all(vel[0] == 0) and np.all(vel[-1] == 0)


def test_cartesian_speed_cap_sets_the_cruise_speed():
    n = 21  # 20 cm in 1 cm steps, joints barely moving
    waypoints = np.linspace(0.0, 0.01, n)[:, None] * np.ones((1, 7))
    lengths = np.linspace(0.0, 0.2, n)
    times, q, _, s = time_parameterize(waypoints, VMAX, AMAX, 100.0, cart_lengths=lengths, cart_speed=0.1,
                                       cart_accel=1.0)
    speed = np.diff(np.interp(s, np.arange(n), lengths)) * 100.0
    assert speed.max() <= 0.1 + 1e-9
    assert 2.0 <= times[-1] <= 2.3  # 2 s at 0.1 m/s plus the ramps at 1 m/s^2


def test_a_single_waypoint_is_a_single_sample():
    times, q, vel, _ = time_parameterize(np.ones((1, 7)), VMAX, AMAX, 100.0)
    assert times.tolist() == [0.0] and q.shape == (1, 7) and not vel.any()


def test_a_path_that_barely_bends_gets_nearly_all_of_the_acceleration_limit():
    # a 10 cm-like Cartesian line (a vertical descent) bends a little in joint space: its bends need a few per
    # cent of the limit at its speed caps, so it is timed like the straight joint-space line of the same span
    # (a fixed 20% kept for the bends made it 1/sqrt(0.8) = 12% slower)
    n = 6
    straight = np.zeros((n, 7))
    straight[:, 0] = np.linspace(0.0, 0.1, n)
    straight[:, 1] = np.linspace(0.0, -0.05, n)
    bent = straight.copy()
    bent[:, 2] = 0.0005 * np.sin(np.linspace(0.0, np.pi, n))
    t_straight = time_parameterize(straight, VMAX, AMAX, 100.0)[0][-1]
    times, q, _, _ = time_parameterize(bent, VMAX, AMAX, 100.0)
    _check(times, q, bent)
    assert times[-1] <= 1.05 * t_straight


def test_a_sharp_bend_is_still_slowed_down_near_it():
    corner = np.array([[0.0] * 7, [0.1] + [0.0] * 6, [0.1, 0.1] + [0.0] * 5])
    corner = np.vstack([np.linspace(corner[0], corner[1], 6)[:-1], np.linspace(corner[1], corner[2], 6)])
    times, q, _, _ = time_parameterize(corner, VMAX, AMAX, 100.0)
    _check(times, q, corner)



def test_the_speed_changes_are_bounded_along_the_path_not_by_its_steepest_interval():
    # one straight joint-space line, its first half in 40 waypoint intervals and its second in 4: bounding
    # the path parameter's acceleration by the steepest interval everywhere crawled along the first half
    # (4.83 s against 1.30 s for the same line in one interval); bounded where it applies, 3.13 s
    w = np.concatenate([np.linspace(0.0, 0.4, 41), np.linspace(0.4, 0.8, 5)[1:]])[:, None] * np.ones((1, 7))
    times, q, _, _ = time_parameterize(w, VMAX, AMAX, 100.0)
    _check(times, q, w)
    t_line = time_parameterize(np.array([[0.0] * 7, [0.8] * 7]), VMAX, AMAX, 100.0)[0][-1]
    assert times[-1] <= 2.6 * t_line, (times[-1], t_line)
