"""Scoring perception against a rendered scene's truth (``bench/perception.py``).

With a 1.5 cm tolerance (curved wrinkles are polylines; reported wrinkles are straight):

- a true permanent wrinkle (not riding on a bump, standing > 0.5 mm) is *found* when >= 70% of its length lies
  within 1.5 cm of the reported wrinkles at or above threshold; ``coverage`` is that fraction (for curved
  wrinkles the target is >= 0.9: the straight pieces cover the arc);
- a reported wrinkle is *true* when >= 70% of it lies within 1.5 cm of a true permanent wrinkle; otherwise
  its length counts in ``false_length_m``, and it is ``on_cloth_edge`` when >= 70% of it lies within 2 cm of
  the true cloth's edge, ``fold_on_bump_above`` when it lies (>= 70%) on a fold riding on a bump;
- ``wrinkle_f1`` from recall (found / true) and precision (true reports / reports), pooled over the scenes;
- a true bump (>= 5 mm) is recalled when a reported centre lies within max(2.5 cm, its largest sigma);
  ``bump_sigma_ratio``: the nearest such reported bump's first axis over the true bump's largest sigma
  (a bump seen too wide holds wrinkles around it off the iron);
- ``height_rms_mm``: fused height map against the true surface; ``outline_iou``: the reported cloth outline
  against the true cloth clipped to the work area.
"""

from __future__ import annotations

import math
import statistics
from pathlib import Path

import cv2
import numpy as np

from perception.outline import rasterize

TOL = 0.015
EDGE_TOL = 0.02
MIN_HEIGHT = 0.0005


# ----------------------------------------------------------------------------------------- geometry
def _points(line, step: float = 0.002) -> np.ndarray:
    """Points every ``step`` m along a polyline (list of (x, y)), both ends included."""
    p = np.asarray(line, float)
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    t = np.linspace(0.0, s[-1], max(2, int(math.ceil(s[-1] / step)) + 1))
    return np.stack([np.interp(t, s, p[:, 0]), np.interp(t, s, p[:, 1])], 1)


def _distance(pts: np.ndarray, lines) -> np.ndarray:
    """Distance of each point to the union of the polylines ``lines`` (inf when there are none)."""
    best = np.full(len(pts), np.inf)
    for line in lines:
        p = np.asarray(line, float)
        for a, b in zip(p[:-1], p[1:]):
            ab = b - a
            t = np.clip(((pts - a) @ ab) / max(ab @ ab, 1e-12), 0, 1)
            best = np.minimum(best, np.linalg.norm(pts - (a + t[:, None] * ab), axis=1))
    return best


def _frac_near(line, lines, tol: float = TOL) -> float:
    """Fraction of the length of ``line`` within ``tol`` of the union of ``lines``."""
    return float(np.mean(_distance(_points(line), lines) <= tol)) if lines else 0.0


def _truth_line(w: dict) -> list:
    return w.get("polyline") or [w["p0"], w["p1"]]


def true_cloth_polygon(truth: dict) -> list | None:
    """The true cloth's outline in the table frame: ``outline`` if given, else a rotated rectangle (centre,
    size, angle) or an axis-aligned one (min, max); None if the truth does not say."""
    c = truth.get("cloth", {})
    if "outline" in c:
        return [tuple(p) for p in c["outline"]]
    if "size" in c and ("center" in c or "min" in c):
        cx, cy = c["center"] if "center" in c else ((c["min"][0] + c["max"][0]) / 2, (c["min"][1] + c["max"][1]) / 2)
        ang = c.get("angle", 0.0)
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


# ----------------------------------------------------------------------------------------- scoring
def standing_wrinkles(truth: dict) -> list:
    """The true wrinkles that count: standing > 0.5 mm (folds on bumps included; see :func:`permanent`)."""
    return [w for w in truth["wrinkles"] if w.get("max_height", w.get("height", 1)) > MIN_HEIGHT]


def permanent(truth: dict) -> list:
    """The true permanent wrinkles of a scene, the ones found or missed (standing, not riding on a bump)."""
    return [w for w in standing_wrinkles(truth) if not w.get("on_bump")]


def score(analysis_json: dict, truth: dict) -> dict:
    """Counts of one scene (see the module docstring)."""
    thr = analysis_json["threshold"]
    rep = [[w["p0"], w["p1"]] for w in analysis_json["wrinkles"] if w["probability"] >= thr]
    standing = standing_wrinkles(truth)
    perm = [_truth_line(w) for w in standing if not w.get("on_bump")]
    curved = [len(_truth_line(w)) > 2 for w in standing if not w.get("on_bump")]
    folds = [_truth_line(w) for w in standing if w.get("on_bump")]
    poly = true_cloth_polygon(truth)
    edge = [list(poly) + [poly[0]]] if poly else []
    coverage = [_frac_near(line, rep) for line in perm]
    true_rep = [_frac_near(r, perm) >= 0.7 for r in rep]
    false = [r for r, ok in zip(rep, true_rep) if not ok]
    tb = [b for b in truth["bumps"] if b["height"] >= 0.005]
    rb = analysis_json["bumps"]
    ratios = []
    for b in tb:
        near = [r for r in rb if math.dist(b["center"], r["center"]) <= max(0.025, max(b["sigma"]))]
        if near:
            r = min(near, key=lambda r: math.dist(b["center"], r["center"]))
            ratios.append(r["axes"][0] / max(b["sigma"]))
    return {"true": len(perm), "found": sum(c >= 0.7 for c in coverage), "reported": len(rep),
            "bump_sigma_ratio": ratios,
            "reported_true": sum(true_rep),
            "false_length_m": sum(math.dist(*r) for r in false),
            "on_cloth_edge": sum(_frac_near(r, edge, EDGE_TOL) >= 0.7 for r in false),
            "fold_on_bump_above": sum(_frac_near(r, folds) >= 0.7 for r in false),
            "coverage_curved": [c for c, is_c in zip(coverage, curved) if is_c],
            "bumps_true": len(tb),
            "bumps_found": sum(any(math.dist(b["center"], r["center"]) <= max(0.025, max(b["sigma"])) for r in rb)
                               for b in tb)}


def prf(rows) -> tuple[float, float, float]:
    """Pooled precision, recall and F1."""
    t, f = sum(r["true"] for r in rows), sum(r["found"] for r in rows)
    rep, rt = sum(r["reported"] for r in rows), sum(r["reported_true"] for r in rows)
    rec = f / t if t else 1.0
    prec = rt / rep if rep else 1.0
    return prec, rec, (2 * prec * rec / (prec + rec) if prec + rec else 0.0)


def true_height(scan_dir: Path, hm) -> np.ndarray | None:
    """The true surface on the height map's cells (alt_render: its 1 mm grid; sim: the scenario's cloth)."""
    f = scan_dir / "truth_height.npy"
    if f.is_file():
        g = np.load(f)
        return cv2.resize(g, (hm.shape[1], hm.shape[0]), interpolation=cv2.INTER_AREA)
    if (scan_dir / "scenario.yaml").is_file():
        from drivers.sim.cloth import Cloth
        from drivers.sim.scenario import load_scenario

        cloth = Cloth.from_scenario(load_scenario(scan_dir / "scenario.yaml"))
        X, Y = hm.cell_centers()
        return cloth.surface_at(np.stack([X.ravel(), Y.ravel()], 1)).reshape(hm.shape)
    return None


def summarise(rows) -> dict:
    prec, rec, f = prf(rows)
    cov = [c for r in rows for c in r["coverage_curved"]]
    ious = [r["outline_iou"] for r in rows if r.get("outline_iou") is not None]
    bt = sum(r["bumps_true"] for r in rows)
    out = {"scenes": len(rows), "wrinkles": sum(r["true"] for r in rows), "wrinkle_f1": round(f, 4),
           "precision": round(prec, 4), "recall": round(rec, 4),
           "false_length_m": round(sum(r["false_length_m"] for r in rows), 3),
           "on_cloth_edge": sum(r["on_cloth_edge"] for r in rows),
           "fold_on_bump_above": sum(r["fold_on_bump_above"] for r in rows),
           "bumps": bt, "bump_recall": round(sum(r["bumps_found"] for r in rows) / bt, 4) if bt else None,
           "height_rms_mm_median": round(statistics.median(r["height_rms_mm"] for r in rows), 3)}
    if cov:
        out["curved_wrinkles"] = len(cov)
        out["curved_coverage_median"] = round(statistics.median(cov), 3)
        out["curved_covered_90pct"] = round(float(np.mean(np.asarray(cov) >= 0.9)), 3)
    ratios = [v for r in rows for v in r.get("bump_sigma_ratio", [])]
    if ratios:
        out["bump_sigma_ratio_median"] = round(statistics.median(ratios), 3)
        out["bump_sigma_ratio_max"] = round(max(ratios), 3)
    if ious:
        out["outline_iou_median"] = round(statistics.median(ious), 4)
        out["outline_iou_min"] = round(min(ious), 4)
    return out
