"""Quality and speed of the perception pipeline on rendered scenes; prints one JSON document.

    python bench/perception.py [--sim 30] [--alt 30] [--baseline 4]

Scenes: simulator seeds 0.. and alt_render seeds 0.. (training uses 1000+ / 2000+). Scoring (issue 5), with
a 1.5 cm tolerance: a true permanent wrinkle is found when >= 70% of its length lies within 1.5 cm of a
reported wrinkle at or above threshold; a reported wrinkle is a false positive when < 70% of it lies within
1.5 cm of a true permanent wrinkle. ``fold_on_bump_above`` counts reported wrinkles lying (>= 70%) on a fold
that rides on a bump (must be 0). A true bump (height >= 5 mm) is recalled when a reported centre lies within
max(2.5 cm, its largest sigma). ``height_rms_mm`` compares the fused height map with the true surface.

Speed: median per-stage seconds over the 12-frame 640x480 scans. The literal pipeline (dense SIFT at every
cell + exact RBF SVM on all of them, trained on the same samples) is run on the first ``--baseline`` scenes
of each renderer in the same run, against ours on the same scenes.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time
from pathlib import Path

from _project import sibling as _sibling  # noqa: E402  (first: the package, not this file)

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from perception import analysis as A  # noqa: E402
from perception.config import AnalysisConfig  # noqa: E402
from perception.outline import rasterize  # noqa: E402
from perception.scan import load_scan  # noqa: E402

TOL = 0.015


def _frac_near(p0, p1, segs, tol=TOL) -> float:
    """Fraction of segment p0-p1 within tol of the union of segs."""
    if not segs:
        return 0.0
    t = np.linspace(0, 1, 50)[:, None]
    pts = np.asarray(p0) * (1 - t) + np.asarray(p1) * t
    best = np.full(len(pts), np.inf)
    for a, b in segs:
        a, b = np.asarray(a, float), np.asarray(b, float)
        ab = b - a
        tt = np.clip(((pts - a) @ ab) / max(ab @ ab, 1e-12), 0, 1)
        best = np.minimum(best, np.linalg.norm(pts - (a + tt[:, None] * ab), axis=1))
    return float(np.mean(best <= tol))


def score(analysis_json: dict, truth: dict) -> dict:
    thr = analysis_json["threshold"]
    rep = [(w["p0"], w["p1"]) for w in analysis_json["wrinkles"] if w["probability"] >= thr]
    perm = [(w["p0"], w["p1"]) for w in truth["wrinkles"]
            if not w.get("on_bump") and w.get("max_height", w.get("height", 1)) > 0.0005]
    folds = [(w["p0"], w["p1"]) for w in truth["wrinkles"] if w.get("on_bump")]
    found = sum(_frac_near(a, b, rep) >= 0.7 for a, b in perm)
    tp_rep = sum(_frac_near(a, b, perm) >= 0.7 for a, b in rep)
    on_fold = sum(_frac_near(a, b, folds) >= 0.7 and _frac_near(a, b, perm) < 0.7 for a, b in rep)
    tb = [b for b in truth["bumps"] if b["height"] >= 0.005]
    rb = analysis_json["bumps"]
    bfound = sum(any(math.dist(b["center"], r["center"]) <= max(0.025, max(b["sigma"])) for r in rb) for b in tb)
    return {"true": len(perm), "found": int(found), "reported": len(rep), "reported_true": int(tp_rep),
            "fold_on_bump_above": int(on_fold), "bumps_true": len(tb), "bumps_found": int(bfound)}


def f1(rows) -> float:
    t = sum(r["true"] for r in rows)
    f = sum(r["found"] for r in rows)
    rep = sum(r["reported"] for r in rows)
    rt = sum(r["reported_true"] for r in rows)
    rec = f / t if t else 1.0
    prec = rt / rep if rep else 1.0
    return 2 * prec * rec / (prec + rec) if prec + rec else 0.0


def true_height(scan_dir: Path, hm) -> np.ndarray | None:
    f = scan_dir / "truth_height.npy"
    if f.is_file():  # alt_render: 1 mm grid over the work area
        g = np.load(f)
        return cv2.resize(g, (hm.shape[1], hm.shape[0]), interpolation=cv2.INTER_AREA)
    truth = json.loads((scan_dir / "truth.json").read_text())
    if truth.get("format") == "ironing-sim-truth/1":
        from drivers.sim.cloth import Cloth
        from drivers.sim.scenario import random_scenario

        cloth = Cloth.from_scenario(random_scenario(int(truth["seed"])))
        X, Y = hm.cell_centers()
        return cloth.surface_at(np.stack([X.ravel(), Y.ravel()], 1)).reshape(hm.shape)
    return None


def true_cloth_polygon(truth: dict) -> list | None:
    """The true cloth's corners in the table frame: an ``outline``, a rotated rectangle (centre, size, angle or
    pose) or an axis-aligned one (min, max); None if the truth does not say."""
    c = truth.get("cloth", {})
    if "outline" in c:
        return [tuple(p) for p in c["outline"]]
    if "size" in c and ("center" in c or "pose" in c or "min" in c):
        pose = c.get("pose", {})
        if "center" in c:
            cx, cy = c["center"]
        elif "offset" in pose:
            cx, cy = pose["offset"]
        else:
            cx, cy = (c["min"][0] + c["max"][0]) / 2, (c["min"][1] + c["max"][1]) / 2
        ang = c.get("angle", math.radians(pose.get("angle_deg", 0.0)) if pose else 0.0)
        ca, sa = math.cos(ang), math.sin(ang)
        hx, hy = c["size"][0] / 2, c["size"][1] / 2
        return [(cx + ca * x - sa * y, cy + sa * x + ca * y) for x, y in ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))]
    return None


def outline_iou(outline, truth: dict, work_area) -> float | None:
    """IoU of the reported outline and the true cloth clipped to the work area, on a 1 mm grid."""
    true = true_cloth_polygon(truth)
    if true is None:
        return None
    (x0, y0), (x1, y1) = work_area
    shape = (int(round((y1 - y0) / 0.001)), int(round((x1 - x0) / 0.001)))
    a = rasterize(outline.polygon, (x0, y0), 0.001, shape)
    b = rasterize(true, (x0, y0), 0.001, shape)
    return float((a & b).sum() / max(1, (a | b).sum()))


def summarise(rows) -> dict:
    return {"scenes": len(rows), "wrinkle_f1": round(f1(rows), 4),
            "fold_on_bump_above": sum(r["fold_on_bump_above"] for r in rows),
            "bump_recall": round(sum(r["bumps_found"] for r in rows) / max(1, sum(r["bumps_true"] for r in rows)), 4),
            "height_rms_mm_median": round(statistics.median(r["height_rms_mm"] for r in rows), 3),
            "height_rms_mm_max": round(max(r["height_rms_mm"] for r in rows), 3),
            **_outline_summary([r["outline_iou"] for r in rows if r.get("outline_iou") is not None])}


def _outline_summary(ious: list) -> dict:
    if not ious:
        return {}
    return {"outline_iou_median": round(statistics.median(ious), 4), "outline_iou_min": round(min(ious), 4)}


def run_set(dirs, cfg, patterned=("stripes", "print", "check")) -> tuple[dict, list]:
    rows, times = [], []
    for d in dirs:
        scan = load_scan(d)
        an = A.analyze(scan, cfg)
        truth = json.loads((d / "truth.json").read_text())
        r = score(an.to_json(), truth)
        gt = true_height(d, an.height_map)
        e = (an.height_map.height - gt)[an.height_map.valid] if gt is not None else np.zeros(1)
        r["height_rms_mm"] = float(np.sqrt(np.mean(e ** 2)) * 1000)
        r["outline_iou"] = outline_iou(an.cloth, truth, scan.work_area)
        r["texture"] = truth.get("texture") or truth.get("cloth", {}).get("texture")
        r["scene"] = d.name
        rows.append(r)
        times.append(an.timings)
    out = summarise(rows)
    pat = [r for r in rows if r["texture"] in patterned]
    out["patterned_f1"] = round(f1(pat), 4) if pat else None
    out["patterned_scenes"] = len(pat)
    out["stage_s_median"] = {k: round(statistics.median(t[k] for t in times), 4) for k in times[0]}
    return out, rows


def literal_baseline(train_dirs, eval_dirs, cfg) -> dict:
    """Dense SIFT at every cell + exact RBF SVM: trained on the same kind of samples, timed per scan."""
    from sklearn.svm import SVC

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
    X, y = np.concatenate(X), np.concatenate(y)
    svc = SVC(kernel="rbf", gamma="scale", C=1.0, class_weight="balanced").fit(X, y)
    rows, secs = [], []
    for d in eval_dirs:
        scan = load_scan(d)
        t0 = time.perf_counter()
        hm, disc, cloth, fm = prepare(scan, cfg)
        rr, cc = np.nonzero(disc.valid)
        S = np.zeros(hm.shape, np.float32)
        for i in range(0, len(rr), 20000):
            f = svc.decision_function(sift_at(fm.sift_image, rr[i:i + 20000], cc[i:i + 20000], 12.0))
            S[rr[i:i + 20000], cc[i:i + 20000]] = 1 / (1 + np.exp(-f))
        from perception.bumps import BumpParams, find_bumps

        bumps, _ = find_bumps(hm, BumpParams())
        segs = A.find_segments(S, cloth, hm, cfg, bumps)
        wr = A.score_segments(segs, S, bumps, hm, cfg.q_mode, cfg.bump_reach, A.band_halfwidth(hm.cell, cfg.band_close))
        secs.append(time.perf_counter() - t0)
        js = {"threshold": cfg.threshold, "bumps": [b.to_json() for b in bumps], "wrinkles": [w.to_json() for w in wr]}
        rows.append(score(js, json.loads((d / "truth.json").read_text())))
    return {"scenes": len(eval_dirs), "support_vectors": int(svc.n_support_.sum()), "wrinkle_f1": round(f1(rows), 4),
            "total_s_median": round(statistics.median(secs), 3)}


def main(argv=None) -> int:
    tc = _sibling("train_classifier")
    alt_scene, sim_scene = tc.alt_scene, tc.sim_scene

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sim", type=int, default=30)
    ap.add_argument("--alt", type=int, default=30)
    ap.add_argument("--baseline", type=int, default=3, help="scenes per renderer for the literal pipeline (0: skip)")
    ap.add_argument("--data", default="/tmp/ironing-bench")
    ap.add_argument("--stride", type=int, default=AnalysisConfig().stride)
    args = ap.parse_args(argv)
    data = Path(args.data)
    cfg = AnalysisConfig(stride=args.stride)
    sim = [sim_scene(i, data / f"sim_{i:03d}") for i in range(args.sim)]
    alt = [alt_scene(i, data / f"alt_{i:03d}") for i in range(args.alt)]
    striped = [sim_scene(500 + i, data / f"sim_striped_{500 + i}", textures=("stripes", "print"))
               for i in range(min(10, args.sim))]
    result = {"config": {"stride": args.stride, "cell": cfg.cell, "voxel": cfg.voxel}}
    for name, dirs in (("sim", sim), ("alt_render", alt), ("sim_striped_print", striped)):
        if dirs:
            summary, rows = run_set(dirs, cfg)
            result[name] = summary
            result[name + "_per_scene"] = [{k: r[k] for k in ("scene", "texture", "outline_iou", "true", "found", "reported",
                                                                "reported_true", "fold_on_bump_above")}
                                           for r in rows]
    if args.baseline:
        ev = sim[:args.baseline] + alt[:args.baseline]
        train = [sim_scene(1000 + i, Path("/tmp/ironing-train") / f"sim_{1000 + i}") for i in range(4)] + \
                [alt_scene(2000 + i, Path("/tmp/ironing-train") / f"alt_{2000 + i}") for i in range(4)]
        base = literal_baseline(train, ev, cfg)
        ours, _ = run_set(ev, cfg)
        result["literal_baseline"] = base
        result["ours_on_baseline_scenes"] = {"wrinkle_f1": ours["wrinkle_f1"],
                                             "total_s_median": ours["stage_s_median"]["total"]}
        result["speedup"] = round(base["total_s_median"] / max(ours["stage_s_median"]["total"], 1e-9), 1)
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
