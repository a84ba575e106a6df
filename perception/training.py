"""Training the wrinkle classifier from labelled scans (``ironing train-classifier`` and ``bench/train_classifier.py``).

A label is a PNG mask over the light images' pixels (``label.png`` in a scan directory: same size as the
light images, non-zero on wrinkle pixels; ``ironing sim render`` writes one, see docs/perception.md).
:func:`train_on_scans` is the whole training, for the command and the bench alike. Per scan the samples are,
on the rectified grid (as in the paper: labelled pixels positive, pixels scattered over the image mostly
negative):

- positives: labelled cells on the cloth (at most ``n_pos``);
- negatives: ``n_random`` cells scattered over the valid area plus ``n_hard`` cells drawn in proportion to
  their ridge strength (stripe edges, print, the cloth's boundary: what a wrinkle is confused with), both
  at least ``exclusion`` metres away from any labelled cell (the rim of a wrinkle is neither);
- with ``negatives`` for a scan (table-frame polylines of what is known not to be a wrinkle: what the iron
  left of one, a ridge lower than the label's 0.5 mm), up to ``n_negative`` cells along them as well. A
  ridge of 0.1-0.4 mm shades faintly, a contrast SIFT normalises away, and scattered draws land on it a
  few times a scan at most.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import cv2
import numpy as np

from .classifier import N_SHADING, PixelClassifier, candidate_strength, feature_maps, features_at, train_classifier
from .config import AnalysisConfig
from .discontinuity import cloth_mask, discontinuity_scan, projection_maps
from .errors import TrainingError
from .fusion import HeightMap, fuse_height_map
from .scan import Scan, load_scan

# descriptor size 12 cells (1.8 cm) read at full resolution. Reading it from a coarser octave is 3-9x faster
# but generalised worse across renderers (measured: alt_render F1 0.58 at octave 2, 0.17 for size 8 at
# octave 1, against 0.96 here, with the simulator's F1 unchanged).
SIFT_SIZE = 12.0
SIFT_OCTAVE = 0
# SIFT of the combined image and of the albedo-free log ratio: the shipped model's choice (docs/perception.md)
DEFAULT_SIFT_SOURCE = "both"
# and one more descriptor of the log ratio at size 6 (0.9 cm histogram cells): the shipped model's choice since
# issue 13's faint wrinkles (docs/perception.md, "A finer descriptor of the ratio")
DEFAULT_EXTRA_SIFT = (("ratio", 6.0),)
DEFAULT_USE_HEIGHT = False


@dataclass
class Samples:
    X: np.ndarray
    y: np.ndarray
    ridge_pos: np.ndarray  # ridge strength of the positives (sets the candidate threshold)
    rows: np.ndarray  # the cells sampled (height-map grid)
    cols: np.ndarray


def label_from_image(mask: np.ndarray, hm: HeightMap, scan: Scan) -> np.ndarray:
    """A light-image pixel mask (non-zero = wrinkle) carried onto the height-map grid."""
    maps = projection_maps(hm, scan.color_K, scan.T_table_color, mask.shape)
    m = (np.asarray(mask) > 0).astype(np.uint8)
    if m.ndim == 3:
        m = m.max(axis=2)
    return cv2.remap(m, maps[0], maps[1], cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT, borderValue=0) > 0


def label_from_segments(segments, hm: HeightMap, halfwidth: float = 0.002) -> np.ndarray:
    """Cells within ``halfwidth`` of any segment ((x0, y0), (x1, y1)) in the table frame (ends trimmed 3%).
    A segment may carry its own half-width as a third item."""
    X, Y = hm.cell_centers()
    out = np.zeros(hm.shape, bool)
    for seg in segments:
        (x0, y0), (x1, y1) = seg[0], seg[1]
        hw = seg[2] if len(seg) > 2 else halfwidth
        ax, ay = x1 - x0, y1 - y0
        L2 = ax * ax + ay * ay
        if L2 <= 0:
            continue
        t = ((X - x0) * ax + (Y - y0) * ay) / L2
        d = np.abs((X - x0) * ay - (Y - y0) * ax) / np.sqrt(L2)
        out |= (t > 0.03) & (t < 0.97) & (d <= hw)
    return out


def prepare(scan: Scan, cfg: AnalysisConfig | None = None):
    """Height map, discontinuity images, cloth mask and feature maps of a scan (the classifier's inputs)."""
    cfg = cfg or AnalysisConfig()
    hm = fuse_height_map(scan.depth_frames, scan.work_area, cell=cfg.cell, voxel=cfg.voxel)
    disc = discontinuity_scan(scan.lights, hm, scan.color_K, scan.T_table_color)
    cloth = cloth_mask(disc, hm)
    return hm, disc, cloth, feature_maps(disc, hm)


def samples_from_scan(scan: Scan, label_cells: np.ndarray, hm, disc, cloth, fm, rng: np.random.Generator,
                      n_pos: int = 600, n_random: int = 600, n_hard: int = 900, exclusion: float = 0.006,
                      sift_size: float = SIFT_SIZE, sift_octave: int = SIFT_OCTAVE,
                      sift_source: str = DEFAULT_SIFT_SOURCE, use_height: bool = DEFAULT_USE_HEIGHT,
                      negative_cells: np.ndarray | None = None, n_negative: int = 300,
                      extra_sift: tuple = (), positive_cells: np.ndarray | None = None,
                      n_positive: int = 300) -> Samples:
    valid = disc.valid & cloth
    pos = label_cells & valid
    k = int(round(2 * exclusion / hm.cell)) | 1
    near = cv2.dilate(label_cells.astype(np.uint8), cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k))) > 0
    negpool = disc.valid & ~near
    pr, pc = np.nonzero(pos)
    if len(pr) > n_pos:
        i = rng.choice(len(pr), n_pos, replace=False)
        pr, pc = pr[i], pc[i]
    nr, nc = np.nonzero(negpool)
    rows, cols = [pr], [pc]
    if len(nr):
        i = rng.choice(len(nr), min(n_random, len(nr)), replace=False)
        rows.append(nr[i])
        cols.append(nc[i])
        w = fm.ridge[nr, nc].astype(np.float64) ** 2 + 1e-12
        i = rng.choice(len(nr), min(n_hard, len(nr)), replace=False, p=w / w.sum())
        rows.append(nr[i])
        cols.append(nc[i])
    if negative_cells is not None:  # drawn last: the draws above are those of a scan without them
        xr, xc = np.nonzero(negative_cells & negpool)
        if len(xr):
            i = rng.choice(len(xr), min(n_negative, len(xr)), replace=False)
            rows.append(xr[i])
            cols.append(xc[i])
    n_extra = 0
    if positive_cells is not None:  # more labelled cells where asked (faint wrinkles), drawn after all the rest
        er, ec = np.nonzero(positive_cells & pos)
        if len(er):
            i = rng.choice(len(er), min(n_positive, len(er)), replace=False)
            rows.append(er[i])
            cols.append(ec[i])
            n_extra = len(i)
    r, c = np.concatenate(rows), np.concatenate(cols)
    y = np.zeros(len(r), np.int32)
    y[:len(pr)] = 1
    if n_extra:
        y[-n_extra:] = 1
    X = features_at(fm, r, c, sift_size, sift_octave=sift_octave, sift_source=sift_source, use_height=use_height,
                    extra_sift=extra_sift)
    return Samples(X, y, fm.ridge[pr, pc], r, c)


def mined_from_scan(model: PixelClassifier, label_cells: np.ndarray, hm, disc, cloth, fm, rng: np.random.Generator,
                    n_mine: int = 300, exclusion: float = 0.006, level: float | None = None,
                    n_mine_false: int | None = None) -> Samples | None:
    """Hard examples of one training scan for ``model``: up to ``n_mine`` labelled cells on the cloth that are
    candidates and score S below ``level`` (the analysis' ``wrinkle_pixel``: wrinkle cells the Hough transform
    would not see), and up to ``n_mine_false`` (default ``n_mine``) candidate cells at least ``exclusion`` from any label that score S at
    or above it (false wrinkle cells); drawn at random among them. Their ``ridge_pos`` is empty: they do not
    move the candidate threshold. None when the scan has no candidate cell."""
    level = AnalysisConfig().wrinkle_pixel if level is None else level
    valid = disc.valid & cloth
    k = int(round(2 * exclusion / hm.cell)) | 1
    near = cv2.dilate(label_cells.astype(np.uint8), cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k))) > 0
    cand = fm.ridge >= model.candidate_threshold
    rows, cols, ys, Xs = [], [], [], []
    for pool, want in ((label_cells & valid & cand, 1), (disc.valid & ~near & cand, 0)):
        r, c = np.nonzero(pool)
        if not len(r):
            continue
        X = features_at(fm, r, c, model.sift_size, model.use_sift, model.use_shading, model.sift_octave,
                        model.sift_source, model.use_height, model.extra_sift)
        S = model.probability(X)
        wrong = np.nonzero((S < level) if want else (S >= level))[0]
        cap = n_mine if want or n_mine_false is None else n_mine_false
        if len(wrong) > cap:
            wrong = rng.choice(wrong, cap, replace=False)
        rows.append(r[wrong])
        cols.append(c[wrong])
        ys.append(np.full(len(wrong), want, np.int32))
        Xs.append(X[wrong])
    if not rows:
        return None
    return Samples(np.concatenate(Xs), np.concatenate(ys), np.zeros(0, np.float32), np.concatenate(rows),
                   np.concatenate(cols))


def train_from_samples(samples: list[Samples], recall: float = 0.99, sift_size: float = SIFT_SIZE,
                       sift_octave: int = SIFT_OCTAVE, sift_source: str = DEFAULT_SIFT_SOURCE,
                       use_height: bool = DEFAULT_USE_HEIGHT, extra_sift: tuple = (), **kw) -> PixelClassifier:
    """Fit the classifier on pooled samples; the candidate threshold keeps ``recall`` of the positives."""
    X = np.concatenate([s.X for s in samples])
    y = np.concatenate([s.y for s in samples])
    ridge = np.concatenate([s.ridge_pos for s in samples])
    if y.sum() < 20:
        raise TrainingError("training data", f"only {int(y.sum())} labelled wrinkle pixels on the cloth (need >= 20)")
    if (y == 0).sum() < 20:
        raise TrainingError("training data", "no negative pixels")
    thr = float(np.quantile(ridge, 1.0 - recall))
    # the classifier only ever sees candidates: train it on candidates
    neg_keep = (y == 1) | (_ridge_of(X) >= thr)
    return train_classifier(X[neg_keep], y[neg_keep], thr, sift_size=sift_size, sift_octave=sift_octave,
                            sift_source=sift_source, use_height=use_height, extra_sift=extra_sift, **kw)


def _ridge_of(X: np.ndarray) -> np.ndarray:
    """The candidate criterion recovered from the shading features (see classifier.feature_maps)."""
    return candidate_strength(X[:, -N_SHADING:].T)


def load_label_png(path: Path, shape) -> np.ndarray:
    m = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if m is None:
        raise TrainingError(path, "missing or unreadable label PNG")
    if m.shape[:2] != tuple(shape[:2]):
        raise TrainingError(path, f"label is {m.shape[1]}x{m.shape[0]}, light images are {shape[1]}x{shape[0]}")
    return m


LABEL_FILE = "label.png"


def find_label_file(label_arg: Path | None, scan_dir: Path) -> Path:
    """A label argument is a PNG file, or a directory holding ``<scan name>.png`` or ``label.png``; None means
    the scan directory's own ``label.png``."""
    if label_arg is None:
        if (scan_dir / LABEL_FILE).is_file():
            return scan_dir / LABEL_FILE
        raise TrainingError(scan_dir, f"no {LABEL_FILE} in the scan directory (give --labels)")
    if label_arg.is_file():
        return label_arg
    for cand in (label_arg / f"{scan_dir.name}.png", label_arg / LABEL_FILE):
        if cand.is_file():
            return cand
    raise TrainingError(label_arg, f"no label for scan {scan_dir.name} (expected {scan_dir.name}.png or {LABEL_FILE})")


@dataclass
class ScanProgress:
    """Reported after each scan is read: ``index`` of ``total``, its samples and how long it took (s)."""

    index: int
    total: int
    scan: Path
    samples: int
    positives: int
    seconds: float


def train_on_scans(scans: list[Path], labels: list[Path | None], *, seed: int = 0,
                   sift_source: str | None = None, use_height: bool | None = None,
                   progress: Callable[[ScanProgress], None] | None = None,
                   negatives: list | None = None, mine: int = 0, n_mine: int = 300, n_mine_false: int | None = None,
                   sift_size: float = SIFT_SIZE, extra_sift: tuple | None = None, positives: list | None = None,
                   n_positive: int = 300, **fit) -> tuple[PixelClassifier, dict]:
    """Train a classifier on labelled scans (``labels[i]`` for ``scans[i]``, see :func:`find_label_file`).

    ``negatives[i]`` (optional, None or a list of ``((x0, y0), (x1, y1), halfwidth)`` table-frame segments)
    marks cells of scan ``i`` known not to be wrinkles (see the module doc); they are sampled as negatives.

    ``sift_size`` / ``extra_sift``: the main descriptor's keypoint size and the extra (source, size) descriptors
    (None: :data:`DEFAULT_EXTRA_SIFT`, the shipped model's; ``()``: none).

    ``positives[i]`` (optional, the same form): labelled cells of scan ``i`` near these segments are drawn
    again as positives, up to ``n_positive`` (after every other draw: a scan without them samples as before):
    the faint wrinkles, to weight the training toward them.

    ``mine`` rounds of hard-example mining (:func:`mined_from_scan`): after each fit, every scan is read again,
    up to ``n_mine`` of its labelled candidate cells the model scores below the wrinkle-pixel level and up to
    ``n_mine_false`` (default ``n_mine``) of its candidate cells away from the labels it scores at or above it are added to the samples,
    and the model is fitted again (the candidate threshold stays the first fit's: mined cells are candidates).

    Returns the model and a summary (scans, samples, positives, seconds per stage). Raises TrainingError,
    ScanError or ModelError naming the file at fault.
    """
    rng = np.random.default_rng(seed)
    src = sift_source or DEFAULT_SIFT_SOURCE
    extra_sift = DEFAULT_EXTRA_SIFT if extra_sift is None else tuple((a, float(b)) for a, b in extra_sift)
    height = DEFAULT_USE_HEIGHT if use_height is None else use_height
    samples = []
    t0 = time.perf_counter()
    for i, (scan_dir, lab) in enumerate(zip(scans, labels)):
        t = time.perf_counter()
        scan = load_scan(scan_dir)
        mask = load_label_png(find_label_file(lab, Path(scan_dir)), scan.image_shape)
        hm, disc, cloth, fm = prepare(scan)
        neg = negatives[i] if negatives is not None else None
        more = positives[i] if positives is not None else None
        s = samples_from_scan(scan, label_from_image(mask, hm, scan), hm, disc, cloth, fm, rng, sift_source=src,
                              use_height=height, negative_cells=label_from_segments(neg, hm) if neg else None,
                              sift_size=sift_size, extra_sift=extra_sift,
                              positive_cells=label_from_segments(more, hm) if more else None, n_positive=n_positive)
        samples.append(s)
        if progress:
            progress(ScanProgress(i + 1, len(scans), Path(scan_dir), len(s.y), int(s.y.sum()),
                                  time.perf_counter() - t))
    t1 = time.perf_counter()
    model = train_from_samples(samples, seed=seed, sift_source=src, use_height=height, sift_size=sift_size,
                               extra_sift=extra_sift, **fit)
    mined = []
    for _ in range(mine):  # hard examples: what the model just fitted gets wrong on its own training scans
        found = []
        for i, (scan_dir, lab) in enumerate(zip(scans, labels)):
            scan = load_scan(scan_dir)
            mask = load_label_png(find_label_file(lab, Path(scan_dir)), scan.image_shape)
            hm, disc, cloth, fm = prepare(scan)
            m = mined_from_scan(model, label_from_image(mask, hm, scan), hm, disc, cloth, fm, rng, n_mine=n_mine,
                                n_mine_false=n_mine_false)
            if m is not None:
                found.append(m)
        mined.append((sum(int(m.y.sum()) for m in found), sum(int((m.y == 0).sum()) for m in found)))
        samples += found
        model = train_from_samples(samples, seed=seed, sift_source=src, use_height=height, sift_size=sift_size,
                               extra_sift=extra_sift, **fit)
    return model, {"scans": len(scans), "samples": int(sum(len(s.y) for s in samples)),
                   "mined": [list(m) for m in mined],
                   "scans_with_negatives": sum(1 for n in (negatives or []) if n),
                   "positives": int(sum(int(s.y.sum()) for s in samples)),
                   "candidate_threshold": model.candidate_threshold, "sift_source": src,
                   "use_height": height, "sift_size": sift_size,
                   **({"extra_sift": [list(e) for e in extra_sift]} if extra_sift else {}),
                   "features_s": round(t1 - t0, 2), "fit_s": round(time.perf_counter() - t1, 2)}
