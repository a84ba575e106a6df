"""Wrinkle scores of several classifier models on the evaluation scenes of ``bench/perception.py`` (JSON).

    python bench/perception_models.py MODEL [MODEL ...] [--mixed 6] [--per-class 5] [--stages DIR] [--noisy-or]

``MODEL`` is a model file or ``shipped``. Per scene, what does not depend on the model is computed once and
cached in ``--stages`` (keyed by the scene's render stamp and the source of the modules of those stages):
the fused height map, the bumps, the light images, the cloth mask and outline, the height evidence H and the
classifier's feature maps with both images' dense SIFT (12 cells). Then, per model, the score map
(:meth:`perception.classifier.PixelClassifier.score_map` on those feature maps), the segments stage
(:func:`perception.analysis.wrinkles_from_scores`) and the bench's scoring (``bench/scoring.py``): the same
functions and arguments as :func:`perception.analysis.analyze` with the shipped config, so the figures are
``bench/perception.py --baseline 0``'s digit for digit (wrinkles, false length, folds on bumps, bumps; not
the height map's error or the outline, which no model changes), at the cost of the classifier and segments
stages only, per model. Models trained with ``use_height`` are not supported (their feature maps differ).

Output: ``{"command", "load_average", "models": {MODEL: {"<source>/<class>": {"wrinkle_f1", "precision",
"found", "true", "reported", "reported_true", "false_length_m", "fold_on_bump_above", "bump_recall",
"imperfect": [[scene, found, true, reported_true, reported], ...]}}}}``; a line per class on stderr.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import pickle
import sys
from pathlib import Path

from _project import ROOT, sibling as _sibling  # noqa: E402  (first: the package, not this file)

from perception import analysis as A  # noqa: E402
from perception.classifier import PixelClassifier, feature_maps  # noqa: E402
from perception.config import AnalysisConfig  # noqa: E402
from perception.fusion import fuse_height_map  # noqa: E402
from perception.scan import load_scan  # noqa: E402
from perception.standing import height_score  # noqa: E402

STAGE_FILES = ("fusion", "bumps", "bumpsplit", "discontinuity", "outline", "classifier", "dsift", "scan",
               "standing", "config")
SIFT = (("combined", "ratio"), 12.0)  # every shipped or trained model reads these (training.SIFT_SIZE); a
# model's extra descriptors (extra_sift: the shipped one reads the ratio's at size 6) are made when first read


def _key(d: Path) -> str:
    h = hashlib.sha1()
    for name in STAGE_FILES:
        h.update((ROOT / "perception" / f"{name}.py").read_bytes())
    h.update((d / "render.json").read_bytes())
    return h.hexdigest()[:16]


def stages(d: Path, cfg: AnalysisConfig, cache: Path) -> dict:
    """What :func:`perception.analysis.analyze` computes before the classifier, and the feature maps (cached)."""
    f = cache / f"{d.name}-{_key(d)}.pkl"
    if f.is_file():
        return pickle.loads(f.read_bytes())
    scan = load_scan(d)
    hm = fuse_height_map(scan.depth_frames, scan.work_area, cell=cfg.cell, voxel=cfg.voxel)
    bumps, curv = A.bumps_of(hm, cfg)
    disc, cloth, outline = A.lights_of(scan, hm)
    fm = feature_maps(disc, None, SIFT)
    for source in SIFT[0]:
        fm.dense_sift(source, SIFT[1])
    H = height_score(hm, cloth, k=cfg.standing_sigmas) * cloth if cfg.standing_sigmas > 0 else None
    st = {"hm": hm, "bumps": bumps, "curv": curv, "disc": disc, "cloth": cloth, "outline": outline, "fm": fm, "H": H}
    cache.mkdir(parents=True, exist_ok=True)
    f.write_bytes(pickle.dumps(st))
    return st


def analysis_json(st: dict, cfg: AnalysisConfig, clf: PixelClassifier, noisy_or: bool = False) -> dict:
    """The analysis of a scene's cached stages with ``clf`` (stages 4-5 of :func:`perception.analysis.analyze`);
    ``noisy_or``: the segments stage is handed 1 - (1 - S)(1 - H) in place of S (measured, not shipped)."""
    S = clf.score_map(st["disc"], mask=st["cloth"], stride=cfg.stride, hm=st["hm"], fm=st["fm"]) * st["cloth"]
    if noisy_or and st["H"] is not None:
        S = (1 - (1 - S) * (1 - st["H"])) * st["cloth"]
    w = A.wrinkles_from_scores(S, st["cloth"], st["hm"], cfg, st["bumps"], st["disc"], st["outline"], st["H"])
    return A.Analysis(st["bumps"], w, cfg, st["hm"], st["curv"], st["disc"], S, st["cloth"], st["outline"],
                      {}).to_json()


def main(argv=None) -> int:
    sc, scoring = _sibling("scenes"), _sibling("scoring")
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("models", nargs="+", help="model files, or 'shipped'")
    sc.add_scene_arguments(ap, mixed=6, per_class=5)
    ap.add_argument("--stages", default="/tmp/ironing-bench-models", help="where the model-free stages are cached")
    ap.add_argument("--noisy-or", action="store_true",
                    help="experiment: the segments stage reads 1 - (1 - S)(1 - H) for S (mask and R), not S")
    args = ap.parse_args(argv)
    cfg = AnalysisConfig()
    clfs = [PixelClassifier.load(None if m == "shipped" else m) for m in args.models]
    if any(c.use_height for c in clfs):
        raise SystemExit("models trained with use_height are not supported here (bench/perception.py --model)")
    out = {"command": " ".join(["python", "bench/perception_models.py"] + (sys.argv[1:] if argv is None else list(argv))),
           "load_average": {"start": [round(v, 2) for v in os.getloadavg()]}, "models": {m: {} for m in args.models}}
    for source in args.sources:
        for name in ["mixed"] + list(args.classes):
            n = args.mixed if name == "mixed" else args.per_class
            rows = {m: [] for m in args.models}
            for d in sc.eval_scenes(Path(args.data), source, name, n, args.min_wrinkles):
                st = stages(d, cfg, Path(args.stages))
                truth = json.loads((d / "truth.json").read_text())
                for m, clf in zip(args.models, clfs):
                    r = scoring.score(analysis_json(st, cfg, clf, args.noisy_or), truth)
                    r["height_rms_mm"], r["scene"] = 0.0, d.name
                    rows[m].append(r)
            if not n:
                continue
            for m in args.models:
                s, rs = scoring.summarise(rows[m]), rows[m]
                out["models"][m][f"{source}/{name}"] = {
                    "wrinkle_f1": s["wrinkle_f1"], "precision": s["precision"], "found": sum(r["found"] for r in rs),
                    "true": s["wrinkles"], "reported": sum(r["reported"] for r in rs),
                    "reported_true": sum(r["reported_true"] for r in rs), "false_length_m": s["false_length_m"],
                    "fold_on_bump_above": s["fold_on_bump_above"], "bump_recall": s["bump_recall"],
                    "imperfect": [[r["scene"], r["found"], r["true"], r["reported_true"], r["reported"]] for r in rs
                                  if r["found"] < r["true"] or r["reported_true"] < r["reported"]]}
            print(f"{source}/{name:14s}", "  ".join(
                "{wrinkle_f1:.2f} {found}/{true} false {false_length_m} m".format(**out["models"][m][f"{source}/{name}"])
                for m in args.models), file=sys.stderr, flush=True)
    out["load_average"]["end"] = [round(v, 2) for v in os.getloadavg()]
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
