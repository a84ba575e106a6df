"""Quality and speed of the perception pipeline on rendered scenes, per renderer and condition class (JSON).

    python bench/perception.py [--mixed 20] [--per-class 10] [--baseline 3] [--model FILE]

Scenes (``bench/scenes.py``): from each renderer (``sim``: the simulator; ``alt_render``: the independent
``bench/alt_render.py``) ``--mixed`` scenes of the whole envelope and ``--per-class`` scenes of each condition
class (dark, striped, plaid, print, subtle, curved, askew, unequal_lamps), evaluation seeds only.

Scoring: ``bench/scoring.py`` (found / true wrinkles, false length, folds on bumps, the cloth's edge, bumps,
height map, outline).

Speed: median seconds per stage over every 12-frame 640x480 scan analysed. The literal pipeline (OpenCV SIFT
at every cell + exact RBF SVM on all of them, trained on samples of the same kind) runs on the first
``--baseline`` mixed scenes of each renderer, interleaved in the same run with ours on the same scenes;
``speedup`` is the ratio of their medians. ``load_average`` is ``os.getloadavg()`` at the start and the end
(other work on the machine slows both).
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
from perception.classifier import PixelClassifier  # noqa: E402
from perception.config import AnalysisConfig  # noqa: E402
from perception.scan import load_scan  # noqa: E402

SOURCE_NAMES = {"sim": "sim", "alt": "alt_render"}

_scoring = _sibling("scoring")
outline_iou, prf, score, summarise, true_height = (_scoring.outline_iou, _scoring.prf, _scoring.score,
                                                   _scoring.summarise, _scoring.true_height)


def analyse_scene(d: Path, cfg: AnalysisConfig, clf) -> tuple[dict, dict]:
    """Score row and stage timings of one scene."""
    scan = load_scan(d)
    an = A.analyze(scan, cfg, clf)
    truth = json.loads((d / "truth.json").read_text())
    r = score(an.to_json(), truth)
    gt = true_height(d, an.height_map)
    e = (an.height_map.height - gt)[an.height_map.valid] if gt is not None else np.zeros(1)
    r["height_rms_mm"] = float(np.sqrt(np.mean(e ** 2)) * 1000)
    r["outline_iou"] = outline_iou(an.cloth, truth, scan.work_area)
    r["scene"] = d.name
    return r, an.timings


# ----------------------------------------------------------------------------------------- the literal pipeline
def literal_baseline(train_dirs, eval_dirs, cfg, clf) -> dict:
    """OpenCV SIFT at every cell + exact RBF SVM, trained on samples of the same kind; timed per scan against
    ours on the same scans, interleaved."""
    from sklearn.svm import SVC

    from perception.bumps import BumpParams, find_bumps
    from perception.classifier import sift_at
    from perception.training import find_label_file, label_from_image, load_label_png, prepare, samples_from_scan

    rng = np.random.default_rng(0)
    X, y = [], []
    for d in train_dirs:
        scan = load_scan(d)
        hm, disc, cloth, fm = prepare(scan, cfg)
        label = label_from_image(load_label_png(find_label_file(None, d), scan.image_shape), hm, scan)
        s = samples_from_scan(scan, label, hm, disc, cloth, fm, rng, n_pos=150, n_random=150, n_hard=200)
        X.append(sift_at(fm.sift_image, s.rows, s.cols, 12.0))
        y.append(s.y)
    svc = SVC(kernel="rbf", gamma="scale", C=1.0, class_weight="balanced").fit(np.concatenate(X), np.concatenate(y))
    rows, secs, ours = [], [], []
    for d in eval_dirs:
        scan = load_scan(d)
        t0 = time.perf_counter()
        hm, disc, cloth, fm = prepare(scan, cfg)
        rr, cc = np.nonzero(disc.valid)
        S = np.zeros(hm.shape, np.float32)
        for i in range(0, len(rr), 20000):
            f = svc.decision_function(sift_at(fm.sift_image, rr[i:i + 20000], cc[i:i + 20000], 12.0))
            S[rr[i:i + 20000], cc[i:i + 20000]] = 1 / (1 + np.exp(-f))
        bumps, _ = find_bumps(hm, BumpParams())
        wr = A.wrinkles_from_scores(S, cloth, hm, cfg, bumps, disc)
        secs.append(time.perf_counter() - t0)
        js = {"threshold": cfg.threshold, "bumps": [b.to_json() for b in bumps], "wrinkles": [w.to_json() for w in wr]}
        rows.append(score(js, json.loads((d / "truth.json").read_text())))
        ours.append(A.analyze(scan, cfg, clf).timings["total"])
    return {"scenes": len(eval_dirs), "support_vectors": int(svc.n_support_.sum()),
            "wrinkle_f1": round(prf(rows)[2], 4), "total_s_median": round(statistics.median(secs), 3),
            "ours_total_s_median": round(statistics.median(ours), 3),
            "speedup": round(statistics.median(secs) / max(statistics.median(ours), 1e-9), 1)}


def main(argv=None) -> int:
    sc = _sibling("scenes")
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sc.add_scene_arguments(ap, mixed=20, per_class=10)
    ap.add_argument("--baseline", type=int, default=3, help="mixed scenes per renderer for the literal pipeline")
    ap.add_argument("--train-data", default="/tmp/ironing-train", help="training scenes of the literal pipeline")
    ap.add_argument("--stride", type=int, default=AnalysisConfig().stride)
    ap.add_argument("--model", default="", help="classifier model file (default: the shipped one)")
    ap.add_argument("--min-standing", type=float, default=AnalysisConfig().min_standing,
                    help="m; AnalysisConfig.min_standing (0: off)")
    args = ap.parse_args(argv)
    data = Path(args.data)
    cfg = AnalysisConfig(stride=args.stride, model=args.model, min_standing=args.min_standing)
    clf = PixelClassifier.load(args.model or None)
    result = {"command": " ".join(["python", "bench/perception.py"] + (sys.argv[1:] if argv is None else list(argv))),
              "load_average": {"start": [round(v, 2) for v in os.getloadavg()]},
              "config": {"stride": args.stride, "min_standing": cfg.min_standing, "cell": cfg.cell, "voxel": cfg.voxel,
                         "model": args.model or "shipped", "sift_source": clf.sift_source,
                         "use_height": clf.use_height}}
    timings, per_scene = [], {}
    for source in args.sources:
        out = {}
        for name in ["mixed"] + list(args.classes):
            n = args.mixed if name == "mixed" else args.per_class
            rows = []
            for d in sc.eval_scenes(data, source, name, n, args.min_wrinkles):
                r, t = analyse_scene(d, cfg, clf)
                rows.append(r)
                timings.append(t)
            if rows:
                out[name] = summarise(rows)
                per_scene[f"{source}/{name}"] = [{k: r[k] for k in ("scene", "true", "found", "reported", "reported_true")}
                                                 for r in rows if r["found"] < r["true"] or r["reported_true"] < r["reported"]]
        classes = [v for k, v in out.items() if k != "mixed"]
        if classes:
            out["worst_class_f1"] = min(v["wrinkle_f1"] for v in classes)
        result[SOURCE_NAMES[source]] = out
    if timings:
        result["stage_s_median"] = {k: round(statistics.median(t[k] for t in timings), 4) for k in timings[0]}
        result["scans_timed"] = len(timings)
    if args.baseline:
        ev = [d for s in args.sources for d in sc.eval_scenes(data, s, "mixed", args.baseline)]
        train = [d for s in args.sources for d in sc.train_scenes(Path(args.train_data), s, "mixed", 4)]
        result["literal_baseline"] = literal_baseline(train, ev, cfg, clf)
    result["load_average"]["end"] = [round(v, 2) for v in os.getloadavg()]
    result["imperfect_scenes"] = per_scene
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
