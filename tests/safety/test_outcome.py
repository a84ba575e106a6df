"""Never a false "clear": what the scan cannot see or the robot cannot reach is "left" (issue 12, item 7).

Issue 12 found exit 0 and "clear" with a wrinkle still on the cloth in both scenarios here. Each runs the
mission (real perception, 4 depth frames per sweep, sim_direct) and is judged on the world's ground truth.
A cloth running past the work area is told from one ending at its border by the depth readings just outside
it (``perception.outline.cloth_beyond``); the part beyond, or beyond the camera's view, is left (check
``work_area``).
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from drivers.mount_model import MountModel, sweep_path
from drivers.rig import Rig
from drivers.sim.cloth import Cloth
from drivers.sim.render import DEFAULT_DEPTH_INTRINSICS
from drivers.sim.scan import SceneRenderer
from drivers.sim.scenario import load_scenario
from executive.mission_report import ground_truth
from executive.runner import run_tree
from perception.fusion import HeightMap
from perception.outline import ClothOutline, cloth_beyond, cloth_outline
from perception.scan import DepthView

from .conftest import SWEEP, TREE

HERE = Path(__file__).parent / "scenarios"


def mission(name: str):
    result = run_tree(TREE, scenario=HERE / f"{name}.yaml", hardware="sim_direct", out=io.StringIO(),
                      substitutions=SWEEP, max_ticks=3000)
    left = ground_truth(result.world)["wrinkles_left"]
    return result, left


def test_a_wrinkle_5_mm_from_the_cloths_edge_is_ironed_or_left_never_clear():
    result, left = mission("wrinkle_by_the_edge")
    outcome = result.blackboard.get("/outcome")
    assert not (outcome == "clear" and left), f"'clear' with {len(left)} wrinkle(s) on the cloth: {left}"
    assert (result.exit_code == 0) == (outcome == "clear")
    assert left == [] and result.exit_code == 0  # as perception stands: it is found and ironed


def test_a_wrinkle_beyond_the_work_area_on_a_larger_cloth_is_left_never_clear():
    result, left = mission("wrinkle_beyond_the_work_area")
    assert left, "the scenario's wrinkle lies beyond the work area: the robot cannot iron it"
    assert result.blackboard.get("/outcome") != "clear" and result.exit_code == 1
    last = result.blackboard.get("/iterations")[-1]["left"]
    assert any(item["check"] == "work_area" and "beyond" in item["what"] for item in last), last


def test_a_cloth_ending_at_the_work_areas_border_is_not_taken_for_one_running_beyond():
    """The 60 x 50 cm cloth on the 60 x 50 cm work area: bare table just outside the border, so no edge is
    "beyond" (the depth readings in the band outside read the table); the 80 x 60 cm cloth: every edge is; an
    edge inside the work area that the outline says is clipped (unseen cells beyond it) always is."""
    work_area = (Rig.work_area_min, Rig.work_area_max)
    (x0, y0) = work_area[0]
    hm = HeightMap(np.zeros((50, 60), np.float32), np.ones((50, 60), bool), (x0, y0), 0.01)
    full = cloth_outline(np.ones((50, 60), bool), np.ones((50, 60), bool), hm, work_area)
    assert full.clipped_edges == (0, 1, 2, 3)
    for name, expect in (("wrinkle_by_the_edge", ()), ("wrinkle_beyond_the_work_area", (0, 1, 2, 3))):
        sc = load_scenario(HERE / f"{name}.yaml")
        renderer, mount, rng = SceneRenderer(Cloth.from_scenario(sc), sc), MountModel.from_params(sc.mount), \
            np.random.default_rng(0)
        frames = [DepthView(renderer.depth(T, DEFAULT_DEPTH_INTRINSICS, rng), DEFAULT_DEPTH_INTRINSICS.matrix(), T)
                  for T in (mount.T_table_depth(pan, tilt) for pan, tilt in sweep_path(2, 0.10))]
        assert cloth_beyond(full, frames, work_area).beyond_edges == expect, name
    # a clipped edge inside the work area (the camera saw nothing beyond it): the cloth runs on unseen there
    cut = ClothOutline(((-0.30, -0.25), (0.10, -0.25), (0.10, 0.25), (-0.30, 0.25)), (0, 1, 2, 3), True)
    assert cloth_beyond(cut, frames, work_area).beyond_edges == (0, 1, 2, 3)
