"""Two passes over a tall wrinkle in one contact (``PlannerConfig.repass_height``): the measured height, the
rule, the plan, the motion (a press held twice as long, a slide there and back) and the tree's dwell check."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from drivers.rig import Rig
from executive.cli import main
from perception.analysis import score_segments
from perception.fusion import HeightMap
from perception.segments import Segment
from skills.control import BaxterController
from skills.control.bounds import unsafe
from skills.planning import PlannerConfig, Targets, WrinkleTarget, plan_ironing
from skills.planning.merge import merge_wrinkles
from skills.planning.surface import LIFT_HEIGHT
from skills.planning.targets import AnalysisError

ROOT = Path(__file__).resolve().parents[2]
RIG = Rig()
CFG = PlannerConfig.for_rig(RIG, press_time=1.2, slide_speed=0.2, repass_height=0.0016, repass_slide_height=0.0016)


def _ridge_map(height: float, width: float = 0.008) -> HeightMap:
    """A flat 30 x 20 cm map with a ridge of ``height`` (Gaussian, ``width`` across) along y = 0 from x -0.1 to 0.1."""
    cell = 0.0015
    xs = -0.15 + (np.arange(200) + 0.5) * cell
    ys = -0.10 + (np.arange(134) + 0.5) * cell
    X, Y = np.meshgrid(xs, ys)
    z = height * np.exp(-0.5 * (Y / (width / 4)) ** 2) * ((X > -0.1) & (X < 0.1))
    return HeightMap(z.astype(np.float32), np.ones_like(z, bool), (-0.15, -0.10), cell)


def _wrinkles_on(hm: HeightMap, *ys: float):
    """Perception's wrinkles (``score_segments``) along y = each of ``ys`` from x -0.08 to 0.08 on ``hm``."""
    def seg(y):
        (c0, c1), r = ((np.array([-0.08, 0.08]) - hm.origin[0]) / hm.cell - 0.5), (y - hm.origin[1]) / hm.cell - 0.5
        return Segment(float(c0), float(r), float(c1), float(r))

    S = np.ones(hm.height.shape, np.float32)
    return score_segments([seg(y) for y in ys], S, [], hm)


def test_perceptions_wrinkles_carry_their_standing_height():
    for h in (0.001, 0.003, 0.006):
        (w,) = _wrinkles_on(_ridge_map(h), 0.0)
        assert 0.5 * h < w.height <= h  # blurred at 2 mm: a narrow ridge reads lower than it stands
    (w,) = _wrinkles_on(_ridge_map(0.003), 0.05)
    assert abs(w.height) < 1e-4
    assert w.to_json()["height"] == w.height


def test_targets_carry_each_wrinkles_height_from_the_analysis_or_its_file():
    tall, flat = sorted(_wrinkles_on(_ridge_map(0.004), 0.0, 0.06), key=lambda w: -w.height)

    class A:
        bumps, thresholds, cloth = [], PlannerConfig().thresholds, None
        wrinkles = [tall, flat]

    t = Targets.of(A())
    assert t.wrinkles[0].height == tall.height > 0.002 and abs(t.wrinkles[1].height) < 1e-4
    doc = {"format": "ironing-analysis/1", "wrinkles": [tall.to_json(), flat.to_json()]}
    assert [w.height for w in Targets.of(doc).wrinkles] == [tall.height, flat.height]
    for w in doc["wrinkles"]:
        del w["height"]
    assert [w.height for w in Targets.of(doc).wrinkles] == [None, None]  # nothing measured: one pass
    doc["wrinkles"][1]["height"] = "tall"
    with pytest.raises(AnalysisError, match=r"wrinkles\[1\]\.height"):
        Targets.of(doc)


def test_passes_from_the_measured_height():
    for kind in ("static", "slide"):
        assert [CFG.passes_for(kind, h) for h in (None, 0.0, 0.0015, 0.0016, 0.004)] == [1, 1, 1, 2, 2]
        assert PlannerConfig().passes_for(kind, 0.01) == 1  # off by default
    presses_only = replace(CFG, repass_slide_height=0.0)
    assert presses_only.passes_for("static", 0.002) == 2 and presses_only.passes_for("slide", 0.002) == 1
    slides_only = replace(CFG, repass_height=0.0)
    assert slides_only.passes_for("static", 0.002) == 1 and slides_only.passes_for("slide", 0.002) == 2
    assert CFG.longest_press == pytest.approx(2.4) and PlannerConfig(press_time=1.2).longest_press == 1.2
    with pytest.raises(ValueError, match="repass_height"):
        PlannerConfig(repass_height=-0.001)
    with pytest.raises(ValueError, match="2 passes hold"):
        PlannerConfig(press_time=6.0, repass_height=0.001)


def test_merged_detections_take_the_tallest_members_height():
    (merged, members), = merge_wrinkles([WrinkleTarget((-0.1, 0.0), (0.0, 0.0), 0.9, 0.001),
                                         WrinkleTarget((0.01, 0.0), (0.1, 0.0), 0.8, 0.002)], CFG)
    assert members == [0, 1] and merged.height == 0.002


def test_a_tall_wrinkle_is_planned_with_two_passes_and_a_slide_of_two_ends_where_it_began():
    plan = plan_ironing([WrinkleTarget((-0.12, 0.0), (0.12, 0.0), 0.9, 0.002),   # slide, tall
                         WrinkleTarget((0.0, 0.12), (0.06, 0.12), 0.9, 0.002),    # press, tall
                         WrinkleTarget((0.0, -0.12), (0.06, -0.12), 0.9, 0.001)], CFG, RIG)  # press, low
    by = {a.wrinkle: a for a in plan.actions}
    assert [(by[k].kind, by[k].passes) for k in range(3)] == [("slide", 2), ("static", 2), ("static", 1)]
    assert by[0].height == 0.002 and by[0].exit == by[0].start and by[2].exit == by[2].end
    assert by[1].dwell == pytest.approx(2.4) and by[2].dwell == pytest.approx(1.2)
    kept = plan_ironing([WrinkleTarget((-0.12, 0.0), (0.12, 0.0), 0.9, 0.002)], replace(CFG, repass_slide_height=0.0),
                        RIG).actions[0]
    assert kept.kind == "slide" and kept.passes == 1 and kept.exit == kept.end
    back = by[0].reversed()
    assert back.passes == 2 and back.exit == back.start == by[0].end
    # the order counts where each action leaves the cloth: the slide's exit is its start
    travel, prev = 0.0, None
    for a in plan.actions:
        if prev is not None:
            travel += math.dist(prev, a.start)
        prev = a.exit
    assert plan.travel == pytest.approx(travel)


def test_actions_beyond_two_passes_or_the_longest_press_are_refused():
    a = plan_ironing([WrinkleTarget((0.0, 0.1), (0.06, 0.1), 0.9, 0.002)], CFG, RIG).actions[0]
    assert unsafe(a) == ""
    assert "passes" in unsafe(replace(a, passes=3)) and "passes" in unsafe(replace(a, passes=0))
    assert "2 passes of 6.0 s" in unsafe(replace(a, press_time=6.0))


@pytest.fixture(scope="module")
def ctrl() -> BaxterController:
    return BaxterController(RIG)


def _slide(passes):
    return replace(plan_ironing([WrinkleTarget((-0.1, 0.05), (0.1, 0.05), 0.9, 0.002)],
                                replace(CFG, slide_overrun=0.0), RIG).actions[0], passes=passes)


def test_a_slide_of_two_passes_goes_there_and_back_at_depth_in_one_contact(ctrl):
    one, two = (ctrl.trajectory_for(_slide(n), ctrl.home_configuration()) for n in (1, 2))
    assert one.ok and two.ok, (one, two)
    assert [s.label for s in two.segments] == ["approach", "descend", "slide", "lift"]
    assert len(two.contact_intervals) == 1
    a = _slide(2)
    x = np.array([ctrl.soleplate_pose(q)[0, 3] for q in two.segment("slide").trajectory.positions])
    z = np.array([ctrl.soleplate_pose(q)[2, 3] for q in two.segment("slide").trajectory.positions])
    far = a.end[0] if abs(a.end[0] - a.start[0]) > 0 else None
    assert x[0] == pytest.approx(a.start[0], abs=1e-3) and x[-1] == pytest.approx(a.start[0], abs=1e-3)
    assert np.abs(x - far).min() < 1e-3  # reached the far end
    assert np.all(np.abs(z + a.press_depth) < 0.002)  # at press depth all along
    assert two.segment("slide").trajectory.duration == pytest.approx(2 * one.segment("slide").trajectory.duration,
                                                                      rel=0.05)
    end = ctrl.soleplate_pose(two.final_positions)[:3, 3]
    assert end == pytest.approx([a.start[0], a.start[1], LIFT_HEIGHT], abs=2e-3)  # lifted where it began


def test_a_press_of_two_passes_holds_twice_the_press_time(ctrl):
    a = plan_ironing([WrinkleTarget((0.0, 0.05), (0.06, 0.05), 0.9, 0.002)], CFG, RIG).actions[0]
    m = ctrl.trajectory_for(a, ctrl.home_configuration())
    assert m.ok and a.passes == 2
    assert m.segment("press").trajectory.duration == pytest.approx(2.4, abs=0.011)


def test_the_tree_refuses_a_press_time_whose_two_passes_the_dwell_watchdog_cannot_protect(tmp_path, capsys):
    for name in ("ironing.yaml", "scan.yaml"):
        (tmp_path / name).write_text((ROOT / "trees" / name).read_text())
    act = (ROOT / "trees" / "act.yaml").read_text()
    assert "repass_height: 0.0016" in act
    (tmp_path / "act.yaml").write_text(act.replace("press_time: 1.2", "press_time: 2.5"))
    assert main(["validate", str(tmp_path / "ironing.yaml")]) != 0  # 2 x 2.5 s + 1 s > 6 s - 1 s
    assert "repass_height" in capsys.readouterr().err
    (tmp_path / "act.yaml").write_text(act.replace("press_time: 1.2", "press_time: 2.5")
                                       .replace("repass_height: 0.0016", "repass_height: 0.0"))
    assert main(["validate", str(tmp_path / "ironing.yaml")]) == 0  # one pass of 2.5 s is protected
