"""The whole surface analysis: scan in, bumps and wrinkles with P = Q * R out (``ironing-analysis/1``).

``analyze(scan, config)`` runs, timing each stage (``Analysis.timings``, seconds):

1. ``fusion``: TSDF of all depth frames -> height map (:mod:`perception.fusion`);
2. ``bumps``: shape index, regions, volume, PCA, one Gaussian per bump (:mod:`perception.bumps`);
3. ``discontinuity``: normalised light images on the height-map grid, cloth mask
   (:mod:`perception.discontinuity`) and its outline in the table frame (:mod:`perception.outline`);
4. ``classifier``: S per candidate cell (:mod:`perception.classifier`);
5. ``height``: the height evidence H (:mod:`perception.standing`): the relief of the height map, scored
   above the noise floor over the cloth mask, and the merged Hough segments of its mask with the tests of
   stage 6 that read no score (:func:`height_pieces`);
6. ``segments``: wrinkle-pixel mask closed across ``band_close`` (:func:`close_bands`), Hough, collinear
   merge, the cloth's edge and flat albedo dropped (``min_standing``), NMS (:mod:`perception.segments`); then R = mean S along each segment (each
   sample the best S within half ``band_close`` across it, so a segment along a fold's centre reads the
   scores of its edges), Q from the bump Gaussians (worst case over the segment's points by default, see
   :class:`perception.config.AnalysisConfig`), P = Q * R, each wrinkle's standing height (``Wrinkle.height``,
   the ``min_standing`` test's measure, which the planner's passes rule reads), sorted.

Bumps and the relief need only the height map, H and its segments the cloth mask besides: they run on a
second thread while discontinuity and classifier run on the calling thread (:data:`OVERLAP`); ``timings``
holds each stage's own time and ``total``, the analysis' wall time.
"""

from __future__ import annotations

import math
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import cv2
import numpy as np

from .bumps import Bump, BumpParams, Curvature, bump_q, find_bumps
from .classifier import PixelClassifier
from .config import AnalysisConfig
from .discontinuity import Discontinuity, cloth_mask, discontinuity_scan
from . import fusion
from .fusion import HeightMap, fuse_height_map
from .outline import ClothOutline, cloth_beyond, cloth_outline
from .scan import Scan
from .segments import Segment, along_edge, hough_segments, merge_collinear, near_boundary, sample_along, suppress
from .standing import relief, relief_score, with_height
from .thresholds import Thresholds

FORMAT = "ironing-analysis/1"


@dataclass
class Wrinkle:
    """A candidate permanent wrinkle in the table frame, with the paper's R, Q and P = Q * R, and ``height``:
    how far it stands above both of its sides in the scan's fused height map (m; :func:`standing_height` of
    its segment on the map blurred at ``CREST_SMOOTH``, the measure the ``min_standing`` test reads; None when
    not measured). It reads a narrow wrinkle lower than it stands (the 2 mm blur and the 4 mm voxel: a 4.8 mm
    wrinkle 7 mm wide read 1.75 mm); the planner's passes rule reads it (``PlannerConfig.repass_height``)."""

    p0: tuple
    p1: tuple
    R: float
    Q: float
    height: float | None = None

    @property
    def probability(self) -> float:
        return self.Q * self.R

    @property
    def length(self) -> float:
        return math.dist(self.p0, self.p1)

    def to_json(self) -> dict:
        return {"p0": [float(self.p0[0]), float(self.p0[1])], "p1": [float(self.p1[0]), float(self.p1[1])],
                "probability": float(self.probability), "R": float(self.R), "Q": float(self.Q),
                "length": float(self.length), **({} if self.height is None else {"height": float(self.height)})}


@dataclass
class Analysis:
    """What perception concluded, plus the intermediate maps for figures and debugging.

    ``cloth`` is the cloth's outline in the table frame (pulls grasp at its seen edges); ``cloth_mask`` the
    cells of the height-map grid it covers.
    """

    bumps: list
    wrinkles: list  # sorted by probability, highest first
    config: AnalysisConfig
    height_map: HeightMap
    curvature: Curvature
    discontinuity: Discontinuity
    score_map: np.ndarray
    cloth_mask: np.ndarray
    cloth: ClothOutline
    timings: dict = field(default_factory=dict)

    @property
    def threshold(self) -> float:
        return self.config.threshold

    @property
    def thresholds(self) -> Thresholds:
        """The acting rule this analysis was made with (:mod:`perception.thresholds`)."""
        return self.config.thresholds

    def bumps_to_pull(self) -> list:
        return [b for b in self.bumps if self.thresholds.pulls(b.height, b.volume)]

    def wrinkles_to_iron(self) -> list:
        return [w for w in self.wrinkles if self.thresholds.irons(w.probability)]

    @property
    def clear(self) -> bool:
        return not self.bumps_to_pull() and not self.wrinkles_to_iron()

    def to_json(self) -> dict:
        return {"format": FORMAT, "clear": bool(self.clear), **self.thresholds.to_json(),
                "bumps": [b.to_json() for b in self.bumps], "wrinkles": [w.to_json() for w in self.wrinkles],
                "cloth": self.cloth.to_json(),
                "timings": {k: round(v, 4) for k, v in self.timings.items()}}


_MODEL_CACHE: dict = {}


def _model(path: str) -> PixelClassifier:
    if path not in _MODEL_CACHE:
        _MODEL_CACHE[path] = PixelClassifier.load(path or None)
    return _MODEL_CACHE[path]


# The stages that need only the height map (bumps, and the relief of the height evidence) run on a second
# thread while the calling thread runs discontinuity and classifier: numpy and OpenCV release the GIL in their
# big calls, and the classifier's dense SIFT and the fusion use fusion.THREADS threads of their own. False (or
# one CPU): every stage in series on the calling thread, in the order of the module docstring
# (bench/analysis_speed.py measures each stage's CPU time so, as it cannot split a process's CPU between
# overlapping stages).
OVERLAP = True

# the keys of Analysis.timings, in order ("total" last)
STAGES = ("fusion", "bumps", "discontinuity", "classifier", "height", "segments", "total")


def analyze(scan: Scan, config: AnalysisConfig | None = None, classifier: PixelClassifier | None = None) -> Analysis:
    """Analyse one scan. Raises ScanError for a scan that cannot be analysed, ModelError for a bad model.

    ``Analysis.timings`` (seconds of ``time.perf_counter``): each stage's own time on the thread that ran it
    (``height``: the height evidence, :func:`perception.standing.height_score`, and the segments of its mask,
    found and tested, :func:`height_pieces`; ``segments``: the rest of stage 6), and ``total``, the whole analysis' time from
    the start of the fusion to the end. With :data:`OVERLAP`, bumps and the height evidence run alongside
    discontinuity and classifier, so the stages add up to more than ``total``.
    """
    cfg = config or AnalysisConfig()
    clf = classifier or _model(cfg.model)
    t = {}

    def timed(name, fn, *args, **kwargs):
        t0 = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            t[name] = t.get(name, 0.0) + time.perf_counter() - t0

    start = time.perf_counter()
    hm = timed("fusion", fuse_height_map, scan.depth_frames, scan.work_area, cell=cfg.cell, voxel=cfg.voxel)

    def from_height():  # bumps and the height evidence's relief: the height map is all they need
        found = timed("bumps", bumps_of, hm, cfg)
        return found, timed("height", relief, hm) if cfg.standing_sigmas > 0 else None

    def from_lights():
        return lights_of(scan, hm)

    def evidence(height, cloth, disc, outline):  # H over the cloth, its mask's segments tested (or None)
        (bumps, _), st = height
        if st is None:
            return None, None
        H = timed("height", relief_score, st, cloth & hm.valid, k=cfg.standing_sigmas) * cloth
        return H, timed("height", height_pieces, H, cloth, hm, cfg, bumps, disc, outline)

    if OVERLAP and fusion.THREADS > 1:
        side = ThreadPoolExecutor(1, thread_name_prefix="analysis-height")
        try:
            job = side.submit(from_height)
            try:
                disc, cloth, outline = timed("discontinuity", from_lights)
                # one worker: H waits for the relief in the worker's queue, not here
                job_h = side.submit(lambda: evidence(job.result(), cloth, disc, outline))
                S = timed("classifier", clf.score_map, disc, mask=cloth, stride=cfg.stride, hm=hm) * cloth
            except BaseException:
                # in series the height map's stages ran first: their error is the one the caller saw
                if job.exception() is not None:
                    raise job.exception() from None
                raise
            height = job.result()
            H, pieces = job_h.result()
        finally:
            side.shutdown(wait=True, cancel_futures=True)
    else:
        height = from_height()
        disc, cloth, outline = timed("discontinuity", from_lights)
        S = timed("classifier", clf.score_map, disc, mask=cloth, stride=cfg.stride, hm=hm) * cloth
        H, pieces = evidence(height, cloth, disc, outline)
    (bumps, curv), _ = height
    wrinkles = timed("segments", wrinkles_from_scores, S, cloth, hm, cfg, bumps, disc, outline, H,
                     height_pieces=pieces)
    t["total"] = time.perf_counter() - start
    return Analysis(bumps, wrinkles, cfg, hm, curv, disc, S, cloth, outline, {k: t[k] for k in STAGES if k in t})


def bumps_of(hm: HeightMap, cfg: AnalysisConfig) -> tuple[list[Bump], Curvature]:
    """Stage 2: the bumps of the height map (and its curvature maps)."""
    return find_bumps(hm, BumpParams(cfg.bump_scale, (-0.125, 1.0), cfg.bump_min_height, cfg.bump_min_curvedness,
                                     cfg.bump_min_volume))


def lights_of(scan: Scan, hm: HeightMap) -> tuple[Discontinuity, np.ndarray, ClothOutline]:
    """Stage 3: the normalised light images on the height map's grid, the cloth mask and the cloth's outline."""
    disc = discontinuity_scan(scan.lights, hm, scan.color_K, scan.T_table_color)
    cloth = cloth_mask(disc, hm)
    outline = cloth_beyond(cloth_outline(cloth, disc.valid, hm, scan.work_area), scan.depth_frames, scan.work_area)
    return disc, cloth, outline


def wrinkles_from_scores(S: np.ndarray, cloth: np.ndarray, hm: HeightMap, cfg: AnalysisConfig, bumps: list[Bump],
                         disc: Discontinuity | None = None, outline: ClothOutline | None = None,
                         H: np.ndarray | None = None, trace: list | None = None,
                         height_pieces: list | None = None) -> list[Wrinkle]:
    """Stage 6: the score map (and the height evidence ``H``, :mod:`perception.standing`) to wrinkles with R, Q
    and P, sorted by P (highest first). ``trace``, ``height_pieces``: see :func:`find_segments`."""
    segs = find_segments(S, cloth, hm, cfg, bumps, disc, outline, H, trace, height_pieces)
    smooth = height_pieces.tests.smooth if height_pieces is not None else None  # blurred once, for the tests
    return score_segments(segs, with_height(S, H), bumps, hm, cfg.q_mode, cfg.bump_reach,
                          band_halfwidth(hm.cell, cfg.band_close), smooth)


def close_bands(mask: np.ndarray, cell: float, width: float) -> np.ndarray:
    """Binary closing of the wrinkle-pixel mask across ``width`` metres.

    A wide fold shades as two flat bands (one lit, one dark flank) whose edges the classifier scores, not
    their uniform insides; closing fills the band so the Hough transform sees one thick line along the fold,
    not two edges and two end caps. (Closing the grey-level score map instead lifted whole finely striped
    cloths above 0.5: the binary mask is closed, and R is read from the raw scores.)
    """
    k = int(round(width / cell)) | 1
    if k < 3:
        return mask
    ker = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k))
    return cv2.morphologyEx(mask.astype(np.uint8), cv2.MORPH_CLOSE, ker) > 0


def band_halfwidth(cell: float, width: float) -> int:
    """Cells on each side of a segment over which R takes the best score (half the band width, >= 1)."""
    return max(1, int(round(width / cell / 2)))


def find_segments(S: np.ndarray, cloth: np.ndarray, hm: HeightMap, cfg: AnalysisConfig,
                  bumps: list[Bump] = (), disc: Discontinuity | None = None,
                  outline: ClothOutline | None = None, H: np.ndarray | None = None,
                  trace: list | None = None, height_pieces: list | None = None) -> list[Segment]:
    """Line segments of the wrinkle cells (S > ``wrinkle_pixel``), merged, suppressed, off the cloth's edge.

    With the height evidence ``H`` (:mod:`perception.standing`), the cells where it exceeds ``wrinkle_pixel``
    give segments of their own, found and merged apart from the classifier's (so that a ridge the depth scan
    sees does not join the classifier's cells into a longer line), filtered alike, then suppressed together:
    where both find a wrinkle, the one with the higher score along it is kept. Scores along segments are the
    larger of S and H.

    The cloth's edge: a segment mostly off the cloth mask, or running along a seen edge of ``outline``
    (within ``boundary_band``, within 20 degrees of its direction) over a surface that does not stand up
    (:func:`ridge_height` below ``min_ridge_height``: the edge is a step down to the table) is the edge's own
    shading or shadow. A wrinkle just inside the edge, along it or across it, is kept.

    A segment away from every bump over a surface that does not stand ``min_standing`` above its sides
    (:func:`standing_height` on the height blurred by ``CREST_SMOOTH``, crest sought within ``CREST_REACH``)
    is albedo on flat cloth (a print, a plaid's line): dropped before the suppression, so it cannot suppress
    a wrinkle beside it.

    With ``disc``, a segment that separates two sides of different shading *ratio* (:func:`shadow_step`)
    over a surface that does not stand up (:func:`ridge_height` below ``min_ridge_height``) is the edge of a
    cast shadow, not a wrinkle, and is dropped.

    ``trace`` (a list, for diagnosis: ``bench/perception_diagnose.py``) receives one ``(stage, segment,
    what)`` per segment: ``("hough", s, k)`` for each raw piece of mask ``k`` (0: the classifier's, 1: the
    height evidence's), ``("merged", s, k)`` for each merged one, then ``("dropped", s, reason)`` (reason
    ``short``, ``off_cloth``, ``edge``, ``shadow``, ``flat_albedo``, ``suppressed``) or ``("kept", s, "")``;
    then ``("kept", r, "rest")`` for each stretch of a suppressed segment kept on its own.

    Suppression (:func:`perception.segments.suppress`): a segment more than half within 1.8 cm of a better
    one is dropped, but for a stretch of it at least :data:`REST_FRACTION` x ``min_wrinkle_length`` long
    farther than that from
    every better one, which is kept when it passes the tests above and scores at least ``wrinkle_pixel``:
    the end of a curved wrinkle beyond the chord that suppressed it.

    ``height_pieces``: the merged segments of ``H``'s mask and their tests (:func:`height_pieces` of the same
    ``H``, cloth, map, bumps, light images and outline), found beforehand (:func:`analyze` finds them while
    the classifier runs); not with ``trace``.
    """
    cell = hm.cell
    if trace is not None and height_pieces is not None:
        raise ValueError("find_segments: trace notes the height evidence's pieces as they are found: "
                         "pass H, not height_pieces")

    def note(stage, seg, what):
        if trace is not None:
            trace.append((stage, seg, what))

    merged = _mask_pieces(close_bands(S > cfg.wrinkle_pixel, cell, cfg.band_close), 0, hm, cfg, bumps, note)
    tests = height_pieces.tests if height_pieces is not None else SegmentTests(cloth, hm, cfg, bumps, disc, outline)
    reasons = [None] * len(merged)  # None: not tested yet
    if H is not None:
        if height_pieces is not None:
            merged += height_pieces.segments
            reasons += height_pieces.reasons
        else:
            m = _mask_pieces(H > cfg.wrinkle_pixel, 1, hm, cfg, bumps, note)
            merged += m
            reasons += [None] * len(m)
    S = with_height(S, H)
    out = []
    for s, why in zip(merged, reasons):
        why = tests.reason(s) if why is None else why
        if why:
            note("dropped", s, why)
            continue
        s.score = float(np.mean(sample_along(S, s, band_halfwidth(cell, cfg.band_close))))
        out.append(s)
    # 1.8 cm: the two flanks of a wide fold can give parallel segments 1.2-1.6 cm apart (the alt renderer's
    # folds); at 1.2 cm both were reported. Two distinct wrinkles closer than that are one pass of the iron.
    # a suppressed segment's stretch of at least REST_FRACTION x min_wrinkle_length away from every better one
    # (a curved wrinkle's end, bending away from the chord that suppressed it) is kept when it passes the same
    # tests and scores as a wrinkle
    min_rest = REST_FRACTION * cfg.min_wrinkle_length / cell

    def rest_ok(r):
        if tests.reason(r, min_rest):
            return False
        r.score = float(np.mean(sample_along(S, r, band_halfwidth(cell, cfg.band_close))))
        return r.score >= cfg.wrinkle_pixel

    kept = suppress(out, tol=0.018 / cell, min_score=cfg.wrinkle_pixel, min_rest=min_rest, rest_ok=rest_ok)
    if trace is not None:
        ids, mine = {id(s) for s in kept}, {id(s) for s in out}
        for s in out:
            note("kept" if id(s) in ids else "dropped", s, "" if id(s) in ids else "suppressed")
        for s in kept:
            if id(s) not in mine:
                note("kept", s, "rest")
    return kept


class SegmentTests:
    """The tests by which :func:`find_segments` drops a merged segment before scoring it (its docstring),
    with what they read (the cloth's seen edges in cells, the smoothed height, the log ratio) computed once.
    They read neither S nor H: the height evidence's segments are tested while the classifier runs."""

    def __init__(self, cloth: np.ndarray, hm: HeightMap, cfg: AnalysisConfig, bumps: list[Bump],
                 disc: Discontinuity | None = None, outline: ClothOutline | None = None):
        self.cloth, self.hm, self.cfg, self.bumps, self.disc = cloth, hm, cfg, bumps, disc
        cell = hm.cell
        self.log_ratio = disc.log_ratio if disc is not None else None
        self.edges = [] if outline is None else \
            [tuple((np.asarray(p) - np.asarray(hm.origin)) / cell - 0.5 for p in (a, b))
             for a, b, clipped in outline.edges() if not clipped]
        self.smooth = smoothed(hm, CREST_SMOOTH)

    def reason(self, s: Segment, min_length: float | None = None) -> str:
        """Why the segment is dropped (``short``, ``off_cloth``, ``edge``, ``shadow``, ``flat_albedo``: the
        first test it fails, in this order), or "" when it is kept. ``min_length`` (cells): the length test's
        bound, ``min_wrinkle_length`` when not given."""
        hm, cfg, cell = self.hm, self.cfg, self.hm.cell
        if s.length < (cfg.min_wrinkle_length / cell if min_length is None else min_length):
            return "short"
        if near_boundary(s, ~self.cloth) > 0.5:
            return "off_cloth"
        if along_edge(s, self.edges, cfg.boundary_band / cell) and ridge_height(hm, s) < cfg.min_ridge_height:
            return "edge"  # the edge's own shading: a step down to the table, where a wrinkle stands up
        if self.log_ratio is not None and shadow_step(self.log_ratio, self.disc.valid, s, cell) > cfg.max_shadow_step \
                and ridge_height(hm, s) < cfg.min_ridge_height:
            return "shadow"  # the edge of a cast shadow on flat cloth
        if cfg.min_standing > 0 and not _on_a_bump(s.samples(2.0), hm, self.bumps, cfg.bump_reach) \
                and standing_height(self.smooth, s) < cfg.min_standing:
            return "flat_albedo"  # albedo (a print, a plaid's line, a stripe) on flat cloth: nothing stands up
        return ""


@dataclass
class HeightPieces:
    """The height evidence's merged segments (:func:`height_pieces`), each with its :class:`SegmentTests`
    verdict ("" kept), and the tests, which :func:`find_segments` goes on with."""

    segments: list
    reasons: list
    tests: SegmentTests


def _on_a_bump(p: np.ndarray, hm: HeightMap, bumps: list[Bump], reach: float) -> bool:
    """Whether some of the (N, 2) cells ``p`` lie where a bump's Q is below one half."""
    x, y = hm.to_xy(p[:, 0], p[:, 1])
    return bool(bumps) and float(bump_q(bumps, x, y, reach).min()) < 0.5


def _mask_pieces(mask: np.ndarray, k: int, hm: HeightMap, cfg: AnalysisConfig, bumps: list[Bump],
                 note=None) -> list[Segment]:
    """The Hough segments of one wrinkle mask (``k``: 0 the classifier's, 1 the height evidence's), merged
    (:func:`find_segments`); ``note(stage, segment, k)`` is told each raw and each merged one."""
    cell = hm.cell

    def across_bump(a, b) -> bool:
        t = np.linspace(0, 1, 9)[:, None]
        return _on_a_bump(a * (1 - t) + b * t, hm, bumps, cfg.bump_reach)

    raw = hough_segments(mask, min_length=cfg.min_wrinkle_length / cell * 0.5, max_gap=0.006 / cell)
    if note is not None:
        for s in raw:
            note("hough", Segment(s.c0, s.r0, s.c1, s.r1), k)
    # a fold across a bump breaks into collinear pieces that must become one segment, or the pieces off the
    # bump escape its Q: long gaps are bridged there only
    m = merge_collinear(raw, max_offset=0.006 / cell, max_gap=0.012 / cell, long_gap=0.06 / cell,
                        bridge_ok=across_bump)
    if note is not None:
        for s in m:
            note("merged", s, k)
    return m


def height_pieces(H: np.ndarray, cloth: np.ndarray, hm: HeightMap, cfg: AnalysisConfig, bumps: list[Bump],
                  disc: Discontinuity | None = None, outline: ClothOutline | None = None) -> HeightPieces:
    """The merged segments of the height evidence's mask (``H > wrinkle_pixel``) and their tests, as
    :func:`find_segments` finds and tests them: they need the cloth and the light images, not the classifier's
    scores."""
    segs = _mask_pieces(H > cfg.wrinkle_pixel, 1, hm, cfg, bumps)
    tests = SegmentTests(cloth, hm, cfg, bumps, disc, outline)
    return HeightPieces(segs, [tests.reason(s) for s in segs], tests)


def _side_medians(img: np.ndarray, valid: np.ndarray, s: Segment, cell: float, near: float, far: float):
    """Medians of ``img`` over the strips ``near``..``far`` metres off each side of the segment (None if unseen)."""
    p = s.samples(2.0)
    n = np.array([-s.direction[1], s.direction[0]])
    h, w = img.shape
    out = []
    for sign in (-1, 1):
        vals = []
        for off in np.arange(near, far + 1e-9, 0.004) / cell:
            q = np.round(p + sign * off * n).astype(int)
            q = q[(q[:, 0] >= 0) & (q[:, 0] < w) & (q[:, 1] >= 0) & (q[:, 1] < h)]
            q = q[valid[q[:, 1], q[:, 0]]]
            vals.append(img[q[:, 1], q[:, 0]])
        v = np.concatenate(vals)
        out.append(float(np.median(v)) if len(v) >= 5 else None)
    return out


def shadow_step(log_ratio: np.ndarray, valid: np.ndarray, s: Segment, cell: float,
                near: float = 0.008, far: float = 0.016) -> float:
    """|difference| of the median ``log I'_1 - log I'_2`` between the two sides of a segment.

    Sides are strips from ``near`` to ``far`` metres off the segment. Albedo cancels in the log ratio, so a
    wrinkle (flat cloth on both sides) and the cloth's edge (cloth one side, table the other) give about 0;
    the edge of a cast shadow, dark under one light only, gives the log of the shadow's contrast. (So does a
    wrinkle that casts its own shadow under a grazing light: :func:`ridge_height` tells them apart.)
    """
    a, b = _side_medians(log_ratio, valid, s, cell, near, far)
    return 0.0 if a is None or b is None else abs(a - b)


# a suppressed segment's stretch away from every better one is kept from this fraction of min_wrinkle_length
# (the Hough transform's own shortest piece): it continues a segment that passed the length test. A curved
# 5.2 mm wrinkle 21 cm long (tests/scenarios/curved_wrinkle_end.yaml) left 2.1-2.5 cm of its end beyond 1.8 cm
# of its chord: at 1 (3 cm) it was dropped, pressed with the chord only, and 1 cm of it stayed 5.2 mm high.
REST_FRACTION = 0.5

CREST_REACH = 0.0045  # m: the crest of a wrinkle is sought this far either side of its segment
# m: the fused height is blurred by a Gaussian of this sigma before the crest is sought. The fused map's noise
# (0.22-0.32 mm MAD on the bench's cloths, correlated over about 1.5 cells) biases a per-sample maximum
# across 7 cells upwards: flat printed cloth read 0.31-0.37 mm and passed a 0.3 mm test. Blurred at 2 mm
# (below a wrinkle's 4-12 mm width and the 4 mm voxel), flat cloth reads 0.1-0.15 mm and a 1 mm wrinkle 0.7 mm.
CREST_SMOOTH = 0.002


def smoothed(hm: HeightMap, sigma: float) -> HeightMap:
    """``hm`` with its height blurred by a Gaussian of ``sigma`` metres (the same map when sigma is 0)."""
    if sigma <= 0:
        return hm
    return HeightMap(cv2.GaussianBlur(hm.height, (0, 0), sigma / hm.cell), hm.valid, hm.origin, hm.cell)


def standing_height(hm: HeightMap, s: Segment) -> float:
    """How far the crest along the segment (sought within ``CREST_REACH``) stands above both of its sides (m).

    Give it the height blurred by ``CREST_SMOOTH`` (:func:`smoothed`): on the raw fused map the maximum
    across the crest's reach picks up the noise."""
    return ridge_height(hm, s, halfwidth=max(1, int(round(CREST_REACH / hm.cell))))


def ridge_height(hm: HeightMap, s: Segment, near: float = 0.008, far: float = 0.016, halfwidth: int = 1) -> float:
    """How far the fused surface along the segment stands above both of its sides (m; noise about 0.05 mm).

    Along the segment each sample is the highest cell within ``halfwidth`` cells across it (a segment on a
    wide fold's flank, or a few mm off a narrow crest, still reads the crest). A side off the map (a wrinkle
    within ``far`` of the work area's border) is not read: the crest stands above the side that is seen
    (measured as 0 before, a 3 mm wrinkle 5 mm inside the border was dropped as flat albedo: tests/safety,
    wrinkle_by_the_edge); 0 when neither is."""
    along = float(np.median(sample_along(hm.height, s, halfwidth)))
    sides = [v for v in _side_medians(hm.height, hm.valid, s, hm.cell, near, far) if v is not None]
    return along - max(sides) if sides else 0.0


def score_segments(segs: list[Segment], S: np.ndarray, bumps: list[Bump], hm: HeightMap,
                   q_mode: str = "worst", reach: float = 1.0, halfwidth: int = 1,
                   smooth: HeightMap | None = None) -> list[Wrinkle]:
    """R, Q and the standing height for each segment, as table-frame wrinkles sorted by P = Q * R (highest
    first). The height (:attr:`Wrinkle.height`) is :func:`standing_height` on ``smooth``, the fused map
    blurred at ``CREST_SMOOTH`` (:func:`smoothed` of ``hm`` when not given).

    A segment that continues a fold held off by a bump (within 15 degrees of its direction, within 2 cm of
    its line, at most 10 cm beyond its end) takes that fold's Q: the pieces of a fold that crosses a bump are
    one deformation with it (scenario spec), even when the Hough pieces did not merge into one segment.
    """
    Rs, Qs = [], []
    for s in segs:
        Rs.append(float(np.mean(sample_along(S, s, halfwidth))))
        p = s.samples(1.0)
        x, y = hm.to_xy(p[:, 0], p[:, 1])
        q = bump_q(bumps, x, y, reach)
        Qs.append(float(q.min() if q_mode == "worst" else q.mean()))
    Qs = _inherit_fold_q(segs, Qs, offset=0.02 / hm.cell, gap=0.10 / hm.cell)
    smooth = smoothed(hm, CREST_SMOOTH) if smooth is None else smooth
    out = []
    for s, R, Q in zip(segs, Rs, Qs):
        p0 = tuple(float(v) for v in hm.to_xy(s.c0, s.r0))
        p1 = tuple(float(v) for v in hm.to_xy(s.c1, s.r1))
        out.append(Wrinkle(p0, p1, R, Q, float(standing_height(smooth, s))))
    out.sort(key=lambda w: -w.probability)
    return out


def _inherit_fold_q(segs: list[Segment], Qs: list[float], offset: float, gap: float,
                    held: float = 0.5, max_angle: float = math.radians(15)) -> list[float]:
    out = list(Qs)
    for i, a in enumerate(segs):
        for j, b in enumerate(segs):
            if i == j or Qs[j] >= held or out[i] <= Qs[j]:
                continue
            if math.acos(min(1.0, abs(float(a.direction @ b.direction)))) > max_angle:
                continue
            pa = np.array([[a.c0, a.r0], [a.c1, a.r1]])
            d, o = b.direction, np.array([b.c0, b.r0])
            q = pa - o
            if np.abs(q[:, 0] * d[1] - q[:, 1] * d[0]).max() > offset:
                continue
            ta, tb = q @ d, np.array([0.0, b.length])
            if max(ta.min() - tb.max(), tb.min() - ta.max()) <= gap:
                out[i] = Qs[j]
    return out
