"""Which image the SIFT descriptor is taken from: every choice trained and scored on the same scenes (JSON).

    python bench/sift_sources.py [--sources combined ratio both ...] [--mixed 12] [--per-class 8]

For each source of ``perception.features.SOURCES`` (or ``--sources``) a classifier is trained exactly as
``bench/train_classifier.py`` trains the shipped one (same training scenes, samples, seed), and the whole
analysis is run with it on the evaluation scenes of ``bench/perception.py`` (the fusion, bumps and cloth mask,
which do not depend on the source, once per scene). Printed per source: wrinkle F1 per renderer and
condition class (scored as ``bench/perception.py`` scores), the worst class, and the classifier's median
seconds per scan.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

from _project import sibling as _sibling  # noqa: E402  (first: the package, not this file)

import numpy as np  # noqa: E402

from perception import analysis as A  # noqa: E402
from perception.bumps import BumpParams, find_bumps  # noqa: E402
from perception.config import AnalysisConfig  # noqa: E402
from perception.features import SIFT_IMAGES, SOURCES, source_images  # noqa: E402
from perception.scan import load_scan  # noqa: E402
from perception.training import (Samples, find_label_file, label_from_image, load_label_png, prepare,  # noqa: E402
                                 samples_from_scan, train_from_samples)

_scoring = _sibling("scoring")
prf, score = _scoring.prf, _scoring.score


def _columns(source: str) -> np.ndarray:
    """Columns of the all-images feature rows (every image's SIFT in SIFT_IMAGES order, then the scalars)."""
    cols = [np.arange(128) + 128 * SIFT_IMAGES.index(n) for n in source_images(source)]
    cols.append(np.arange(17) + 128 * len(SIFT_IMAGES))
    return np.concatenate(cols)


def _training_samples(train: list[Path], cfg: AnalysisConfig, cache: Path | None) -> list[Samples]:
    """One pass over the training scenes: the samples' features for every image at once (or the cache's)."""
    names = [d.name for d in train]
    if cache and cache.is_file():
        z = np.load(cache, allow_pickle=False)
        if list(z["names"]) == names:
            return [Samples(z[f"X{i}"], z[f"y{i}"], z[f"p{i}"], z[f"r{i}"], z[f"c{i}"]) for i in range(len(names))]
    rng = np.random.default_rng(0)
    pooled = []
    for i, d in enumerate(train):
        scan = load_scan(d)
        hm, disc, cloth, fm = prepare(scan, cfg)
        label = label_from_image(load_label_png(find_label_file(None, d), scan.image_shape), hm, scan)
        pooled.append(samples_from_scan(scan, label, hm, disc, cloth, fm, rng, sift_source="+".join(SIFT_IMAGES)))
        print(f"train [{i + 1}/{len(train)}] {d.name}", file=sys.stderr)
    if cache:
        arrays = {f"{k}{i}": v for i, s in enumerate(pooled)
                  for k, v in (("X", s.X), ("y", s.y), ("p", s.ridge_pos), ("r", s.rows), ("c", s.cols))}
        np.savez(cache, names=np.array(names), **arrays)
    return pooled


def main(argv=None) -> int:
    sc = _sibling("scenes")
    tc = _sibling("train_classifier")
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sources", nargs="+", default=list(SOURCES))
    ap.add_argument("--mixed", type=int, default=12, help="evaluation scenes of the whole envelope, per renderer")
    ap.add_argument("--per-class", type=int, default=8, help="evaluation scenes of each class, per renderer")
    ap.add_argument("--train-mixed", type=int, default=16)
    ap.add_argument("--train-per-class", type=int, default=3)
    ap.add_argument("--data", default="/tmp/ironing-bench")
    ap.add_argument("--train-data", default="/tmp/ironing-train")
    ap.add_argument("--cache", help="file keeping the training samples between runs (.npz)")
    ap.add_argument("--save-models", metavar="DIR", help="also write each source's model to DIR/<source>.npz")
    args = ap.parse_args(argv)
    load0 = os.getloadavg()
    cfg = AnalysisConfig()
    for src in args.sources:
        source_images(src)  # an unknown source fails here, not after the features
    pooled = _training_samples(tc.training_scenes(Path(args.train_data), args.train_mixed, args.train_per_class),
                               cfg, Path(args.cache) if args.cache else None)

    models = {}
    for src in args.sources:
        cols = _columns(src)
        models[src] = train_from_samples([Samples(s.X[:, cols], s.y, s.ridge_pos, s.rows, s.cols) for s in pooled],
                                         sift_source=src)
        print(f"fitted {src}", file=sys.stderr)
        if args.save_models:
            models[src].save(Path(args.save_models) / f"{src}.npz")
    rows = {src: {} for src in args.sources}
    secs = {src: [] for src in args.sources}
    for source in sc.SOURCES:
        for name in ["mixed"] + list(sc.CLASSES):
            for d in sc.eval_scenes(Path(args.data), source, name, args.mixed if name == "mixed" else args.per_class):
                scan = load_scan(d)
                truth = json.loads((d / "truth.json").read_text())
                hm, disc, cloth, fm = prepare(scan, cfg)
                bumps, _ = find_bumps(hm, BumpParams(cfg.bump_scale, (-0.125, 1.0), cfg.bump_min_height,
                                                     cfg.bump_min_curvedness, cfg.bump_min_volume))
                for src, model in models.items():
                    t0 = time.perf_counter()
                    S = model.score_map(disc, mask=cloth, stride=cfg.stride, fm=fm) * cloth
                    secs[src].append(time.perf_counter() - t0)
                    wr = A.wrinkles_from_scores(S, cloth, hm, cfg, bumps, disc)
                    js = {"threshold": cfg.threshold, "bumps": [b.to_json() for b in bumps],
                          "wrinkles": [w.to_json() for w in wr]}
                    rows[src].setdefault(f"{source}/{name}", []).append(score(js, truth))
                print(f"eval {d.name}", file=sys.stderr)
    out = {"command": " ".join(["python", "bench/sift_sources.py"] + (sys.argv[1:] if argv is None else list(argv))),
           "load_average": {"start": [round(v, 2) for v in load0]}, "sources": {}}
    for src in args.sources:
        f1 = {k: round(prf(v)[2], 4) for k, v in rows[src].items()}
        classes = [v for k, v in f1.items() if not k.endswith("/mixed")]
        out["sources"][src] = {"wrinkle_f1": f1, "worst_class_f1": min(classes) if classes else None,
                               "mean_class_f1": round(float(np.mean(classes)), 4) if classes else None,
                               "false_length_m": round(sum(r["false_length_m"] for v in rows[src].values() for r in v), 2),
                               "classifier_s_median": round(statistics.median(secs[src]), 4)}
    out["load_average"]["end"] = [round(v, 2) for v in os.getloadavg()]
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
