"""Speed of the surface analysis per stage, this tree against a git ref, in the same run (JSON).

    python bench/analysis_speed.py [--before main] [--every 4] [--data /tmp/ironing-bench] [--repeat 1]

The ``perception`` package of ``--before`` (a commit, branch or tag of this repository) is extracted with
``git archive`` into a temporary folder and imported under another name, so both versions of
``perception.analyze`` run in one process on the same scans, interleaved (the order alternates from scene
to scene: the machine's speed drifts over minutes, and a stage measured first pays for the cold caches).

Scenes: the cached scan directories under ``--data`` (what ``bench/perception.py`` renders there; nothing is
rendered here), every ``--every``-th in name order.

Per stage (``Analysis.timings``: fusion, bumps, discontinuity, classifier, height, segments, total; a version
without a stage, such as one that timed the height evidence inside ``segments``, has ``null`` there) the
median over the scenes of

- ``wall_s``: seconds of the stage as ``analyze`` times it (``time.perf_counter``): each stage's own time on
  its thread, ``total`` the analysis' wall time (stages that overlap add up to more);
- ``cpu_s``: CPU seconds of the process over the stage (every thread: the fusion's, the dense SIFT's and
  OpenCV's), from a second run of the same scan in which the analysis module's clock is
  ``time.process_time`` and its stages run in series (``analysis.OVERLAP = False`` where the version has
  it: a process's CPU time cannot be split between overlapping stages), ``total`` the sum.

Wall time depends on what else the machine runs; CPU time much less, so compare ``cpu_s`` first.
``load_average`` is ``os.getloadavg()`` at the start and the end.

``identical`` counts the scenes on which both versions gave the same results, each compared exactly
(``numpy.array_equal`` for arrays, ``==`` for the JSON of bumps, wrinkles and the cloth's outline): the
height map (heights and validity), the curvature maps, the bumps, the normalised light images, the cloth
mask, the score map, the wrinkles and the outline. ``different`` lists the scenes and maps that differ.

Output: one JSON object on stdout::

    {"command": ..., "before": {"ref": ..., "commit": ...}, "after": {"commit": ..., "dirty": bool},
     "scenes": N, "load_average": {"start": [...], "end": [...]},
     "stages": {"fusion": {"before": {"cpu_s": .., "wall_s": ..}, "after": {...}, "cpu_speedup": ..,
                           "wall_speedup": ..}, ...},
     "identical": {"height_map": N, ...}, "different": [{"scene": .., "maps": [...]}, ...]}
"""

from __future__ import annotations

import argparse
import importlib
import io
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
import types
from pathlib import Path

from _project import ROOT  # noqa: E402  (first: the package, not this file)

import numpy as np  # noqa: E402

STAGES = ("fusion", "bumps", "discontinuity", "classifier", "height", "segments", "total")


def load_ref(ref: str, into: Path, name: str = "perception_before"):
    """The ``perception`` package as of git ``ref``, imported as ``name`` (its imports are relative)."""
    blob = subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", ref, "perception"],
                          check=True, capture_output=True).stdout
    with tarfile.open(fileobj=io.BytesIO(blob)) as tar:
        tar.extractall(into, filter="data")
    (into / "perception").rename(into / name)
    sys.path.insert(0, str(into))
    try:
        return importlib.import_module(f"{name}.analysis")
    finally:
        sys.path.remove(str(into))


def _git(*args) -> str:
    return subprocess.run(["git", "-C", str(ROOT), *args], check=True, capture_output=True, text=True).stdout.strip()


def _cpu_clock_run(module, scan, cfg, clf):
    """``module.analyze`` with the module's clock replaced by the process's CPU time: its timings in CPU s."""
    real, overlap = module.time, getattr(module, "OVERLAP", None)
    module.time = types.SimpleNamespace(perf_counter=time.process_time)
    if overlap is not None:
        module.OVERLAP = False
    try:
        return module.analyze(scan, cfg, clf)
    finally:
        module.time = real
        if overlap is not None:
            module.OVERLAP = overlap


def _median(values: list) -> float | None:
    """Median of the values, rounded to 0.1 ms; None when the version does not time this stage."""
    return None if any(v is None for v in values) else round(statistics.median(values), 4)


def compare(a, b) -> list[str]:
    """Names of the results on which two analyses of one scan differ (empty: identical)."""
    checks = {
        "height_map": (np.array_equal(a.height_map.height, b.height_map.height)
                       and np.array_equal(a.height_map.valid, b.height_map.valid)
                       and tuple(a.height_map.origin) == tuple(b.height_map.origin)),
        "curvature": all(np.array_equal(getattr(a.curvature, k), getattr(b.curvature, k))
                         for k in ("shape_index", "curvedness", "smoothed")),
        "bumps": [x.to_json() for x in a.bumps] == [x.to_json() for x in b.bumps]
        and all(np.array_equal(x.region, y.region) for x, y in zip(a.bumps, b.bumps)),
        "discontinuity": all(np.array_equal(getattr(a.discontinuity, k), getattr(b.discontinuity, k))
                             for k in ("norm1", "norm2", "combined", "valid")),
        "cloth_mask": np.array_equal(a.cloth_mask, b.cloth_mask),
        "score_map": np.array_equal(a.score_map, b.score_map),
        "wrinkles": [w.to_json() for w in a.wrinkles] == [w.to_json() for w in b.wrinkles],
        "cloth": a.cloth.to_json() == b.cloth.to_json(),
    }
    return [k for k, same in checks.items() if not same]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", default="main", help="git ref whose perception package is the 'before'")
    ap.add_argument("--data", default="/tmp/ironing-bench", help="cached scan directories")
    ap.add_argument("--every", type=int, default=4, help="every n-th cached scene, in name order")
    ap.add_argument("--limit", type=int, default=0, help="at most this many scenes (0: all selected)")
    ap.add_argument("--repeat", type=int, default=1, help="runs of each version per scene and clock")
    args = ap.parse_args(argv)

    from perception import analysis as after
    from perception.classifier import PixelClassifier
    from perception.config import AnalysisConfig
    from perception.scan import load_scan

    scenes = sorted(d for d in Path(args.data).iterdir() if (d / "scan.yaml").is_file())[::max(1, args.every)]
    if args.limit:
        scenes = scenes[:args.limit]
    result = {"command": " ".join(["python", "bench/analysis_speed.py"] + (sys.argv[1:] if argv is None else list(argv))),
              "load_average": {"start": [round(v, 2) for v in os.getloadavg()]}}
    with tempfile.TemporaryDirectory(prefix="analysis-speed-") as tmp:
        before = load_ref(args.before, Path(tmp))
        result["before"] = {"ref": args.before, "commit": _git("rev-parse", args.before)}
        result["after"] = {"commit": _git("rev-parse", "HEAD"),
                           "dirty": bool(_git("status", "--porcelain", "--", "perception"))}
        versions = {"before": before, "after": after}
        cfg = {"before": importlib.import_module(before.__package__ + ".config").AnalysisConfig(),
               "after": AnalysisConfig()}
        clf = {"before": importlib.import_module(before.__package__ + ".classifier").PixelClassifier.load(None),
               "after": PixelClassifier.load(None)}
        times = {v: {"cpu": [], "wall": []} for v in versions}
        identical = {}
        different = []
        for i, d in enumerate(scenes):
            scan = load_scan(d)
            order = ("before", "after") if i % 2 == 0 else ("after", "before")
            out = {}
            for _ in range(max(1, args.repeat)):
                for v in order:
                    an = versions[v].analyze(scan, cfg[v], clf[v])
                    times[v]["wall"].append(an.timings)
                    out[v] = an
                for v in order:
                    times[v]["cpu"].append(_cpu_clock_run(versions[v], scan, cfg[v], clf[v]).timings)
            diff = compare(out["before"], out["after"])
            for k in ("height_map", "curvature", "bumps", "discontinuity", "cloth_mask", "score_map", "wrinkles",
                      "cloth"):
                identical[k] = identical.get(k, 0) + (k not in diff)
            if diff:
                different.append({"scene": d.name, "maps": diff})
    stages = {}
    for s in STAGES:
        row = {}
        for v in versions:
            row[v] = {c + "_s": _median([t.get(s) for t in times[v][c]]) for c in ("cpu", "wall")}
        for c in ("cpu", "wall"):
            a, b = row["after"][c + "_s"], row["before"][c + "_s"]
            row[c + "_speedup"] = round(b / max(a, 1e-9), 2) if a is not None and b is not None else None
        stages[s] = row
    result.update({"scenes": len(scenes), "stages": stages, "identical": identical, "different": different})
    result["load_average"]["end"] = [round(v, 2) for v in os.getloadavg()]
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
