"""The ironing mission end to end in the simulator; prints JSON.

For the default scenario and the six-wrinkle one (``tests/scenarios/six_wrinkles.yaml``), each run
``--repeat`` times with ``--fast`` on the sim profile (CANopen mount and lights in the loop):

- ``wall_s`` (median), ``sim_s``, ``iterations`` and ``outcome``;
- ``robot_time_s``: time the robot spent executing trajectories (pulls and ironing), and
  ``robot_s_per_wrinkle`` over the true wrinkles that are not riding on a bump;
- ``travel_m``: lifted travel of the iron between actions.

Targets (issue 7): default mission <= 60 s wall on 2 cores, cleared within 3 iterations.
Usage: ``.venv/bin/python bench/mission.py [--repeat N] [--scenario FILE ...]``
"""

from __future__ import annotations

import argparse
import io
import json
import statistics
from pathlib import Path

from _project import ROOT  # noqa: E402  (first: bench/executive.py must not shadow the package)

from executive.mission_report import ground_truth  # noqa: E402
from executive.runner import run_tree  # noqa: E402
DEFAULT_SCENARIOS = [ROOT / "trees" / "scenarios" / "default.yaml", ROOT / "tests" / "scenarios" / "six_wrinkles.yaml"]


def measure(scenario: Path, repeat: int) -> dict:
    walls, last = [], None
    for _ in range(repeat):
        last = run_tree(ROOT / "trees" / "ironing.yaml", scenario=scenario, hardware="sim", fast=True,
                        max_ticks=20000, out=io.StringIO())
        walls.append(last.wall_time)
    records = last.blackboard.get("/iterations") or []
    permanent = [w for w in last.world.truth()["wrinkles"] if w.get("origin") == "scenario" and not w.get("on_bump")]
    robot_time = sum(r.get("robot_time_s", 0.0) for r in records)
    return {
        "scenario": str(scenario.relative_to(ROOT)) if scenario.is_relative_to(ROOT) else str(scenario),
        "outcome": last.blackboard.get("/outcome") or last.outcome,
        "exit_code": last.exit_code,
        "wall_s": round(statistics.median(walls), 2),
        "wall_s_runs": [round(w, 2) for w in walls],
        "sim_s": round(last.sim_time, 2),
        "iterations": len(records),
        "robot_time_s": round(robot_time, 2),
        "robot_s_per_wrinkle": round(robot_time / len(permanent), 2) if permanent else None,
        "travel_m": round(sum(r.get("travel_m", 0.0) for r in records), 3),
        "wrinkles_left_truth": len(ground_truth(last.world)["wrinkles_left"]),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--scenario", type=Path, nargs="*", default=DEFAULT_SCENARIOS)
    args = parser.parse_args()
    print(json.dumps({"missions": [measure(s.resolve(), args.repeat) for s in args.scenario],
                      "targets": {"default_wall_s": 60.0, "iterations": 3}}, indent=2))


if __name__ == "__main__":
    main()
