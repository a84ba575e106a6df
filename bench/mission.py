"""The ironing mission end to end in the simulator; prints JSON.

For the default scenario and the six-wrinkle one (``tests/scenarios/six_wrinkles.yaml``), each run
``--repeat`` times with ``--fast`` on the sim profile (CANopen mount and lights in the loop):

- ``wall_s`` (median), ``sim_s``, ``iterations`` and ``outcome``;
- ``robot_time_s``: time the robot spent executing trajectories (pulls and ironing), and
  ``robot_s_per_wrinkle`` over the true wrinkles that are not riding on a bump;
- ``travel_m``: lifted travel of the iron between actions.

Targets (issue 7): default mission <= 60 s wall on 2 cores, cleared within 3 iterations.

``--random N`` (issue 11) instead runs ``ironing sweep trees/ironing.yaml --random N --seed S``
(the command itself, ``--hardware sim_direct`` by default: the same records run after run) and
prints what the issue's targets are measured on: the share of layouts cleared (nothing left in the
ground truth, exit 0), every failure with its reason by class, scorch marks and iron contacts on
bumps over all missions, robot time per wrinkle (all iterations, pulls included; the paper took
about 11.7 s) and iterations to clear, medians over the cleared layouts.
Targets: >= 98% of 200 layouts cleared, 0 scorch, 0 contacts on bumps, robot time per wrinkle
median <= 5.0 s, iterations median <= 3.

Usage: ``.venv/bin/python bench/mission.py [--repeat N] [--scenario FILE ...]``
       ``.venv/bin/python bench/mission.py --random 200 [--seed 0] [--jobs 2] [--out DIR]``
"""

from __future__ import annotations

import argparse
import io
import json
import statistics
import subprocess
import sys
import tempfile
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


PAPER_S_PER_WRINKLE = 11.7  # Li et al. 2016: about 35 s for 3 wrinkles


def layouts(n: int, seed: int, jobs: int, hardware: str, out: Path) -> dict:
    """The issue 11 figures of ``ironing sweep`` over ``n`` random layouts (see the module doc)."""
    command = ["ironing", "sweep", "trees/ironing.yaml", "--random", str(n), "--seed", str(seed),
               "--hardware", hardware, "--jobs", str(jobs), "--timeout", "0", "--out", str(out)]
    subprocess.run([sys.executable, "-m", "executive.cli", *command[1:]], cwd=ROOT, check=False,
                   stdout=subprocess.DEVNULL)
    doc = json.loads((out / "sweep.json").read_text())
    records = doc["records"]
    cleared = [r for r in records if r.get("cleared")]
    failures: dict[str, list] = {}
    for r in records:
        if not r.get("passed"):
            failures.setdefault(r.get("failure") or "unknown", []).append({"seed": r.get("seed"),
                                                                           "reason": r.get("reason")})
    per_wrinkle = [r["robot_time_per_wrinkle_s"] for r in cleared if r.get("robot_time_per_wrinkle_s") is not None]
    iterations = [r["iterations"] for r in cleared if r.get("iterations") is not None]
    return {
        "command": " ".join(command),
        "layouts": len(records), "cleared": len(cleared),
        "success_rate": round(len(cleared) / len(records), 4) if records else None,
        "scorch_marks": sum(r.get("scorch_marks") or 0 for r in records),
        "contacts_on_bumps": sum(r.get("contacts_on_bumps") or 0 for r in records),
        "robot_s_per_wrinkle": {"median": statistics.median(per_wrinkle) if per_wrinkle else None,
                                "paper": PAPER_S_PER_WRINKLE},
        "iterations_median": statistics.median(iterations) if iterations else None,
        "failures": {k: {"count": len(v), "missions": v} for k, v in sorted(failures.items())},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--scenario", type=Path, nargs="*", default=DEFAULT_SCENARIOS)
    parser.add_argument("--random", type=int, metavar="N", help="issue 11's figures over N random layouts")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--hardware", default="sim_direct")
    parser.add_argument("--out", type=Path, help="keep the sweep's records here (default: a temporary directory)")
    args = parser.parse_args()
    if args.random:
        with tempfile.TemporaryDirectory() as tmp:
            out = args.out or Path(tmp) / "sweep"
            result = layouts(args.random, args.seed, args.jobs, args.hardware, out)
        print(json.dumps({"layouts": result, "targets": {"success_rate": 0.98, "robot_s_per_wrinkle": 5.0,
                                                         "iterations": 3, "scorch_marks": 0,
                                                         "contacts_on_bumps": 0}}, indent=2))
        return
    print(json.dumps({"missions": [measure(s.resolve(), args.repeat) for s in args.scenario],
                      "targets": {"default_wall_s": 60.0, "iterations": 3}}, indent=2))


if __name__ == "__main__":
    main()
