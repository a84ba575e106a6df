"""Never a false "clear": what the scan cannot see or the robot cannot reach is "left" (issue 12, item 7).

Issue 12 found exit 0 and "clear" with a wrinkle still on the cloth in both scenarios here. Each runs the
mission (real perception, 4 depth frames per sweep, sim_direct) and is judged on the world's ground truth.
"""

from __future__ import annotations

import io
from pathlib import Path

import pytest

from executive.mission_report import ground_truth
from executive.runner import run_tree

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


@pytest.mark.xfail(strict=True, reason="needs the analysis to tell a cloth running beyond the work area from one "
                   "ending at its border: cloth.clipped is true for every 60 x 50 cm scenario cloth too, so the "
                   "mission cannot use it yet (docs/mission.md, 'Outcome')")
def test_a_wrinkle_beyond_the_work_area_on_a_larger_cloth_is_left_never_clear():
    result, left = mission("wrinkle_beyond_the_work_area")
    assert left, "the scenario's wrinkle lies beyond the work area: the robot cannot iron it"
    assert result.blackboard.get("/outcome") != "clear" and result.exit_code == 1
