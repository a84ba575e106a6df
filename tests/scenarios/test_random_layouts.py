"""A sweep of random layouts from the scenario generator (``ironing sim random SEED``), judged by ground truth.

Each seed's scenario runs the mission on the deterministic ``sim_direct`` profile, as ``ironing
sweep --hardware sim_direct`` would, and must meet the rules every scenario meets (no scorch, no
iron contact on a bump, the iron's contacts exactly the planned ones, the iron off the cloth at the
end) and be cleared: nothing left in the simulator's ground truth, exit 0. The seeds are a fixed
sample of the generator's envelope (docs/simulation.md): bumps anywhere (pulled by either arm),
cloths smaller than the work area, folds riding on bumps, wrinkles near edges and bumps.
"""

from __future__ import annotations

import io
from pathlib import Path

import pytest
import yaml

from drivers.sim import random_scenario
from executive.mission_report import ground_truth
from executive.runner import run_tree

ROOT = Path(__file__).resolve().parents[2]
SEEDS = (1, 2, 3, 4, 8, 9, 12, 17)


@pytest.mark.parametrize("seed", SEEDS)
def test_a_random_layout_is_cleared_safely(seed: int, tmp_path: Path):
    scenario = tmp_path / f"seed-{seed}.yaml"
    scenario.write_text(yaml.safe_dump(random_scenario(seed).to_dict(), sort_keys=False))
    out = io.StringIO()
    result = run_tree(ROOT / "trees" / "ironing.yaml", scenario=scenario, hardware="sim_direct", fast=True,
                      max_ticks=20000, out=out)
    truth = ground_truth(result.world)
    summary = result.summary
    context = f"\nseed {seed}: {summary.get('mission_outcome')}, left {summary.get('left')}\n{out.getvalue()[-2000:]}"
    assert truth["scorch_marks"] == [], context
    assert truth["contacts_on_bumps"] == [], context
    assert truth["iron_contacts"] == summary.get("planned_contacts", 0), context
    assert not result.world.iron_contact().touching, context
    assert result.exit_code == 0 and summary.get("mission_outcome") == "clear", context
    assert truth["wrinkles_left"] == [] and truth["bumps_left"] == [], f"ground truth not clear{context}"
