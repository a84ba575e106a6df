"""Blending an approach into its descent (skills.control.blend): what the blended samples keep, and that any
check refusing them rules the overlap out."""

from __future__ import annotations

import numpy as np
import pytest

from skills.control.baxter_model import SOLE_FRAME
from skills.control.blend import blend_overlap, blended
from skills.control.controller import BaxterController
from skills.control.paths import TRANSIT_CLEARANCE
from skills.control.timing import time_parameterize
from skills.planning.actions import IronAction
from skills.planning.surface import ClothSurface


@pytest.fixture(scope="module")
def ctrl() -> BaxterController:
    c = BaxterController()
    c.blend = True  # off by default (docs/control.md): these tests are of the blend
    return c


def _move(q0, q1, rate=100.0, accel=(2.0, 2.0)):
    _, pos, _, _ = time_parameterize(np.stack([q0, q1]), np.full(2, 1.0), np.asarray(accel, float), rate)
    return pos


def test_blended_keeps_the_second_segment_from_the_overlap_on_and_is_k_samples_shorter():
    a = _move(np.array([0.0, 1.0]), np.array([0.5, 1.0]))  # across, then down
    b = _move(np.array([0.5, 1.0]), np.array([0.5, 0.6]))
    for k in (0, 5, 20):
        c = blended(a, b, k)
        assert len(c) == len(a) + len(b) - 1 - k
        np.testing.assert_allclose(c[len(a) - 1:], b[k:])  # the second from sample k on, unchanged
        np.testing.assert_allclose(c[:len(a) - k], a[:len(a) - k])  # the first until the overlap


def test_the_overlap_keeps_every_blended_sample_within_the_limits_and_the_check():
    a = _move(np.array([0.0, 1.0]), np.array([0.5, 1.0]))
    b = _move(np.array([0.5, 1.0]), np.array([0.5, 0.6]))
    dt, vmax, amax = 0.01, np.full(2, 1.0), np.full(2, 2.0)

    def xyz(w):
        return np.column_stack([w[:, 0], np.zeros(len(w)), w[:, 1]])

    free = blend_overlap(a, b, dt, vmax, amax, tool_xyz=xyz, speed=10.0, vertical_speed=10.0, check=lambda w: True)
    assert free > 0
    c = blended(a, b, free)
    assert np.all(np.abs(np.diff(c, axis=0)) / dt <= vmax + 1e-9)
    assert np.all(np.abs(np.diff(c, 2, axis=0)) / dt ** 2 <= amax + 1e-9)
    # a check that refuses every window: no blend; one that keeps the tool above z = 0.95: no blended sample lower
    assert blend_overlap(a, b, dt, vmax, amax, tool_xyz=xyz, speed=10.0, vertical_speed=10.0,
                         check=lambda w: False) == 0
    high = blend_overlap(a, b, dt, vmax, amax, tool_xyz=xyz, speed=10.0, vertical_speed=10.0,
                         check=lambda w: bool(w[:, 1].min() >= 0.95))
    assert 0 < high < free
    assert blended(a, b, high)[len(a) - 1 - high:len(a), 1].min() >= 0.95
    # the vertical cap: the blended tool comes down no faster than either segment alone does there (cap 0 here):
    # a tool whose height both joints lower (z = q1 - q0), the first segment moving q0, the second q1 (quicker to
    # speed up than the first slows down), the overlap that adds their speeds is cut short
    def down(w):
        return np.column_stack([w[:, 0], np.zeros(len(w)), w[:, 1] - w[:, 0]])

    b = _move(np.array([0.5, 1.0]), np.array([0.5, 0.6]), accel=(2.0, 8.0))  # q1 speeds up 4x quicker
    amax = np.array([2.0, 8.0])
    own = max(np.abs(np.diff(down(a)[:, 2])).max(), np.abs(np.diff(down(b)[:, 2])).max()) / dt
    free = blend_overlap(a, b, dt, vmax, amax, tool_xyz=down, speed=10.0, vertical_speed=10.0, check=lambda w: True)
    slow = blend_overlap(a, b, dt, vmax, amax, tool_xyz=down, speed=10.0, vertical_speed=0.0, check=lambda w: True)
    assert slow < free
    assert np.abs(np.diff(down(blended(a, b, slow))[:, 2])).max() / dt <= own * (1 + 1e-9)
    assert np.abs(np.diff(down(blended(a, b, free))[:, 2])).max() / dt > own


def _action():
    return IronAction("static", (0.1, -0.1), (0.1, -0.1), np.arctan2(0.03, 0.10), 0.01, 1.0, 0.1)


def test_a_blended_approach_keeps_the_floor_the_margin_and_the_limits_and_saves_the_overlap(ctrl, monkeypatch):
    a, home, surface = _action(), ctrl.home_configuration(), ClothSurface()
    m = ctrl.trajectory_for(a, home, surface=surface)
    monkeypatch.setattr(ctrl, "blend", False)
    plain = ctrl.trajectory_for(a, home, surface=surface)
    approach, descend = m.segment("approach"), m.segment("descend")
    k = approach.blend
    assert k > 0 and plain.segment("approach").blend == 0
    assert m.duration == pytest.approx(plain.duration - k / ctrl.rate, abs=1e-6)
    # the descent is the unblended descent from sample k on: straight down, flat, onto the planned spot
    np.testing.assert_allclose(descend.trajectory.positions, plain.segment("descend").trajectory.positions[k:],
                               atol=1e-12)
    np.testing.assert_allclose(approach.trajectory.positions[-1], descend.trajectory.positions[0])
    # the blended samples: above the transit floor, the sole's footprint the margin above the cloth
    window = approach.trajectory.positions[-k - 1:]
    z = np.array([ctrl.model.pose(SOLE_FRAME, q)[2, 3] for q in window])
    assert z.min() >= TRANSIT_CLEARANCE - 1e-9
    assert ctrl.sole_clearance.first_violation(approach.trajectory.positions, surface) is None
    # the whole motion as the robot gets it: within every joint's velocity and acceleration limit
    q = m.joined().positions
    dt = 1.0 / ctrl.rate
    assert np.all(np.abs(np.diff(q, axis=0)) / dt <= ctrl.model.velocity * (1 + 1e-9))
    assert np.all(np.abs(np.diff(q, 2, axis=0)) / dt ** 2 <= ctrl.model.acceleration * (1 + 1e-6))
    # the approach's own route (before the blend) is what it was
    assert approach.straight_in_joint_space() == plain.segment("approach").straight_in_joint_space()


def test_no_blend_where_the_blended_samples_would_come_within_the_margin_of_the_cloth(ctrl, monkeypatch):
    # the same motion, with the cloth's bound said to be higher under the end of the approach: the overlap the
    # flat cloth allowed would bring the footprint within the margin, so the blend is shorter or none
    import skills.control.controller as controller

    a, home = _action(), ctrl.home_configuration()
    flat = ctrl.trajectory_for(a, home, surface=ClothSurface())
    k = flat.segment("approach").blend
    assert k > 0
    seen = []
    real = controller.blend_overlap

    def spy(*args, check, **kw):
        def counted(w):
            seen.append(len(w))
            return check(w)
        return real(*args, check=counted, **kw)

    monkeypatch.setattr(controller, "blend_overlap", spy)
    m = ctrl.trajectory_for(a, home, surface=ClothSurface())
    assert seen and m.segment("approach").blend == k  # the check ran on the window kept
    monkeypatch.setattr(ctrl.sole_clearance, "margin", 0.025)  # as if the cloth stood 2 cm higher: a tighter check
    tighter = ctrl.trajectory_for(a, home, surface=ClothSurface())
    assert tighter.ok, tighter
    positions = tighter.segment("approach").trajectory.positions
    assert ctrl.sole_clearance.first_violation(positions, ClothSurface()) is None
    assert tighter.segment("approach").blend < k


def test_a_lift_blended_into_the_next_transit_keeps_the_checks_and_both_straight_lines(ctrl, monkeypatch):
    # blend_steps: the next approach (or the park) starts while the lift still rises; the lift is its own samples
    # up to the overlap (straight up, flat), the transit its own after it; the blended samples the transit's
    from skills.planning.actions import ParkAction

    surface, home = ClothSurface(), ctrl.home_configuration()
    first = ctrl.trajectory_for(_action(), home, surface=surface)
    park = ctrl.trajectory_for(ParkAction(ctrl.iron_arm), first.final_positions, surface=surface)
    assert ctrl.blend_steps(first, park, surface) is None  # off by default
    monkeypatch.setattr(ctrl, "blend_lifts", True)
    joined = ctrl.blend_steps(first, park, surface)
    assert joined is not None
    before, after = joined
    lift, transit = before.segments[-1], after.segments[0]
    k = lift.blend
    assert k > 0 and transit.blended_start == k
    assert before.duration + after.duration == pytest.approx(first.duration + park.duration - k / ctrl.rate, abs=1e-6)
    old_lift, old_park = first.segments[-1].trajectory.positions, park.segments[0].trajectory.positions
    np.testing.assert_allclose(lift.trajectory.positions, old_lift[:len(old_lift) - k], atol=1e-12)
    np.testing.assert_allclose(transit.trajectory.positions[k:], old_park[k:], atol=1e-12)
    np.testing.assert_allclose(transit.trajectory.positions[0], lift.trajectory.positions[-1], atol=1e-12)
    window = transit.trajectory.positions[:k + 1]
    z = np.array([ctrl.model.pose(SOLE_FRAME, q)[2, 3] for q in window])
    assert z.min() >= TRANSIT_CLEARANCE - 1e-9
    assert ctrl.sole_clearance.first_violation(window, surface) is None
    from skills.control.motions import chained
    q = chained(list(before.segments) + list(after.segments)).positions
    dt = 1.0 / ctrl.rate
    assert np.all(np.abs(np.diff(q, axis=0)) / dt <= ctrl.model.velocity * (1 + 1e-9))
    assert np.all(np.abs(np.diff(q, 2, axis=0)) / dt ** 2 <= ctrl.model.acceleration * (1 + 1e-6))
    # a check that refuses the blended samples (the cloth said to stand under them): no blend
    monkeypatch.setattr(ctrl.sole_clearance, "margin", 0.05)
    assert ctrl.blend_steps(first, park, surface) is None
