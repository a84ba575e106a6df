"""Why a wrinkle is missed or falsely reported: per scene, the truth, the segments and their fate (JSON).

    python bench/perception_diagnose.py --sources alt --classes subtle print --per-class 5 [--set KEY=VALUE]

For the evaluation scenes of ``bench/perception.py`` (same seeds, same cache ``--data``) it runs the
analysis once per scene up to the classifier's features (the model-free stages and feature maps of
``bench/perception_models.py``, cached in ``--stages``, keyed by the scene and the source of the modules
those stages run; ``--set`` does not reach them), the score map of the model, then the segments stage with the config (the
shipped one, with ``--set`` overrides) and ``trace`` on (:func:`perception.analysis.find_segments`), and
scores it with ``bench/scoring.py``.

Output: ``{"command", "config", "summary": {"<source>/<class>": {"wrinkle_f1", "true", "found",
"reported", "reported_true", "misses": {cause: n}}}, "scenes": [...]}``; each scene ``{"scene", "true",
"found", "reported", "reported_true", "wrinkles": [...], "false_reports": [...]}`` where

- each true permanent wrinkle (scored as the bench scores it: > 0.5 mm, not on a bump) has ``length``,
  ``height`` (m), ``curved``, ``coverage`` (of its length, by the reports at or above threshold: found at
  0.7), ``S`` / ``H`` / ``SH`` (the mean along its true line of the classifier's score, the height
  evidence, their max; each sample the best within 3 cells, 4.5 mm, of the line), ``in_mask`` (the
  fraction of its line within 3 cells of a wrinkle-pixel cell, closed as the Hough transform sees it),
  ``standing`` (m, :func:`perception.analysis.standing_height` along its chord), ``profile`` (one
  character per 6 mm along it of ``SH``: " " below 0.25, "." below 0.5, "o" below 0.75, "#" above),
  ``reported_along`` (one per 6 mm: "#" where a report at threshold lies within 1.5 cm), ``segments`` (the merged
  segments lying >= 50% within 1.5 cm of it: length, ``fate`` (kept / short / off_cloth / edge / shadow /
  flat_albedo / suppressed), ``R``, ``Q``, ``P`` when kept, ``standing``, ``on_truth``: its fraction near
  the line) and ``cause``: ``found``, ``classifier`` (``in_mask`` below 0.7: the scores along it are low),
  ``P`` (kept segments cover it but their P is below threshold), ``coverage`` (reports at threshold lie on
  it but cover less than 70%; for a curved wrinkle, pieces missing), or the fate that dropped the segments
  that lay on it (``flat_albedo``, ``suppressed``, ...; ``hough`` when no merged segment lies on it);
- each false report has ``p0``, ``p1``, ``length``, ``R``, ``Q``, ``P``, ``standing``, ``on_truth`` (its
  fraction within 1.5 cm of any true wrinkle, folds and wrinkles below 0.5 mm included) and ``near`` (the
  distance, m, from its midpoint to the nearest true wrinkle line).
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import json
import sys
from pathlib import Path

from _project import sibling as _sibling  # noqa: E402  (first: the package, not this file)

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from perception import analysis as A  # noqa: E402
from perception.bumps import bump_q  # noqa: E402
from perception.classifier import PixelClassifier  # noqa: E402
from perception.config import AnalysisConfig  # noqa: E402
from perception.segments import Segment  # noqa: E402
from perception.standing import height_score, with_height  # noqa: E402

_scoring = _sibling("scoring")
NEAR = 3  # cells: the tolerance of reading a score map along a true line (4.5 mm on the 1.5 mm grid)


def stages(d: Path, cfg: AnalysisConfig, clf, cache: Path) -> dict:
    """Stages 1-4 of :func:`perception.analysis.analyze` for scene ``d``: the model-free stages and feature
    maps of ``bench/perception_models.py`` (cached there, in ``cache``), then the classifier's score map."""
    st = _sibling("perception_models").stages(d, cfg, cache)
    S = clf.score_map(st["disc"], mask=st["cloth"], stride=cfg.stride, hm=st["hm"], fm=st["fm"]) * st["cloth"]
    return {**st, "S": S}


def _cells(hm, pts) -> np.ndarray:
    p = np.asarray(pts, float)
    return np.stack([(p[:, 0] - hm.origin[0]) / hm.cell - 0.5, (p[:, 1] - hm.origin[1]) / hm.cell - 0.5], 1)


def _xy(hm, s: Segment) -> list:
    return [[float(v) for v in hm.to_xy(s.c0, s.r0)], [float(v) for v in hm.to_xy(s.c1, s.r1)]]


def _along(m: np.ndarray, hm, line) -> np.ndarray:
    """Values of map ``m`` (already max-filtered over the tolerance) at points every cell along a polyline."""
    pts = _cells(hm, _scoring._points(line, hm.cell))
    q = np.round(pts).astype(int)
    h, w = m.shape
    q[:, 0] = np.clip(q[:, 0], 0, w - 1)
    q[:, 1] = np.clip(q[:, 1], 0, h - 1)
    return m[q[:, 1], q[:, 0]]


def _profile(v: np.ndarray, every: int = 4, marks: str = " .o#") -> str:
    """One character per ``every`` cells (6 mm) along a line: the largest value there, in ``len(marks)`` levels
    of [0, 1] (default: below 0.25, 0.5, 0.75, above)."""
    v = np.asarray(v, float)
    n = len(marks)
    return "".join(marks[min(n - 1, int(v[i:i + every].max() * n))] for i in range(0, len(v), every))


def _segment_row(st, s: Segment, fate: str, cfg, SH, smooth, line=None) -> dict:
    hm = st["hm"]
    p = s.samples(1.0)
    x, y = hm.to_xy(p[:, 0], p[:, 1])
    R = float(np.mean(A.sample_along(SH, s, A.band_halfwidth(hm.cell, cfg.band_close))))
    Q = float(bump_q(st["bumps"], x, y, cfg.bump_reach).min())
    row = {"length": round(s.length * hm.cell, 4), "fate": fate, "R": round(R, 3), "Q": round(Q, 3),
           "standing": round(A.standing_height(smooth, s), 5)}
    if fate == "kept":
        row["P"] = round(R * Q, 3)
    if line is not None:
        row["on_truth"] = round(_scoring._frac_near(_xy(hm, s), [line]), 3)
    return row


def diagnose(d: Path, cfg: AnalysisConfig, st: dict) -> dict:
    hm, cloth, S = st["hm"], st["cloth"], st["S"]
    H = height_score(hm, cloth, k=cfg.standing_sigmas) * cloth if cfg.standing_sigmas > 0 else None
    trace: list = []
    wr = A.wrinkles_from_scores(S, cloth, hm, cfg, st["bumps"], st["disc"], st["outline"], H, trace)
    js = {"threshold": cfg.threshold, "bumps": [b.to_json() for b in st["bumps"]], "wrinkles": [w.to_json() for w in wr]}
    truth = json.loads((d / "truth.json").read_text())
    r = _scoring.score(js, truth)
    SH = with_height(S, H)
    ker = np.ones((2 * NEAR + 1, 2 * NEAR + 1), np.uint8)
    Sd, SHd = cv2.dilate(S, ker), cv2.dilate(SH, ker)
    Hd = cv2.dilate(H, ker) if H is not None else np.zeros_like(S)
    mask = A.close_bands(S > cfg.wrinkle_pixel, hm.cell, cfg.band_close)
    if H is not None:
        mask |= H > cfg.wrinkle_pixel
    maskd = cv2.dilate(mask.astype(np.uint8), ker) > 0
    smooth = A.smoothed(hm, A.CREST_SMOOTH)
    rep = [[w.p0, w.p1] for w in wr if w.probability >= cfg.threshold]
    fates = [(s, what) for stage, s, what in trace if stage in ("dropped", "kept")]
    n_hough = [(s, what) for stage, s, what in trace if stage == "hough"]
    standing = [w for w in truth["wrinkles"] if w.get("max_height", w.get("height", 1)) > _scoring.MIN_HEIGHT]
    rows = []
    for w in standing:
        if w.get("on_bump"):
            continue
        line = _scoring._truth_line(w)
        cov = _scoring._frac_near(line, rep)
        segs = []
        for s, fate in fates:
            if _scoring._frac_near(_xy(hm, s), [line]) >= 0.5:
                segs.append(_segment_row(st, s, fate or "kept", cfg, SH, smooth, line))
        in_mask = float(np.mean(_along(maskd, hm, line)))
        chord = Segment(*_cells(hm, [line[0]])[0], *_cells(hm, [line[-1]])[0])
        if cov >= 0.7:
            cause = "found"
        elif in_mask < 0.7:
            cause = "classifier"
        elif any(g["fate"] == "kept" and g.get("P", 0) < cfg.threshold for g in segs) and cov == 0:
            cause = "P"
        elif cov > 0:
            cause = "coverage"
        elif segs:
            cause = collections.Counter(g["fate"] for g in segs).most_common(1)[0][0]
        else:
            cause = "hough" if not any(_scoring._frac_near(_xy(hm, s), [line]) >= 0.5 for s, _ in n_hough) \
                else "merge"
        rows.append({"length": round(float(np.sum(np.linalg.norm(np.diff(np.asarray(line), axis=0), axis=1))), 4),
                     "height": round(w.get("max_height", w.get("height", 0.0)), 5), "curved": len(line) > 2,
                     "p0": [round(v, 4) for v in line[0]], "p1": [round(v, 4) for v in line[-1]],
                     "coverage": round(cov, 3), "cause": cause,
                     "S": round(float(np.mean(_along(Sd, hm, line))), 3),
                     "H": round(float(np.mean(_along(Hd, hm, line))), 3),
                     "SH": round(float(np.mean(_along(SHd, hm, line))), 3),
                     "in_mask": round(in_mask, 3), "standing": round(A.standing_height(smooth, chord), 5),
                     "profile": _profile(_along(SHd, hm, line)),
                     "reported_along": _profile(_scoring._distance(_scoring._points(line, hm.cell), rep) <= _scoring.TOL
                                                if rep else np.zeros(1), marks=" #"),
                     "segments": segs})
    all_lines = [_scoring._truth_line(w) for w in truth["wrinkles"]]
    false = []
    for w in wr:
        if w.probability < cfg.threshold:
            continue
        seg = [w.p0, w.p1]
        if _scoring._frac_near(seg, [_scoring._truth_line(t) for t in standing if not t.get("on_bump")]) >= 0.7:
            continue
        c = _cells(hm, seg)
        s = Segment(c[0, 0], c[0, 1], c[1, 0], c[1, 1])
        mid = np.array([(w.p0[0] + w.p1[0]) / 2, (w.p0[1] + w.p1[1]) / 2])
        false.append({"p0": [round(v, 4) for v in w.p0], "p1": [round(v, 4) for v in w.p1],
                      "length": round(w.length, 4), "R": round(w.R, 3), "Q": round(w.Q, 3),
                      "P": round(w.probability, 3), "standing": round(A.standing_height(smooth, s), 5),
                      "on_truth": round(_scoring._frac_near(seg, all_lines), 3),
                      "near": round(float(_scoring._distance(mid[None], all_lines)[0]), 4) if all_lines else None})
    return {"scene": d.name, **{k: r[k] for k in ("true", "found", "reported", "reported_true")},
            "wrinkles": rows, "false_reports": false}


def _value(v: str):
    for t in (int, float):
        try:
            return t(v)
        except ValueError:
            pass
    return v


def main(argv=None) -> int:
    sc = _sibling("scenes")
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sc.add_scene_arguments(ap, mixed=0, per_class=5)
    ap.add_argument("--stages", default="/tmp/ironing-bench-models",
                    help="where the model-free stages are cached (bench/perception_models.py's cache)")
    ap.add_argument("--model", default="", help="classifier model file (default: the shipped one)")
    ap.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE", help="AnalysisConfig overrides")
    ap.add_argument("--brief", action="store_true", help="only the summary and the scenes not perfect")
    args = ap.parse_args(argv)
    kw = dict(kv.split("=", 1) for kv in args.set)
    cfg = AnalysisConfig(model=args.model, **{k: _value(v) for k, v in kw.items()})
    clf = PixelClassifier.load(args.model or None)
    out = {"command": " ".join(["python", "bench/perception_diagnose.py"] + (sys.argv[1:] if argv is None else list(argv))),
           "config": dataclasses.asdict(cfg), "summary": {}, "scenes": []}
    for source in args.sources:
        for name in (["mixed"] if args.mixed else []) + list(args.classes):
            n = args.mixed if name == "mixed" else args.per_class
            rows = []
            for d in sc.eval_scenes(Path(args.data), source, name, n, args.min_wrinkles):
                rows.append(diagnose(d, cfg, stages(d, cfg, clf, Path(args.stages))))
            if not rows:
                continue
            prec, rec, f1 = _scoring.prf(rows)
            out["summary"][f"{source}/{name}"] = {
                "wrinkle_f1": round(f1, 4), **{k: sum(r[k] for r in rows) for k in ("true", "found", "reported", "reported_true")},
                "misses": dict(collections.Counter(w["cause"] for r in rows for w in r["wrinkles"] if w["cause"] != "found")),
                "false_reports": sum(len(r["false_reports"]) for r in rows)}
            out["scenes"] += [r for r in rows if not args.brief or r["found"] < r["true"] or r["false_reports"]]
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
