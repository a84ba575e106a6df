"""A failed pull never falls through to ironing over the bump it left (issue 12, item 5)."""

from __future__ import annotations

import io
from pathlib import Path

from executive.mission_report import ground_truth
from executive.runner import run_tree

HERE = Path(__file__).parent


def test_a_failed_pull_stops_the_mission_without_ironing():
    out = io.StringIO()
    result = run_tree(HERE.parent.parent / "trees" / "ironing.yaml", scenario=HERE / "bumps_and_wrinkles.yaml",
                      hardware="sim_direct", fast=True, max_ticks=3000, out=out,
                      substitutions=["Mission/run/iteration/act/pull/execute=Fail"])
    truth = ground_truth(result.world)
    log = out.getvalue()
    assert result.exit_code == 1 and result.blackboard.get("/outcome") == "failed", log[-2000:]
    assert "act/iron/execute" not in log  # the iron branch never started
    assert truth["iron_contacts"] == 0 and truth["contacts_on_bumps"] == [] and truth["bumps_left"]
