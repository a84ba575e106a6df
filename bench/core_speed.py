"""Is this machine steady enough to resolve a few percent of tick rate? A fixed piece of work, timed; prints JSON.

The work (Python multiplies and numpy matrix products, one thread) runs ``--repeat`` times pinned to the first
core, first with the other cores idle, then while a spinning process holds each of them. Per condition: the
work's own CPU seconds each time (``time.thread_time``: what a slower core shows even when nothing else
runs on it) and the wall seconds, their median and their spread (max / min - 1). A machine on which the
same work's CPU time varies by more than the target of ``bench/live.py`` (5 %), or rises when another core is
busy, cannot measure that target from tick rates: its figures are then the CPU the feature adds.
Usage: ``.venv/bin/python bench/core_speed.py [--repeat N]``
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import statistics
import time

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one thread: BLAS workers on the other cores would wait on the spinners

import numpy as np  # noqa: E402


def work(matrix: np.ndarray) -> None:
    x = 0
    for i in range(300_000):
        x += i * i
    for _ in range(20):
        matrix @ matrix


def spin(core: int, stop) -> None:
    os.sched_setaffinity(0, {core})
    while not stop.is_set():
        pass


def timed(repeat: int, matrix: np.ndarray) -> dict:
    cpu, wall = [], []
    for _ in range(repeat):
        t, c = time.perf_counter(), time.thread_time()
        work(matrix)
        cpu.append(time.thread_time() - c)
        wall.append(time.perf_counter() - t)
    return {"cpu_s": [round(v, 4) for v in cpu], "wall_s": [round(v, 4) for v in wall],
            "cpu_s_median": round(statistics.median(cpu), 4), "wall_s_median": round(statistics.median(wall), 4),
            "cpu_spread_pct": round(100 * (max(cpu) / min(cpu) - 1), 1)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=20)
    args = parser.parse_args()
    cores = sorted(os.sched_getaffinity(0))
    if len(cores) < 2:
        parser.error(f"needs 2 cores or more; this process may use {len(cores)}")
    os.sched_setaffinity(0, {cores[0]})
    matrix = np.random.default_rng(0).random((300, 300))
    work(matrix)  # warm-up
    report = {"cores": cores, "load_average": round(os.getloadavg()[0], 2), "repeat": args.repeat,
              "others_idle": timed(args.repeat, matrix)}
    stop = multiprocessing.Event()
    spinners = [multiprocessing.Process(target=spin, args=(c, stop), daemon=True) for c in cores[1:]]
    for p in spinners:
        p.start()
    time.sleep(0.5)
    try:
        report["others_busy"] = timed(args.repeat, matrix)
    finally:
        stop.set()
        for p in spinners:
            p.join(5)
    report["busy_slowdown_pct"] = round(100 * (report["others_busy"]["cpu_s_median"]
                                              / report["others_idle"]["cpu_s_median"] - 1), 1)
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
