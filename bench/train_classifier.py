"""Train the shipped wrinkle classifier (``perception/models/wrinkle_svm.npz``) on varied rendered scans.

Scenes come from both renderers: the simulator (``drivers.sim.random_scenario`` + ``render_scan``) and the
independent ``bench/alt_render.py``; their textures, lights, noise, cloth sizes and camera poses are all
drawn at random. Labels are the true wrinkle segments (cells within max(2 mm, width / 3) of the ridge line,
including folds on bumps: the classifier finds discontinuities, Q is what suppresses those on bumps).

    python bench/train_classifier.py [--sim 24] [--alt 24] [--out perception/models/wrinkle_svm.npz]

Seeds: training uses seeds 1000+ (sim) and 2000+ (alt); ``bench/perception.py`` evaluates on seeds below
1000, so no evaluation scene is ever trained on.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from _project import ROOT, sibling as _sibling  # noqa: E402  (first: the package, not this file)

import numpy as np  # noqa: E402

from perception.scan import load_scan  # noqa: E402
from perception.training import label_from_segments, prepare, samples_from_scan, train_from_samples  # noqa: E402


def sim_scene(seed: int, out: Path, **kw) -> Path:
    """Render simulator scene ``seed`` into ``out`` (kept if already there)."""
    if not (out / "truth.json").is_file():
        from drivers.sim.scan import render_scan
        from drivers.sim.scenario import random_scenario

        render_scan(random_scenario(seed, **kw), out)
    return out


def alt_scene(seed: int, out: Path, **kw) -> Path:
    if not (out / "truth.json").is_file():
        _sibling("alt_render").render(seed, out, **kw)
    return out


def truth_segments(scan_dir: Path, permanent_only: bool = False) -> list:
    t = json.loads((scan_dir / "truth.json").read_text())
    out = []
    for w in t["wrinkles"]:
        if permanent_only and w.get("on_bump"):
            continue
        if w.get("max_height", w.get("height", 1.0)) <= 0.0005:
            continue
        out.append((tuple(w["p0"]), tuple(w["p1"]), float(w.get("width", 0.006))))
    return out


def label_cells(scan_dir: Path, hm) -> np.ndarray:
    cells = np.zeros(hm.shape, bool)
    for p0, p1, width in truth_segments(scan_dir):
        cells |= label_from_segments([(p0, p1)], hm, halfwidth=max(0.002, width / 3))
    return cells


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sim", type=int, default=24, help="simulator scenes")
    ap.add_argument("--sim-patterned", type=int, default=12, help="simulator scenes with stripes or print")
    ap.add_argument("--alt", type=int, default=24, help="alt_render scenes")
    ap.add_argument("--data", default="/tmp/ironing-train", help="where rendered scenes are cached")
    ap.add_argument("--out", default=str(ROOT / "perception/models/wrinkle_svm.npz"))
    ap.add_argument("--components", type=int, default=300)
    ap.add_argument("--C", type=float, default=1.0)
    ap.add_argument("--sift-source", choices=("combined", "ratio", "both"), default="combined",
                    help="image the SIFT descriptor is taken from (log combined image, log ratio, or both)")
    args = ap.parse_args(argv)
    data = Path(args.data)
    dirs = [sim_scene(1000 + i, data / f"sim_{1000 + i}") for i in range(args.sim)]
    dirs += [sim_scene(1500 + i, data / f"sim_patterned_{1500 + i}", textures=("stripes", "print"))
             for i in range(args.sim_patterned)]
    dirs += [alt_scene(2000 + i, data / f"alt_{2000 + i}") for i in range(args.alt)]
    rng = np.random.default_rng(0)
    samples = []
    t0 = time.perf_counter()
    for d in dirs:
        scan = load_scan(d)
        hm, disc, cloth, fm = prepare(scan)
        samples.append(samples_from_scan(scan, label_cells(d, hm), hm, disc, cloth, fm, rng,
                                         sift_source=args.sift_source))
    t1 = time.perf_counter()
    model = train_from_samples(samples, C=args.C, n_components=args.components, sift_source=args.sift_source)
    model.save(args.out)
    n = sum(len(s.y) for s in samples)
    print(json.dumps({"scenes": len(dirs), "samples": n, "positives": int(sum(s.y.sum() for s in samples)),
                      "candidate_threshold": model.candidate_threshold, "features_s": round(t1 - t0, 2),
                      "fit_s": round(time.perf_counter() - t1, 2), "model": args.out}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
