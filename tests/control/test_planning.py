"""Planner rules: static/slide choice, splitting, yaw and V-point, ordering, checks, pulls, inputs."""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest

from drivers.rig import Rig
from skills.planning import (AnalysisError, BumpTarget, PlannerConfig, ReachCheck, WrinkleTarget, excess_length,
                             plan_ironing, plan_pulls, split_wrinkle)
from skills.planning import ordering
from skills.planning.iteration import ironings_tried

RIG = Rig()
CFG = PlannerConfig.for_rig(RIG)
L = RIG.iron.length


def test_static_below_70_percent_and_slide_at_it():
    short = WrinkleTarget((0.0, 0.0), (0.7 * L - 1e-4, 0.0), 0.9)
    at = WrinkleTarget((0.0, 0.0), (0.7 * L + 1e-4, 0.0), 0.9)
    assert plan_ironing([short], CFG, RIG).actions[0].kind == "static"
    assert plan_ironing([at], CFG, RIG).actions[0].kind == "slide"


def test_static_press_is_at_the_midpoint_with_the_v_away_from_the_robot():
    a = plan_ironing([WrinkleTarget((0.05, -0.02), (0.05, 0.08), 0.9)], CFG, RIG).actions[0]
    assert a.start == a.end == pytest.approx((0.05, 0.03))
    assert math.cos(a.yaw - RIG.robot_base_yaw) > 0.99  # along the wrinkle (y), V-point away from the robot


def test_split_only_beyond_twice_the_iron():
    assert len(split_wrinkle(WrinkleTarget((0, 0), (2 * L - 1e-4, 0)), 2 * L)) == 1
    pieces = split_wrinkle(WrinkleTarget((-0.28, 0.0), (-0.28 + 2 * L + 1e-3, 0.0)), 2 * L)
    assert len(pieces) == 2
    assert pieces[0][1] == pytest.approx(pieces[1][0])
    assert all(math.dist(p, q) <= 2 * L for p, q in pieces)
    area = {"min": [-0.6, -0.3], "max": [0.6, 0.3]}
    plan = plan_ironing([WrinkleTarget((-0.5, 0.0), (0.5, 0.0), 0.9)], CFG, RIG, work_area=area)
    assert len(plan.actions) == math.ceil(1.0 / (2 * L))
    assert sorted(a.piece for a in plan.actions) == list(range(len(plan.actions)))


@pytest.mark.parametrize("angle", [0.0, 0.7, 2.0, -2.5])
def test_slide_yaw_points_along_the_motion(angle):
    p0 = (0.0, 0.0)
    p1 = (0.2 * math.cos(angle), 0.2 * math.sin(angle))
    a = plan_ironing([WrinkleTarget(p0, p1, 0.9)], CFG, RIG, work_area={"min": [-1, -1], "max": [1, 1]}).actions[0]
    assert a.kind == "slide"
    motion = np.subtract(a.end, a.start)
    v_point = np.array([math.cos(a.yaw), math.sin(a.yaw)])
    assert motion @ v_point == pytest.approx(np.linalg.norm(motion))  # the V leads


def test_greedy_follows_the_papers_rule():
    # Most probable first (w1), then the nearest free end point each time.
    ws = [WrinkleTarget((0.20, 0.0), (0.20, 0.20), 0.6),
          WrinkleTarget((-0.25, 0.0), (-0.25, 0.20), 0.95),
          WrinkleTarget((-0.05, 0.22), (0.05, 0.22), 0.7),
          WrinkleTarget((-0.20, -0.20), (0.0, -0.20), 0.8)]
    plan = plan_ironing(ws, CFG, RIG, order="greedy")
    assert [a.wrinkle for a in plan.actions] == [1, 2, 0, 3]
    assert plan.actions[0].target[0] == (-0.25, 0.0)  # no start point: the first runs p0 -> p1
    assert plan.actions[2].target[0] == (0.20, 0.20)  # entered at its nearer end


def _brute(options, start):
    n = len(options)
    return min(ordering.travel(list(zip(p, d)), options, start)
               for p in itertools.permutations(range(n))
               for d in itertools.product(*[range(len(options[i])) for i in p]))


def test_optimiser_is_exact_on_small_sets_and_never_worse_than_greedy():
    rng = np.random.default_rng(3)
    for _ in range(25):
        n = int(rng.integers(1, 6))
        ws = [WrinkleTarget(tuple(rng.uniform(-0.25, 0.25, 2)), tuple(rng.uniform(-0.2, 0.2, 2)),
                            float(rng.uniform(0.5, 1.0))) for _ in range(n)]
        start = tuple(rng.uniform(-0.3, 0.3, 2)) if rng.random() < 0.5 else None
        opt = plan_ironing(ws, CFG, RIG, start=start)
        options = [[(a.start, a.end)] + ([(a.end, a.start)] if a.kind == "slide" else []) for a in opt.actions]
        assert opt.travel == pytest.approx(_brute(options, start), abs=1e-9)
        assert opt.travel <= opt.greedy_travel + 1e-12
        assert opt.ratio_to_optimal == pytest.approx(1.0)
        assert opt.greedy_ratio >= 1.0 - 1e-12


def test_local_search_beyond_the_exact_limit_is_not_worse_than_greedy():
    rng = np.random.default_rng(5)
    ws = [WrinkleTarget(tuple(rng.uniform(-0.25, 0.25, 2)), tuple(rng.uniform(-0.25, 0.25, 2)), 0.9)
          for _ in range(ordering.EXACT_LIMIT + 3)]
    plan = plan_ironing(ws, CFG, RIG, work_area={"min": [-1, -1], "max": [1, 1]})
    assert not plan.exact and plan.optimal_travel is None and plan.ratio_to_optimal is None
    assert plan.travel <= plan.greedy_travel + 1e-12
    assert sorted((a.wrinkle, a.piece) for a in plan.actions) == sorted(
        set((a.wrinkle, a.piece) for a in plan.actions))


def test_rejections_carry_reasons_and_nothing_is_clipped():
    ws = [WrinkleTarget((0.0, 0.0), (0.1, 0.0), 0.3),  # below threshold
          WrinkleTarget((0.25, 0.0), (0.45, 0.0), 0.9),  # leaves the work area
          WrinkleTarget((-0.1, 0.1), (0.1, 0.1), 0.9)]
    plan = plan_ironing(ws, CFG, RIG)
    assert [a.wrinkle for a in plan.actions] == [2]
    reasons = {r.what: r.reason for r in plan.rejected}
    assert "threshold" in reasons["wrinkle 0"]
    assert "outside the work area" in reasons["wrinkle 1"]


class _HalfTable:
    """A fake reach model: the iron reaches x <= 0.1 only, and only with the V-point towards -x or +y."""

    def check_iron(self, xy, yaw, z=0.0):
        ok = xy[0] <= 0.1 + 1e-9 and (math.cos(yaw) < 0.5)
        return ReachCheck(ok, 0.0 if ok else 0.05, 0.0)

    def check_grasp(self, xy, yaw, z=0.0, arm=None):
        ok = xy[1] < 0.0
        return ReachCheck(ok, 0.0 if ok else 0.05, 0.0)


def test_reach_decides_direction_and_rejects_with_reason():
    ws = [WrinkleTarget((-0.2, 0.0), (0.0, 0.0), 0.9),  # only the -x direction is reachable
          WrinkleTarget((0.0, 0.1), (0.25, 0.1), 0.9)]  # its far end is out of reach
    plan = plan_ironing(ws, CFG, RIG, reach=_HalfTable())
    assert len(plan.actions) == 1
    a = plan.actions[0]
    assert a.target == ((0.0, 0.0), (-0.2, 0.0)) and math.cos(a.yaw) == pytest.approx(-1.0)
    # the overrun is shortened where the reach (x <= 0.1) and the work area end, the piece is kept
    assert a.start == pytest.approx((0.09, 0.0)) and a.end == pytest.approx((RIG.work_area_min[0], 0.0))
    assert plan.rejected[0].what == "wrinkle 1" and "cannot reach" in plan.rejected[0].reason


def test_press_depth_and_times_are_bounded():
    with pytest.raises(ValueError, match="press_depth"):
        PlannerConfig(press_depth=0.02)
    with pytest.raises(ValueError, match="slide_speed"):
        PlannerConfig(slide_speed=0.0)


def test_from_analysis_reads_the_spec_and_names_bad_keys():
    analysis = {"format": "ironing-analysis/1", "clear": False, "threshold": 0.5, "extra": 1,
                "bumps": [{"center": [0.1, 0.0], "axes": [0.04, 0.02], "angle": 0.5, "height": 0.01,
                           "volume": 5e-5}],
                "wrinkles": [{"p0": [0.0, 0.0], "p1": [0.1, 0.0], "probability": 0.8, "R": 0.9, "Q": 0.9,
                              "length": 0.1}]}
    assert WrinkleTarget.from_analysis(analysis) == [WrinkleTarget((0.0, 0.0), (0.1, 0.0), 0.8)]
    assert BumpTarget.from_analysis(analysis)[0].axes == (0.04, 0.02)
    bad = dict(analysis, wrinkles=[{"p0": [0.0], "p1": [0.1, 0.0], "probability": 0.8}])
    with pytest.raises(AnalysisError, match=r"wrinkles\[0\]\.p0"):
        WrinkleTarget.from_analysis(bad)
    with pytest.raises(AnalysisError, match="format"):
        BumpTarget.from_analysis({"format": "other"})


def test_config_follows_the_analysis_thresholds():
    from perception.thresholds import Thresholds

    cfg = PlannerConfig.for_analysis({"format": "ironing-analysis/1", "threshold": 0.7, "pull_height": 0.008}, RIG)
    assert cfg.thresholds == Thresholds(0.7, 0.008, 0.0) and cfg.iron_length == RIG.iron.length
    assert not cfg.pulls(0.008, 1.0) and cfg.pulls(0.0081, 0.0)
    vol = PlannerConfig.for_analysis({"format": "ironing-analysis/1", "pull_volume": 5e-5}, RIG)
    assert vol.pulls(0.001, 6e-5) and not vol.pulls(0.001, 4e-5)  # the volume rule the analysis' clear flag uses
    # a 4 mm, 60 cm^3 bump with pull_volume set: the planner pulls what keeps the analysis from being clear
    flat = BumpTarget((0.0, 0.0), (0.06, 0.05), 0.0, 0.004, 6e-5)
    assert [a.bump for a in plan_pulls([flat], None, vol, RIG).actions] == [0]
    with pytest.raises(ValueError, match="iron_probability"):
        Thresholds(1.5)
    with pytest.raises(AnalysisError, match="threshold"):
        PlannerConfig.for_analysis({"format": "ironing-analysis/1", "threshold": "high"}, RIG)


def test_excess_length_matches_the_small_slope_approximation():
    h, s = 0.004, 0.03
    approx = h * h * math.sqrt(math.pi) / (4 * s)  # integral of z'^2 / 2
    assert excess_length(h, s) == pytest.approx(approx, rel=0.05)
    assert excess_length(0.0, s) == pytest.approx(0.0, abs=1e-12)


def test_pull_grasps_the_edge_across_the_long_axis_and_pulls_outward():
    # Long axis along x at the centre-right: pull along y, to the nearer edge (+y).
    b = BumpTarget((0.1, 0.1), (0.05, 0.02), 0.0, 0.015, 1e-4)
    plan = plan_pulls([b], {"min": [-0.3, -0.25], "max": [0.3, 0.25]}, CFG, RIG)
    a = plan.actions[0]
    assert a.direction == pytest.approx((0.0, 1.0))
    assert a.grasp == pytest.approx((0.1, 0.25 - CFG.grasp_inset))
    assert a.excess == pytest.approx(excess_length(0.015, 0.02))
    assert a.distance == pytest.approx(a.excess + CFG.pull_extra)  # 4.8 mm excess: the 5 mm minimum wins
    assert a.arm == RIG.pull_arm
    # Rotated 90 deg (long axis along y): pull along x towards +x (nearer edge).
    b2 = BumpTarget((0.2, 0.0), (0.05, 0.02), math.pi / 2, 0.015, 1e-4)
    a2 = plan_pulls([b2], None, CFG, RIG).actions[0]
    assert a2.direction == pytest.approx((1.0, 0.0), abs=1e-12)
    assert a2.grasp[0] == pytest.approx(0.3 - CFG.grasp_inset)


def test_small_bumps_and_unreachable_pulls_are_rejected_with_reasons():
    small = BumpTarget((0.0, 0.0), (0.03, 0.02), 0.0, 0.002, 1e-6)
    far = BumpTarget((0.0, 0.15), (0.05, 0.02), 0.0, 0.015, 1e-4)  # both sides along y; +y unreachable
    plan = plan_pulls([small, far], None, CFG, RIG, reach=_HalfTable())
    assert [r.what for r in plan.rejected] == ["bump 0"]
    assert plan.actions[0].direction == pytest.approx((0.0, -1.0))  # the far side, because +y is out of reach


def test_pull_order_puts_the_pull_that_would_undo_another_first():
    # c's pull runs along +x across a (a lies in c's corridor, opposed to a's pull towards -x),
    # so c must be pulled before a even though a is the larger bump.
    a = BumpTarget((-0.22, 0.0), (0.06, 0.02), math.pi / 2, 0.015, 9e-5)  # nearer the -x edge: pulls to -x
    c = BumpTarget((0.02, 0.0), (0.05, 0.02), math.pi / 2, 0.012, 5e-5)  # on the right half: pulls to +x
    plan = plan_pulls([a, c], {"min": [-0.3, -0.25], "max": [0.3, 0.25]}, CFG, RIG)
    dirs = {p.bump: p.direction for p in plan.actions}
    assert dirs[0] == pytest.approx((-1.0, 0.0), abs=1e-12) and dirs[1] == pytest.approx((1.0, 0.0), abs=1e-12)
    # neither corridor holds the other bump here: larger first
    assert [p.bump for p in plan.actions] == [0, 1]
    # a between c and the -x edge: a's pull towards the nearer -x edge would drag c's cloth, so a
    # takes the side whose corridor crosses no other bump (+x), and the two pulls do not undo each other.
    a2 = BumpTarget((-0.10, 0.0), (0.06, 0.02), math.pi / 2, 0.015, 9e-5)
    c2 = BumpTarget((-0.25, 0.0), (0.05, 0.02), math.pi / 2, 0.012, 5e-5)
    plan2 = plan_pulls([a2, c2], {"min": [-0.3, -0.25], "max": [0.6, 0.25]}, CFG, RIG)
    d2 = {p.bump: p.direction for p in plan2.actions}
    assert d2[0][0] > 0.7 and d2[1] == pytest.approx((-1.0, 0.0), abs=1e-12)  # a pulls away from c, c to -x


def test_plans_serialise_to_json():
    import json

    plan = plan_ironing([WrinkleTarget((0.0, 0.0), (0.2, 0.0), 0.9), WrinkleTarget((0, 0), (0.1, 0), 0.1)], CFG, RIG)
    back = json.loads(json.dumps(plan.as_dict()))
    assert back["actions"][0]["kind"] == "slide" and back["actions"][0]["covers"] == [[0.0, 0.0], [0.2, 0.0]]
    assert back["rejected"][0]["what"] == "wrinkle 1"
    pulls = plan_pulls([BumpTarget((0.1, 0.1), (0.05, 0.02), 0.0, 0.015, 1e-4)], None, CFG, RIG)
    assert json.loads(json.dumps(pulls.as_dict()))["actions"][0]["type"] == "pull"


def test_pull_order_respects_undo_constraints_and_breaks_cycles():
    from skills.planning.actions import PullAction
    from skills.planning.pulls import PullOption, _order

    def option(k, grasp, u, corridor):
        return PullOption(PullAction("left", k, grasp, u, 0.01, 0.01), np.array(u), corridor, 0.0)

    # b1 lies in b0's corridor and the pulls are opposed: b0 must come first although b1 is larger.
    bumps = [BumpTarget((0.0, 0.0), (0.05, 0.02), math.pi / 2, 0.01, 1e-5),
             BumpTarget((0.1, 0.0), (0.05, 0.02), math.pi / 2, 0.01, 9e-5),
             BumpTarget((0.0, 0.2), (0.05, 0.02), math.pi / 2, 0.01, 2e-6)]
    chosen = {0: option(0, (0.28, 0.0), (1.0, 0.0), 0.3), 1: option(1, (-0.28, 0.0), (-1.0, 0.0), 0.4)}
    rejected = []
    assert _order(bumps, {0: chosen[0]}, rejected) == [0]
    one_way = {0: chosen[0], 1: option(1, (0.05, 0.0), (-1.0, 0.0), 0.05)}  # b1's short corridor misses b0
    assert _order(bumps, one_way, []) == [0, 1]
    assert _order(bumps, chosen, rejected) == [1]  # each corridor holds the other: a cycle, the smaller goes
    assert rejected and rejected[-1].what == "bump 0" and "undo" in rejected[-1].reason
    assert rejected[-1].check == "order"
    # a smaller bump off the cycle is not the one dropped (the cycle's smallest is)
    free = {**chosen, 2: option(2, (0.0, 0.23), (0.0, 1.0), 0.03)}
    dropped = []
    assert sorted(_order(bumps, free, dropped)) == [1, 2] and [r.what for r in dropped] == ["bump 0"]


def test_every_wrinkle_is_either_planned_or_rejected_with_a_reason():
    from hypothesis import given, settings
    from hypothesis import strategies as st

    coord = st.floats(-0.6, 0.6, allow_nan=False)
    wrinkle = st.builds(WrinkleTarget, st.tuples(coord, coord), st.tuples(coord, coord), st.floats(0.0, 1.0))

    @settings(max_examples=60, deadline=None, derandomize=True)
    @given(st.lists(wrinkle, max_size=8), st.sampled_from(["optimal", "greedy"]))
    def check(ws, order):
        plan = plan_ironing(ws, CFG, RIG, order=order)
        planned = {a.wrinkle for a in plan.actions} | {k for a in plan.actions for k in a.also}
        dropped = {int(r.what.split()[1]) for r in plan.rejected}
        assert planned | dropped == set(range(len(ws)))
        assert all(r.reason for r in plan.rejected)
        assert plan.travel <= plan.greedy_travel + 1e-9 or order == "greedy"
        for a in plan.actions:
            assert a.target_length <= 2 * L + 1e-9
            assert (a.kind == "static") == (a.length == 0.0)
            assert a.length <= a.target_length + 2 * CFG.overrun + 1e-9

    check()


def test_pull_overshoots_the_excess_within_max_pull():
    cfg = PlannerConfig.for_rig(RIG, pull_overshoot=1.25, pull_extra=0.002, max_pull=0.03)
    assert cfg.pull_distance(0.004) == pytest.approx(0.006)  # the minimum extra
    assert cfg.pull_distance(0.016) == pytest.approx(0.020)  # the factor
    assert cfg.pull_distance(0.028) == pytest.approx(0.030)  # bounded by max_pull
    # the default scenario's bump: 12 mm high, 20 mm across; its small-slope excess (the simulator's) is taken up
    b = BumpTarget((-0.06, -0.13), (0.045, 0.02), 0.0, 0.012, 5e-5)
    a = plan_pulls([b], None, CFG, RIG).actions[0]
    assert a.distance >= 1.2 * 0.012 ** 2 * math.sqrt(math.pi) / (4 * 0.02)
    # an excess beyond max_pull is still rejected, not clipped
    tall = BumpTarget((0.0, 0.0), (0.05, 0.02), 0.0, 0.08, 1e-3)
    assert "more than one pull" in plan_pulls([tall], None, CFG, RIG).rejected[0].reason
    with pytest.raises(ValueError, match="pull_overshoot"):
        PlannerConfig(pull_overshoot=0.9)


def _passes(action, points):
    """Iron lengths of sole travel each point spends under the sole (the simulator's pentagon) along ``action``."""
    from drivers.sim.physics import footprint, inside_convex

    poly = footprint(L, RIG.iron.width)
    s0, s1 = np.asarray(action.start), np.asarray(action.end)
    n = max(2, int(np.ceil(np.linalg.norm(s1 - s0) / 0.001)) + 1)
    centres = s0 + (s1 - s0) * np.linspace(0, 1, n)[:, None]
    c, s = math.cos(action.yaw), math.sin(action.yaw)
    step = np.linalg.norm(s1 - s0) / (n - 1)
    out = []
    for p in points:
        local = (np.asarray(p) - centres) @ np.array([[c, -s], [s, c]])
        out.append(inside_convex(poly, local).sum() * step / L)
    return np.array(out)


@pytest.mark.parametrize("p0,p1", [((-0.24, -0.05), (0.24, 0.07)), ((-0.10, 0.0), (0.10, 0.05)),
                                   ((0.05, -0.2), (0.05, 0.2))])
def test_every_point_of_a_slid_wrinkle_gets_a_full_pass(p0, p1):
    plan = plan_ironing([WrinkleTarget(p0, p1, 0.9)], CFG, RIG, work_area={"min": [-1, -1], "max": [1, 1]})
    pts = np.asarray(p0) + (np.asarray(p1) - np.asarray(p0)) * np.linspace(0, 1, 41)[:, None]
    best = np.zeros(len(pts))
    for a in plan.actions:
        assert a.kind == "slide" and a.length == pytest.approx(a.target_length + 2 * CFG.overrun)
        best = np.maximum(best, _passes(a, pts))
    assert best.min() >= 1.0 - 0.01  # ends included


def test_the_overrun_stops_at_the_work_area_never_the_wrinkle():
    plan = plan_ironing([WrinkleTarget((0.0, 0.0), (0.29, 0.0), 0.9)], CFG, RIG)
    a = plan.actions[0]
    assert a.target == ((0.0, 0.0), (0.29, 0.0)) or a.target == ((0.29, 0.0), (0.0, 0.0))
    xs = sorted((a.start[0], a.end[0]))
    assert xs == pytest.approx([-CFG.overrun, RIG.work_area_max[0]])


def test_a_static_press_covers_the_whole_short_wrinkle():
    for angle in (0.0, 0.8, 2.2):
        d = 0.7 * L - 1e-3
        p0 = (0.0, 0.0)
        p1 = (d * math.cos(angle), d * math.sin(angle))
        a = plan_ironing([WrinkleTarget(p0, p1, 0.9)], CFG, RIG, work_area={"min": [-1, -1], "max": [1, 1]}).actions[0]
        assert a.kind == "static"
        from drivers.sim.physics import footprint, inside_convex

        c, s = math.cos(a.yaw), math.sin(a.yaw)
        pts = np.asarray(p0) + (np.asarray(p1) - np.asarray(p0)) * np.linspace(0, 1, 41)[:, None]
        local = (pts - np.asarray(a.start)) @ np.array([[c, -s], [s, c]])
        assert inside_convex(footprint(L, RIG.iron.width), local).all()


def test_the_overrun_stops_short_of_a_bumps_keep_out():
    w = WrinkleTarget((-0.15, 0.0), (0.05, 0.0), 0.9)
    bump = BumpTarget((0.25, 0.0), (0.02, 0.015), 0.0, 0.003, 1e-6)  # 20 cm past the wrinkle's end, on its axis
    free = plan_ironing([w], CFG, RIG).actions[0]
    kept = plan_ironing([w], CFG, RIG, avoid=[bump]).actions[0]
    assert free.target == kept.target  # the wrinkle is ironed all the same
    near_end = max((kept.start, kept.end), key=lambda p: p[0])
    assert near_end[0] < max(free.start[0], free.end[0]) - 0.01  # the overrun towards the bump is shorter
    reach = CFG.keep_out_sigmas * (0.02 + CFG.keep_out_margin)
    assert near_end[0] + L / 2 <= 0.25 - reach + 1e-9  # the sole's front stays out of the keep-out
    far_end = min((kept.start, kept.end), key=lambda p: p[0])
    assert far_end[0] == pytest.approx(-0.15 - CFG.overrun)  # the other side is untouched


def test_a_wrinkle_is_ironed_with_the_sole_shifted_clear_of_a_bump_or_left_with_the_reason():
    from skills.planning.footprint import first_intrusion, swept_sole

    w = WrinkleTarget((-0.15, 0.0), (0.05, 0.0), 0.9)
    beside = BumpTarget((-0.05, 0.09), (0.01, 0.01), 0.0, 0.004, 1e-6)  # 9 cm beside the wrinkle's middle
    a = plan_ironing([w], CFG, RIG, avoid=[beside]).actions[0]
    assert np.allclose(sorted(a.target), sorted((w.p0, w.p1)))
    assert a.start[1] == pytest.approx(a.end[1]) and a.start[1] < -0.01  # slid with the sole moved away from it
    assert abs(a.start[1]) <= RIG.iron.width / 2 - 0.01 + 1e-9  # the wrinkle stays under the sole
    poly = swept_sole(a.start, a.end, a.yaw, L, RIG.iron.width)
    assert first_intrusion(poly, [beside], CFG.keep_out_sigmas, CFG.keep_out_margin) is None
    on = BumpTarget((0.10, 0.0), (0.02, 0.015), 0.0, 0.003, 1e-6)  # the sole cannot cover the wrinkle and miss it
    plan = plan_ironing([w], CFG, RIG, avoid=[on])
    assert not plan.actions and plan.rejected[0].check == "keep_out" and "bump 0" in plan.rejected[0].reason
    press = WrinkleTarget((0.0, 0.0), (0.06, 0.0), 0.9)  # a press shifts along and across its short wrinkle
    near = BumpTarget((0.13, 0.0), (0.01, 0.01), 0.0, 0.004, 1e-6)
    p = plan_ironing([press], CFG, RIG, avoid=[near]).actions[0]
    assert p.kind == "static" and p.start[0] < 0.03 - 0.01
    assert first_intrusion(swept_sole(p.start, p.end, p.yaw, L, RIG.iron.width), [near], CFG.keep_out_sigmas,
                           CFG.keep_out_margin) is None


def _naive_neighbours(tour, options):
    n = len(tour)
    for p in range(n):
        i, b = tour[p]
        for b2 in range(len(options[i])):
            if b2 != b:
                yield tour[:p] + [(i, b2)] + tour[p + 1:]
    for p in range(n):
        i = tour[p][0]
        rest = tour[:p] + tour[p + 1:]
        for q in range(n):
            if q != p:
                for b2 in range(len(options[i])):
                    yield rest[:q] + [(i, b2)] + rest[q:]
    for p in range(n - 1):
        for q in range(p + 2, n + 1):
            seg = tour[p:q]
            if all(len(options[i]) == 2 for i, _ in seg):
                yield tour[:p] + [(i, 1 - b) for i, b in reversed(seg)] + tour[q:]


def test_local_search_ends_in_a_local_optimum_of_all_its_moves():
    rng = np.random.default_rng(9)
    for trial in range(6):
        n = 14
        options = []
        for _ in range(n):
            a, b = tuple(rng.uniform(-0.3, 0.3, 2)), tuple(rng.uniform(-0.3, 0.3, 2))
            options.append([(a, b), (b, a)] if rng.random() < 0.7 else [(a, a)])
        start = tuple(rng.uniform(-0.3, 0.3, 2)) if trial % 2 else None
        g = ordering.greedy(options, 0, start)
        best = ordering.improve(g, options, start, max_passes=10_000)
        length = ordering.travel(best, options, start)
        assert length <= ordering.travel(g, options, start) + 1e-12
        assert sorted(i for i, _ in best) == list(range(n))
        assert min(ordering.travel(c, options, start) for c in _naive_neighbours(best, options)) >= length - 1e-9


def test_fragments_of_one_wrinkle_are_ironed_as_one():
    # the six-wrinkle scenario's (0.15, -0.05)-(0.24, -0.17) wrinkle, as perception returned it: three pieces
    frags = [WrinkleTarget((0.203, -0.107), (0.151, -0.046), 0.94), WrinkleTarget((0.229, -0.142), (0.173, -0.098), 0.91),
             WrinkleTarget((0.244, -0.172), (0.207, -0.142), 0.90)]
    other = WrinkleTarget((-0.2, 0.1), (-0.05, 0.12), 0.8)
    plan = plan_ironing([other] + frags, CFG, RIG)
    assert not plan.rejected and len(plan.actions) == 2
    a = next(a for a in plan.actions if a.wrinkle == 1)
    assert a.also == (2, 3) and a.kind == "static"  # 15 cm together: one press
    (c0, c1) = np.asarray(a.target)
    u = (c1 - c0) / np.linalg.norm(c1 - c0)
    for w in frags:  # the press's piece spans every fragment, and each lies on its line
        for p in (w.p0, w.p1):
            t = (np.asarray(p) - c0) @ u
            assert -1e-9 <= t <= np.linalg.norm(c1 - c0) + 1e-9
            d = np.asarray(p) - c0
            assert abs(u[0] * d[1] - u[1] * d[0]) <= CFG.merge_lateral
    apart = plan_ironing(frags, PlannerConfig.for_rig(RIG, merge_lateral=0.0), RIG)
    assert sorted(a.wrinkle for a in apart.actions) == [0, 1, 2] and all(not a.also for a in apart.actions)


def test_parallel_crossing_and_distant_wrinkles_are_not_merged():
    base = WrinkleTarget((-0.1, 0.0), (0.1, 0.0), 0.9)
    for other in (WrinkleTarget((-0.1, 0.03), (0.1, 0.03), 0.8),  # parallel, 3 cm beside
                  WrinkleTarget((0.0, -0.1), (0.0, 0.1), 0.8),  # crossing
                  WrinkleTarget((0.14, 0.0), (0.25, 0.0), 0.8)):  # collinear, 4 cm gap
        plan = plan_ironing([base, other], CFG, RIG)
        assert sorted(a.wrinkle for a in plan.actions) == [0, 1] and all(not a.also for a in plan.actions)
    touching = plan_ironing([base, WrinkleTarget((0.115, 0.004), (0.25, 0.006), 0.8)], CFG, RIG)
    assert [(a.wrinkle, a.also) for a in touching.actions] == [(0, (1,))]  # 1.5 cm gap, on the line: one wrinkle


def test_a_rejected_merged_wrinkle_lists_every_member():
    frags = [WrinkleTarget((0.0, 0.1), (0.1, 0.1), 0.9), WrinkleTarget((0.09, 0.1), (0.2, 0.1), 0.8)]
    plan = plan_ironing(frags, CFG, RIG, reach=_HalfTable())  # the far end (x 0.2) is out of reach
    assert not plan.actions
    whats = {r.what: r.reason for r in plan.rejected}
    assert "cannot reach" in whats["wrinkle 0"] and "same wrinkle as wrinkle 0" in whats["wrinkle 1"]


def test_pulls_grasp_the_cloth_outline_not_the_work_area():
    from perception.outline import ClothOutline
    from skills.planning import Targets

    # a 44 x 38 cm cloth in the middle of the 60 x 50 cm work area; the bump's short axis is along y
    cloth = ClothOutline(((-0.22, -0.19), (0.22, -0.19), (0.22, 0.19), (-0.22, 0.19)))
    bump = BumpTarget((-0.05, 0.08), (0.05, 0.02), 0.0, 0.015, 1e-4)
    a = plan_pulls([bump], cloth, CFG, RIG).actions[0]
    assert a.direction == pytest.approx((0.0, 1.0), abs=1e-9)
    assert a.grasp == pytest.approx((-0.05, 0.19 - CFG.grasp_inset))  # at the cloth's edge, on the cloth
    # an edge on the work area's border may hide more cloth: a seen edge is taken first
    clipped = ClothOutline(((-0.30, -0.19), (0.30, -0.19), (0.30, 0.25), (-0.30, 0.25)), clipped_edges=(2,),
                           clipped=True)
    b = plan_pulls([bump], clipped, CFG, RIG).actions[0]
    assert b.direction[1] < 0 and b.grasp[1] == pytest.approx(-0.19 + CFG.grasp_inset, abs=0.01)
    # ... but is taken when it is the only one (a cloth as large as the work area reaches its border)
    full = ClothOutline(((-0.30, -0.25), (0.30, -0.25), (0.30, 0.25), (-0.30, 0.25)), (0, 1, 2, 3), True)
    assert plan_pulls([bump], full, CFG, RIG).actions[0].grasp[1] == pytest.approx(0.25 - CFG.grasp_inset)
    # an edge nobody saw beyond, inside the work area, is never grasped
    unseen = ClothOutline(((-0.22, -0.19), (0.22, -0.19), (0.22, 0.19), (-0.22, 0.19)), (0, 2), True)
    c = plan_pulls([bump], unseen, CFG, RIG).actions[0]
    assert abs(c.direction[0]) > 0.5  # sideways, to a seen edge
    # a pull that left its bump standing in an earlier iteration is not made again
    again = plan_pulls([bump], cloth, CFG, RIG, tried=[(bump, a)])
    assert again.actions[0].grasp != pytest.approx(a.grasp, abs=0.03)
    # the file form carries the same outline; bad keys are named
    doc = {"format": "ironing-analysis/1", "bumps": [], "wrinkles": [],
           "cloth": {"outline": [list(p) for p in clipped.polygon], "clipped": True, "clipped_edges": [2]}}
    assert Targets.from_json(doc).cloth == clipped
    for bad, key in (({"outline": [[0, 0], [1]]}, "cloth.outline[1]"), ({"outline": "x"}, "cloth.outline"),
                     ({"outline": [[0, 0], [1, 0], [1, 1]], "clipped_edges": [7]}, "cloth.clipped_edges")):
        with pytest.raises(AnalysisError, match=key.replace("[", r"\[").replace("]", r"\]")):
            Targets.from_json({**doc, "cloth": bad})
    # no cloth seen: nothing to grasp, said as such
    none = plan_pulls([bump], ClothOutline(()), CFG, RIG)
    assert not none.actions and none.rejected[0].check == "cloth_edge"


def test_a_pull_off_the_short_axis_is_lengthened_by_what_it_takes_up():
    from skills.planning.pulls import pull_effect

    ridge = BumpTarget((0.0, 0.0), (0.06, 0.015), 0.0, 0.012, 1e-4)  # long axis x
    assert pull_effect(ridge, (0.0, 1.0)) == pytest.approx(1.0)
    assert pull_effect(ridge, (1.0, 0.0)) == pytest.approx((0.015 / 0.06) ** 2)
    assert pull_effect(BumpTarget((0, 0), (0.02, 0.02), 0.0, 0.012, 1e-5), (0.6, 0.8)) == pytest.approx(1.0)
    only_cone = PlannerConfig.for_rig(RIG, pull_cone_deg=(40.0,))
    a = plan_pulls([ridge], None, only_cone, RIG, reach=_HalfTable()).actions[0]  # +y unreachable: -y or a cone
    off = math.degrees(math.acos(abs(a.direction[1])))
    assert a.distance >= only_cone.pull_distance(a.excess / pull_effect(ridge, a.direction)) - 1e-12
    assert off in (pytest.approx(0.0, abs=1e-6), pytest.approx(40.0))


def test_the_free_arm_pulls_first_and_the_iron_arm_s_pulls_come_together():
    class NearReach:  # the free (left) arm reaches x < 0.1 only; the iron arm everywhere
        def check_iron(self, xy, yaw, z=0.0):
            return ReachCheck(True)

        def check_grasp(self, xy, yaw, z=0.0, arm=None):
            ok = arm == RIG.iron.arm or xy[0] < 0.1
            return ReachCheck(ok, 0.0 if ok else 0.05, 0.0)

    bumps = [BumpTarget((0.20, 0.0), (0.05, 0.02), math.pi / 2, 0.015, 9e-5),   # iron arm, largest
             BumpTarget((-0.20, 0.05), (0.05, 0.02), math.pi / 2, 0.015, 5e-5),  # free arm
             BumpTarget((0.18, -0.15), (0.04, 0.02), 0.0, 0.012, 3e-5)]          # iron arm, smallest
    plan = plan_pulls(bumps, None, CFG, RIG, reach=NearReach())
    assert [(a.bump, a.arm) for a in plan.actions] == [(1, RIG.pull_arm), (0, RIG.iron.arm), (2, RIG.iron.arm)]


def test_a_wrinkle_still_seen_where_it_was_ironed_twice_is_left():
    w = WrinkleTarget((0.00, 0.00), (0.20, 0.02), 0.8)
    once = plan_ironing([w], CFG, RIG)
    pieces = tuple(a.target for a in once.actions)
    assert ironings_tried([{"iron_plan": once, "done": [{"action": a.label} for a in once.actions]}]) == [pieces]
    # what was planned but not done was not ironed; without a record of what was done, the plan counts
    assert ironings_tried([{"iron_plan": once, "done": []}, {"iron_plan": None}]) == []
    assert ironings_tried([{"iron_plan": once}]) == [pieces]
    # seen again 1 cm off the line and a little shorter: after one pass it is ironed again, after two it is left
    again = WrinkleTarget((0.01, 0.01), (0.19, 0.03), 0.6)
    assert plan_ironing([again], CFG, RIG, ironed=[pieces]).actions
    twice = plan_ironing([again], CFG, RIG, ironed=[pieces, pieces])
    assert not twice.actions and [(r.what, r.check) for r in twice.rejected] == [("wrinkle 0", "tried")]
    assert "2 earlier iterations ironed it" in twice.rejected[0].reason
    # a user can allow more passes
    assert plan_ironing([again], replace(CFG, iron_tries=3), RIG, ironed=[pieces, pieces]).actions
    # the wrinkle's end that was not detected then (beyond the ironed piece) is ironed, however often the rest was
    end = WrinkleTarget((0.20, 0.02), (0.32, 0.03), 0.7)
    assert plan_ironing([end], CFG, RIG, ironed=[pieces, pieces]).actions
    with pytest.raises(ValueError, match="iron_tries"):
        replace(CFG, iron_tries=0)
    # a detection shifted along the line between passes is still where both were ironed
    second = plan_ironing([WrinkleTarget((0.04, 0.004), (0.24, 0.024), 0.8)], CFG, RIG)
    shifted = WrinkleTarget((0.05, 0.005), (0.19, 0.019), 0.6)
    assert not plan_ironing([shifted], CFG, RIG, ironed=[pieces, tuple(a.target for a in second.actions)]).actions
