"""Sweep throughput: missions per minute on the process pool with 1 and 2 jobs, and on Ray; prints JSON.

One run measures, on the same random seeds (``sim_direct``, ``--reports none``, the mission tree):

- ``processes_1`` and ``processes_2``: the local pool with 1 and 2 jobs;
- ``ray_2``: Ray with 2 jobs on a head this script starts on 127.0.0.1 (2 CPUs, no dashboard, its
  workers at niceness 0 like the pool's: Ray's default 15 would measure the machine's other load);
  joining it (``connect_s``: ray.init, the project's upload) is reported apart, as a cluster is
  joined once per sweep;
- ``speedup_2_jobs`` = elapsed(1 job) / elapsed(2 jobs) (target >= 1.8 on 2 cores);
- ``ray_overhead_per_mission`` = elapsed(Ray) / elapsed(pool, 2 jobs) - 1 (target <= 0.10), and the
  same in seconds per mission.

Elapsed is from the first submission to the last record, the backend's start included (the pool's
workers and fork servers, Ray's workers); ``median_mission_s`` is the median of the records'
``wall_time_s`` (a mission's own process). ``busy_share`` = the missions' wall times summed / (jobs x
elapsed): what is not busy is the backend's start and the sweep's tail (one worker idle while the
last mission runs), which a sweep of a few missions pays in full and one of hundreds hardly at all.
``--rounds R`` repeats the three and quotes medians. The
machine is shared: ``load_average`` before and after each measurement says how loaded it was.
Usage: ``.venv/bin/python bench/sweep.py [--missions N] [--seed S] [--rounds R]``
"""

from __future__ import annotations

import argparse
import io
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the pool's spawned workers import this file too
import _project  # noqa: F401,E402  (first: bench/executive.py must not shadow the package)

from executive.sweep.backends import ProcessBackend, RayBackend  # noqa: E402
from executive.sweep.driver import prepare_out, run_sweep  # noqa: E402
from executive.sweep.jobs import plan_missions  # noqa: E402
from executive.sweep.progress import Progress  # noqa: E402
from executive.sweep.rayhead import LocalHead  # noqa: E402

TREE = "trees/ironing.yaml"


def _load() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def measure(seeds: list[int], out: Path, backend_of) -> dict:
    """A sweep of ``seeds`` on the backend ``backend_of()`` makes (its start counted, a cluster's joining apart)."""
    prepare_out(out)
    missions = plan_missions(TREE, seeds=seeds, files=[], out=out, hardware="sim_direct", reports="none",
                             timeout_s=None)
    load = _load()
    start = time.monotonic()
    backend = backend_of()
    connect = time.monotonic() - start
    start = time.monotonic()
    outcome = run_sweep(missions, backend, out, {"tree": TREE}, Progress(len(missions), io.StringIO()))
    figures = _figures(outcome.document, time.monotonic() - start, load, backend.slots)
    if isinstance(backend, RayBackend):
        figures["connect_s"] = round(connect, 2)
    return figures


def _figures(document: dict, elapsed: float, load_before: list[float], slots: int) -> dict:
    records = document["records"]
    walls = [r["wall_time_s"] for r in records if r["wall_time_s"] is not None]
    return {"missions": len(records), "passed": document["totals"]["passed"], "elapsed_s": round(elapsed, 2),
            "missions_per_minute": round(60.0 * len(records) / elapsed, 3),
            "median_mission_s": round(statistics.median(walls), 2) if walls else None,
            "busy_share": round(sum(walls) / (slots * elapsed), 3),
            "load_average": {"before": load_before, "after": _load()}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--missions", type=int, default=6, help="random seeds per measurement (default 6)")
    parser.add_argument("--seed", type=int, default=0, help="the first seed (default 0)")
    parser.add_argument("--rounds", type=int, default=1, help="repeat the three measurements (default 1)")
    args = parser.parse_args()
    seeds = list(range(args.seed, args.seed + args.missions))
    rounds: list[dict] = []
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp, LocalHead(cpus=2, worker_niceness=0) as head:
        os.environ.update(head.env)  # before ray is imported: it reads the loopback setting then
        for i in range(args.rounds):
            rounds.append({"processes_1": measure(seeds, Path(tmp) / f"p1-{i}", lambda: ProcessBackend(1)),
                           "processes_2": measure(seeds, Path(tmp) / f"p2-{i}", lambda: ProcessBackend(2)),
                           "ray_2": measure(seeds, Path(tmp) / f"r2-{i}", lambda: RayBackend(head.address, 2))})

    def median(config: str, key: str) -> float:
        return statistics.median(r[config][key] for r in rounds)

    p1, p2, r2 = median("processes_1", "elapsed_s"), median("processes_2", "elapsed_s"), median("ray_2", "elapsed_s")
    print(json.dumps({
        "tree": TREE, "hardware": "sim_direct", "seeds": seeds, "rounds": args.rounds, "cpu_count": os.cpu_count(),
        "speedup_2_jobs": round(p1 / p2, 3), "target_speedup_2_jobs": 1.8,
        "ray_overhead_per_mission": round(r2 / p2 - 1.0, 3), "target_ray_overhead_per_mission": 0.10,
        "ray_overhead_per_mission_s": round((r2 - p2) / len(seeds), 2),
        "missions_per_minute": {k: median(k, "missions_per_minute") for k in ("processes_1", "processes_2", "ray_2")},
        "measurements": rounds,
    }, indent=1))


if __name__ == "__main__":
    main()
