"""Contact only where planned: the sole's whole footprint against the cloth's bound, in planning (issue 12)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drivers.rig import Rig
from skills.control import BaxterController
from skills.control.baxter_model import SOLE_FRAME
from skills.control.poses import sole_pose
from skills.planning import BumpTarget, ClothSurface, IronAction, PlannerConfig, WrinkleTarget, plan_ironing
from skills.planning.surface import LIFT_HEIGHT, LIFT_MAX, LIFT_SPARE

RIG = Rig()


@pytest.fixture(scope="module")
def ctrl() -> BaxterController:
    c = BaxterController(RIG)
    c.prepare()
    return c


def _exact_gaps(ctrl, positions, surface):
    """The lowest corner of the sole above the cloth's bound at every sample (the check without its shortcut)."""
    return np.array([ctrl.sole_clearance.gap(q, surface)[0] for q in positions])


def test_the_footprint_not_the_centre_meets_the_cloth(ctrl):
    # the sole tilted 20 deg about its width, its centre 3 cm above the flat cloth: the centre clears the
    # 2 cm a joint-space transit keeps, its heel (12 cm behind) is 1 cm into the cloth
    q = ctrl.home_configuration()
    T = sole_pose(0.0, 0.0, 0.03, math.pi / 2)
    tilt = np.eye(4)
    tilt[:3, :3] = np.array([[math.cos(0.35), 0, math.sin(0.35)], [0, 1, 0], [-math.sin(0.35), 0, math.cos(0.35)]])
    res = ctrl.iron_ik.solve(T @ tilt, q, max_iterations=300)
    assert res.reached
    gap, _, tilt_deg = ctrl.sole_clearance.gap(res.q, ClothSurface(allowance=0.0))
    assert ctrl.model.pose(SOLE_FRAME, res.q)[2, 3] == pytest.approx(0.03, abs=1e-3)
    assert tilt_deg == pytest.approx(20.0, abs=0.5) and gap < -0.005


def test_first_violation_is_the_first_sample_within_the_margin(ctrl):
    # from home straight in joint space to that tilted, low posture: advancement checks few samples but must
    # report exactly the first one whose footprint comes within the margin
    q0 = ctrl.home_configuration()
    T = sole_pose(0.05, 0.0, 0.03, math.pi / 2)
    tilt = np.eye(4)
    tilt[:3, :3] = np.array([[math.cos(0.35), 0, math.sin(0.35)], [0, 1, 0], [-math.sin(0.35), 0, math.cos(0.35)]])
    q1 = ctrl.iron_ik.solve(T @ tilt, q0, max_iterations=300).q
    path = q0[None] + (q1 - q0)[None] * np.linspace(0.0, 1.0, 400)[:, None]
    bump = BumpTarget((0.1, -0.05), (0.04, 0.03), 0.3, 0.02, 5e-5)
    surface = ClothSurface.of([bump])
    exact = _exact_gaps(ctrl, path, surface)
    first = int(np.flatnonzero(exact < ctrl.sole_clearance.margin)[0])
    hit = ctrl.sole_clearance.first_violation(path, surface)
    assert hit is not None and hit[0] == first and hit[1] == pytest.approx(exact[first])
    assert ctrl.sole_clearance.first_violation(path[:first], surface) is None


def test_a_planned_sequence_keeps_the_whole_sole_above_the_cloth_outside_contact(ctrl):
    # bumps along the transits: every sample of every segment but the contact keeps the footprint's lowest
    # corner the margin above the bound (approach, lift, park), or flat on its way down and up
    bumps = [BumpTarget((0.0, 0.0), (0.04, 0.03), 0.0, 0.03, 2e-4), BumpTarget((-0.18, 0.15), (0.03, 0.02), 1.0, 0.02,
                                                                           8e-5)]
    surface = ClothSurface.of(bumps)
    ws = [WrinkleTarget((-0.20, -0.12), (-0.08, -0.14), 0.92), WrinkleTarget((0.12, 0.10), (0.24, 0.14), 0.85),
          WrinkleTarget((0.10, -0.18), (0.25, -0.15), 0.81)]
    plan = plan_ironing(ws, PlannerConfig.for_rig(RIG), RIG, reach=ctrl.reach, avoid=bumps)
    assert len(plan.actions) == 3, plan.rejected
    q = ctrl.home_configuration()
    for a in plan.actions:
        m = ctrl.trajectory_for(a, q, surface=surface)
        assert m.ok, m
        for s in m.segments:
            if s.sole == "clear":
                assert _exact_gaps(ctrl, s.trajectory.positions, surface).min() >= ctrl.sole_clearance.margin - 1e-9
            elif s.sole == "flat":
                tilts = [ctrl.sole_clearance.gap(p, surface)[2] for p in s.trajectory.positions[::3]]
                assert max(tilts) < 2.0
        assert all(s.contact == (s.sole in ("contact", "flat")) for s in m.segments), \
            [(s.label, s.sole) for s in m.segments]
        q = m.final_positions


def test_a_transit_into_a_tall_bump_is_refused_not_sent(ctrl):
    # a bump too tall for the lift height right where the iron must come down: the approach cannot keep the
    # margin, so the action is refused while planning, with where and why
    a = IronAction("static", (0.10, 0.0), (0.10, 0.0), math.pi / 2, 0.01, 1.0, 0.1)
    tower = ClothSurface.of([BumpTarget((0.10, 0.0), (0.03, 0.03), 0.0, 0.045, 2e-4)])
    m = ctrl.trajectory_for(a, ctrl.home_configuration(), surface=tower)
    assert not m.ok and "footprint would come within" in m.reason and m.segment in ("approach", "lift")
    assert ctrl.trajectory_for(a, ctrl.home_configuration()).ok  # over a flat cloth it is fine


def test_the_lift_is_the_least_that_clears_the_cloth_under_the_sole(ctrl, monkeypatch):
    # over flat cloth the least lift; beside a 30 mm bump the bound under the footprint plus the margin and the
    # spare, and the motion goes that high (not the 5 cm of old everywhere); over a tower no more than LIFT_MAX.
    # The plan's poses, unblended (a blended approach ends moving, into its descent: tests/control/test_blend.py)
    monkeypatch.setattr(ctrl, "blend", False)
    r, margin = ctrl.sole_clearance.radius, ctrl.sole_clearance.margin
    assert ClothSurface().lift_over((0.0, 0.1), r, margin) == LIFT_HEIGHT  # 8 mm allowance + 10 mm < 3 cm
    surface = ClothSurface.of([BumpTarget((0.0, -0.06), (0.03, 0.03), 0.0, 0.03, 2e-4)])
    beside = (0.0, 0.10)
    lift = surface.lift_over(beside, r, margin)
    assert LIFT_HEIGHT < lift < LIFT_MAX
    assert lift == pytest.approx(surface.height_near(beside, r) + margin + LIFT_SPARE)
    a = IronAction("static", beside, beside, math.pi / 2, 0.01, 1.0, 0.1)
    m = ctrl.trajectory_for(a, ctrl.home_configuration(), surface=surface)
    assert m.ok, m
    approach = m.segment("approach").trajectory
    assert ctrl.soleplate_pose(approach.positions[-1])[2, 3] == pytest.approx(lift, abs=1e-3)
    assert _exact_gaps(ctrl, approach.positions, surface).min() >= margin - 1e-9
    assert ctrl.soleplate_pose(m.final_positions)[2, 3] == pytest.approx(lift, abs=1e-3)
    tower = ClothSurface.of([BumpTarget(beside, (0.03, 0.03), 0.0, 0.045, 2e-4)])
    assert tower.lift_over(beside, r, margin) == LIFT_MAX
