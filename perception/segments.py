"""Wrinkle pixels to line segments: Hough transform, collinear merging, non-maximum suppression.

All geometry is in height-map cells (col = x index, row = y index); :mod:`perception.analysis` turns it into
the table frame. Steps, each a small function:

1. ``hough_segments``: probabilistic Hough (``cv2.HoughLinesP``) on the binary wrinkle mask.
2. ``merge_collinear``: pieces with directions within ``max_angle`` whose end points lie within
   ``max_offset`` of each other's line and whose spans overlap or leave a gap below ``max_gap`` become one
   segment spanning them all (repeated until nothing merges). A wrinkle broken by noise is one segment.
   Longer gaps (up to ``long_gap``) are bridged only where the caller allows it: the analysis allows it
   across a bump, where a fold's shading breaks up, so the whole fold meets the bump's Q.
3. ``suppress``: non-maximum suppression: a segment with more than half its length within ``tol`` of a
   better one is dropped: one segment per wrinkle (with ``min_rest``, but for a stretch at least that long
   farther than ``tol`` from them all, which is kept: a curved wrinkle's end beyond its chord). "Better" is: scored as a wrinkle (score >= ``min_score``)
   before not, then longer. Length, not score, ranks wrinkle segments because the Hough pieces of one
   wrinkle all score near 1: ranking by score kept a short, slightly better piece and then the long segment
   spanning the whole wrinkle too (measured on ``bench/perception.py``: 51 duplicates on 70 scenes ranked
   by score, 4 ranked by length, with F1 up on both renderers). A segment below ``min_score`` never
   suppresses a wrinkle segment, so a long faint line cannot hide a short clear wrinkle.
4. ``near_boundary``: the fraction of a segment's length inside a mask (the analysis: off the cloth);
   ``along_edge``: whether it runs along the cloth's own edge (its outline's seen edges): such segments
   are the cloth's edge, not wrinkles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np


@dataclass
class Segment:
    """A segment from (c0, r0) to (c1, r1) in cells."""

    c0: float
    r0: float
    c1: float
    r1: float
    score: float = 0.0

    @property
    def length(self) -> float:
        return math.hypot(self.c1 - self.c0, self.r1 - self.r0)

    @property
    def direction(self) -> np.ndarray:
        d = np.array([self.c1 - self.c0, self.r1 - self.r0], float)
        return d / max(np.linalg.norm(d), 1e-9)

    def samples(self, step: float = 1.0) -> np.ndarray:
        """(N, 2) points (col, row) every ``step`` cells from end to end (both ends included)."""
        n = max(2, int(math.ceil(self.length / step)) + 1)
        t = np.linspace(0, 1, n)[:, None]
        return np.array([self.c0, self.r0]) * (1 - t) + np.array([self.c1, self.r1]) * t


def hough_segments(mask: np.ndarray, min_length: float, max_gap: float, votes: int = 12) -> list[Segment]:
    lines = cv2.HoughLinesP(mask.astype(np.uint8) * 255, 1, math.pi / 180, votes, minLineLength=min_length,
                            maxLineGap=max_gap)
    if lines is None:
        return []
    return [Segment(float(a), float(b), float(c), float(d)) for a, b, c, d in np.asarray(lines).reshape(-1, 4)]


def _unit(s: Segment) -> tuple[float, float]:
    dx, dy = s.c1 - s.c0, s.r1 - s.r0
    n = max(math.hypot(dx, dy), 1e-9)
    return dx / n, dy / n


def _can_merge(a: Segment, b: Segment, max_angle: float, max_offset: float, max_gap: float,
               long_gap: float = 0.0, bridge_ok=None) -> bool:
    # plain floats: this runs for every pair of Hough pieces (thousands a scan)
    (dx, dy), (ex, ey) = _unit(a), _unit(b)
    if math.acos(min(1.0, abs(dx * ex + dy * ey))) > max_angle:
        return False
    pa = ((a.c0, a.r0), (a.c1, a.r1))
    pb = ((b.c0, b.r0), (b.c1, b.r1))
    off_b = max(abs((x - a.c0) * dy - (y - a.r0) * dx) for x, y in pb)
    off_a = max(abs((x - b.c0) * ey - (y - b.r0) * ex) for x, y in pa)
    if min(off_a, off_b) > max_offset:
        return False
    ta = [(x - a.c0) * dx + (y - a.r0) * dy for x, y in pa]
    tb = [(x - a.c0) * dx + (y - a.r0) * dy for x, y in pb]
    if min(tb) - max(ta) >= min(ta) - max(tb):  # b after a
        gap, ea, eb = min(tb) - max(ta), pa[ta.index(max(ta))], pb[tb.index(min(tb))]
    else:
        gap, ea, eb = min(ta) - max(tb), pa[ta.index(min(ta))], pb[tb.index(max(tb))]
    if gap <= max_gap:
        return True
    return bool(bridge_ok is not None and gap <= long_gap and bridge_ok(np.array(ea), np.array(eb)))


def _union(segs: list[Segment]) -> Segment:
    """One segment through the length-weighted principal direction of all end points, spanning them."""
    pts = np.array([[s.c0, s.r0] for s in segs] + [[s.c1, s.r1] for s in segs], float)
    w = np.array([s.length for s in segs] * 2) + 1e-6
    m = (w[:, None] * pts).sum(0) / w.sum()
    q = pts - m
    cov = (w[:, None, None] * q[:, :, None] * q[:, None, :]).sum(0)
    evals, evecs = np.linalg.eigh(cov)
    d = evecs[:, int(np.argmax(evals))]
    t = q @ d
    p0, p1 = m + d * t.min(), m + d * t.max()
    return Segment(p0[0], p0[1], p1[0], p1[1], max(s.score for s in segs))


def merge_collinear(segs: list[Segment], max_angle: float = math.radians(12), max_offset: float = 4.0,
                    max_gap: float = 12.0, long_gap: float = 0.0, bridge_ok=None) -> list[Segment]:
    """Merge collinear pieces; gaps up to ``long_gap`` are bridged only where ``bridge_ok(end_a, end_b)``."""
    segs = list(segs)
    changed = True
    while changed:
        changed = False
        segs.sort(key=lambda s: -s.length)
        out: list[Segment] = []
        used = [False] * len(segs)
        for i, s in enumerate(segs):
            if used[i]:
                continue
            group = [s]
            used[i] = True
            cur = s
            for j in range(i + 1, len(segs)):
                if not used[j] and _can_merge(cur, segs[j], max_angle, max_offset, max_gap, long_gap, bridge_ok):
                    group.append(segs[j])
                    used[j] = True
                    cur = _union(group)
                    changed = True
            out.append(cur)
        segs = out
    return segs


def covered_fraction(s: Segment, other: Segment, tol: float) -> float:
    """Fraction of s's length within ``tol`` cells of the segment ``other``."""
    p = s.samples(1.0)
    a = np.array([other.c0, other.r0])
    ab = np.array([other.c1 - other.c0, other.r1 - other.r0])
    t = np.clip(((p - a) @ ab) / max(ab @ ab, 1e-9), 0, 1)
    d = np.linalg.norm(p - (a + t[:, None] * ab), axis=1)
    return float(np.mean(d <= tol))


def uncovered_rest(s: Segment, kept: list[Segment], tol: float) -> Segment | None:
    """The longest stretch of ``s`` (sampled every cell) farther than ``tol`` cells from every segment of
    ``kept``, as a segment (None when no sample is)."""
    p = s.samples(1.0)
    far = np.ones(len(p), bool)
    for k in kept:
        a = np.array([k.c0, k.r0])
        ab = np.array([k.c1 - k.c0, k.r1 - k.r0])
        t = np.clip(((p - a) @ ab) / max(ab @ ab, 1e-9), 0, 1)
        far &= np.linalg.norm(p - (a + t[:, None] * ab), axis=1) > tol
    best, start = None, None
    for i, f in enumerate(np.append(far, False)):
        if f and start is None:
            start = i
        elif not f and start is not None:
            if best is None or i - start > best[1] - best[0]:
                best = (start, i)
            start = None
    if best is None:
        return None
    (c0, r0), (c1, r1) = p[best[0]], p[best[1] - 1]
    return Segment(float(c0), float(r0), float(c1), float(r1), s.score)


def suppress(segs: list[Segment], tol: float = 4.0, min_score: float = 0.5, min_rest: float = 0.0,
             rest_ok=None) -> list[Segment]:
    """The segments kept by non-maximum suppression (see the module docstring), best first.

    ``min_rest`` (cells, 0: off): a segment suppressed by better ones that has a stretch of at least this
    length farther than ``tol`` from all of them (:func:`uncovered_rest`) keeps that stretch, when
    ``rest_ok(stretch)`` (if given) allows it: the end of a curved wrinkle, which bends away from the chord
    of the piece that suppressed it (sweep seed 1144: a 21 cm arc reported as a 16 cm chord, its last 4 cm
    never ironed)."""
    order = sorted(segs, key=lambda s: (-(s.score >= min_score), -s.length))
    kept: list[Segment] = []
    for s in order:
        if all(covered_fraction(s, k, tol) <= 0.5 for k in kept):
            kept.append(s)
        elif min_rest > 0:
            rest = uncovered_rest(s, kept, tol)
            if rest is not None and rest.length >= min_rest and (rest_ok is None or rest_ok(rest)):
                kept.append(rest)
    return kept


def near_boundary(s: Segment, band_mask: np.ndarray) -> float:
    """Fraction of the segment's samples inside ``band_mask``."""
    p = np.round(s.samples(1.0)).astype(int)
    h, w = band_mask.shape
    p[:, 0] = np.clip(p[:, 0], 0, w - 1)
    p[:, 1] = np.clip(p[:, 1], 0, h - 1)
    return float(np.mean(band_mask[p[:, 1], p[:, 0]]))


def along_edge(s: Segment, edges: list, band: float, max_angle: float = math.radians(20)) -> bool:
    """Whether the segment runs along one of ``edges`` ((a, b) end points in cells: the cloth's seen edges):
    more than half its length within ``band`` cells of them, nearly parallel (``max_angle``) to the nearest."""
    if not edges:
        return False
    p = s.samples(1.0)
    best = np.full(len(p), np.inf)
    which = np.zeros(len(p), int)
    for k, (a, b) in enumerate(edges):
        a, b = np.asarray(a, float), np.asarray(b, float)
        ab = b - a
        t = np.clip(((p - a) @ ab) / max(float(ab @ ab), 1e-9), 0, 1)
        d = np.linalg.norm(p - (a + t[:, None] * ab), axis=1)
        closer = d < best
        best[closer], which[closer] = d[closer], k
    near = best <= band
    if near.mean() <= 0.5:
        return False
    a, b = (np.asarray(v, float) for v in edges[int(np.bincount(which[near]).argmax())])
    e = (b - a) / max(float(np.linalg.norm(b - a)), 1e-9)
    return math.acos(min(1.0, abs(float(e @ s.direction)))) <= max_angle


def sample_along(S: np.ndarray, s: Segment, halfwidth: int = 1) -> np.ndarray:
    """Values of map S along the segment, each the max over +-halfwidth cells across it."""
    p = s.samples(1.0)
    n = np.array([-s.direction[1], s.direction[0]])
    h, w = S.shape
    best = np.zeros(len(p), np.float32)
    for k in range(-halfwidth, halfwidth + 1):
        q = np.round(p + k * n).astype(int)
        q[:, 0] = np.clip(q[:, 0], 0, w - 1)
        q[:, 1] = np.clip(q[:, 1], 0, h - 1)
        best = np.maximum(best, S[q[:, 1], q[:, 0]])
    return best
