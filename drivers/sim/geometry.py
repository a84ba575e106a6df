"""Plane geometry of the simulated cloth: its pose on the table, polylines (wrinkles) and polygons (its outline).

All functions take and return table-frame metres unless their name says "local" (the cloth's own frame:
origin at its centre, u along its first side). An identity pose maps points to themselves exactly (bit for
bit), so a scenario without ``cloth.pose`` computes exactly what it did before poses existed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.path import Path as _MplPath


@dataclass(frozen=True)
class Pose2D:
    """A rigid placement in the plane: the local frame's origin at ``offset``, its u axis at ``angle`` (rad)."""

    offset: tuple[float, float] = (0.0, 0.0)
    angle: float = 0.0

    @property
    def identity(self) -> bool:
        return self.offset == (0.0, 0.0) and self.angle == 0.0

    def to_local(self, xy) -> np.ndarray:
        """Table points (..., 2) in the local frame."""
        xy = np.asarray(xy, float)
        if self.identity:
            return xy
        c, s = np.cos(self.angle), np.sin(self.angle)
        dx, dy = xy[..., 0] - self.offset[0], xy[..., 1] - self.offset[1]
        return np.stack([c * dx + s * dy, -s * dx + c * dy], -1)

    def to_table(self, uv) -> np.ndarray:
        """Local points (..., 2) in the table frame."""
        uv = np.asarray(uv, float)
        if self.identity:
            return uv
        c, s = np.cos(self.angle), np.sin(self.angle)
        u, v = uv[..., 0], uv[..., 1]
        return np.stack([c * u - s * v + self.offset[0], s * u + c * v + self.offset[1]], -1)


# ------------------------------------------------------------------ polylines
def segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance of points (..., 2) to segment ab, and the clamped parameter t in [0, 1] of the closest point."""
    ab = b - a
    t = np.clip(((points - a) @ ab) / max(float(ab @ ab), 1e-12), 0.0, 1.0)
    closest = a + t[..., None] * ab
    return np.linalg.norm(points - closest, axis=-1), t


def arc_length(path: np.ndarray) -> float:
    """Length of a polyline (M, 2)."""
    d = np.diff(np.asarray(path, float), axis=0)
    return float(np.sum(np.hypot(d[:, 0], d[:, 1])))


def _fractions(path: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each segment's start and length as fractions of the polyline's length (one segment: exactly 0 and 1)."""
    d = np.diff(path, axis=0)
    seg = np.hypot(d[:, 0], d[:, 1])
    total = max(float(seg.sum()), 1e-12)
    return np.concatenate([[0.0], np.cumsum(seg)[:-1]]) / total, seg / total


def along(path: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Points (N, 2) at normalised arc-length parameters ``t`` (N,) in [0, 1] along a polyline (M, 2)."""
    path = np.asarray(path, float)
    t = np.asarray(t, float)
    start, frac = _fractions(path)
    k = np.clip(np.searchsorted(start, t, side="right") - 1, 0, len(frac) - 1)
    local = np.where(frac[k] > 0, (t - start[k]) / np.maximum(frac[k], 1e-300), 0.0)
    a, b = path[k], path[k + 1]
    return a + local[:, None] * (b - a)


def polyline_distance(points: np.ndarray, path: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance of points (..., 2) to a polyline (M, 2), and the normalised arc-length parameter (in [0, 1])
    of the closest point. For one segment this is exactly :func:`segment_distance`."""
    path = np.asarray(path, float)
    if len(path) == 2:
        return segment_distance(points, path[0], path[1])
    start, frac = _fractions(path)
    best_d, best_t = None, None
    for k in range(len(path) - 1):
        d, t = segment_distance(points, path[k], path[k + 1])
        t = start[k] + t * frac[k]
        if best_d is None:
            best_d, best_t = d, t
        else:
            closer = d < best_d
            best_d, best_t = np.where(closer, d, best_d), np.where(closer, t, best_t)
    return best_d, best_t


# ------------------------------------------------------------------ polygons
def inside_polygon(poly: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Which points (N, 2) lie inside the simple polygon ``poly`` (M, 2) (boundary points count as inside)."""
    points = np.atleast_2d(np.asarray(points, float))
    if len(points) == 0:
        return np.zeros(0, bool)
    poly = np.asarray(poly, float)
    x, y = poly[:, 0], poly[:, 1]
    ccw = float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))) > 0
    # a tiny radius of the sign that grows the polygon takes boundary points in (positive for counter-clockwise)
    return _MplPath(poly, closed=False).contains_points(points, radius=1e-9 if ccw else -1e-9)


def polygon_distance(poly: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Distance of points (N, 2) to the boundary of the polygon (M, 2) (inside or outside)."""
    points = np.atleast_2d(np.asarray(points, float))
    poly = np.asarray(poly, float)
    best = np.full(len(points), np.inf)
    a, b = poly, np.roll(poly, -1, axis=0)
    ab = b - a
    L2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-18)
    for start in range(0, len(points), 4096):  # points x edges in blocks
        p = points[start:start + 4096, None, :]
        t = np.clip(np.einsum("nmj,mj->nm", p - a, ab) / L2, 0.0, 1.0)
        d = np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)
        best[start:start + 4096] = d.min(axis=1)
    return best


def closest_edge_normal(poly: np.ndarray, point) -> np.ndarray:
    """Outward unit normal of the edge of the counter-clockwise polygon ``poly`` closest to ``point``."""
    poly = np.asarray(poly, float)
    a, b = poly, np.roll(poly, -1, axis=0)
    ab = b - a
    L2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-18)
    p = np.asarray(point, float)
    t = np.clip(((p - a) * ab).sum(1) / L2, 0.0, 1.0)
    k = int(np.argmin(np.linalg.norm(p - (a + t[:, None] * ab), axis=1)))
    e = ab[k] / np.sqrt(L2[k])
    return np.array([e[1], -e[0]])


def simplify_polygon(poly: np.ndarray, tolerance: float) -> np.ndarray:
    """The polygon with the vertices dropped that lie within ``tolerance`` of the line through their
    neighbours (Douglas-Peucker on the closed ring); corners stay."""
    poly = np.asarray(poly, float)
    n = len(poly)
    if n <= 4:
        return poly
    keep = np.zeros(n, bool)
    # split the ring at its vertex 0 and at the vertex farthest from it, then simplify both chains
    far = int(np.argmax(np.linalg.norm(poly - poly[0], axis=1)))
    keep[[0, far]] = True
    stack = [(0, far), (far, n)]
    while stack:
        i, j = stack.pop()
        if j - i < 2:
            continue
        a, b = poly[i], poly[j % n]
        d, _ = segment_distance(poly[i + 1:j], a, b)
        k = int(np.argmax(d))
        if d[k] > tolerance:
            keep[i + 1 + k] = True
            stack += [(i, i + 1 + k), (i + 1 + k, j)]
    return poly[keep]
