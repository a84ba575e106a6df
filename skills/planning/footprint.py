"""Where the sole goes on the cloth: its footprint, the area a slide sweeps, and the keep-out around bumps.

Ironing a bump flattens it into a crease (the paper's Fig. 3), so no part of the sole may come
near a bump that still stands. A bump's keep-out is the ellipse of ``sigmas`` of its standard
deviations, each grown by ``margin`` metres; the sole is kept out of it as a rectangle (its
length x width, a superset of the pointed shape), and a slide as the convex hull of its start and
end rectangles (a convex shape moved along a line sweeps exactly that). The test is exact for
those shapes: in the bump's whitened frame (axes divided by the grown sigmas) the keep-out is the
disc of radius ``sigmas`` and the footprint stays a convex polygon, so the footprint clears it
when the polygon's distance to the origin is at least ``sigmas``.
"""

from __future__ import annotations

import math

import numpy as np


def sole_rectangle(centre, yaw: float, length: float, width: float) -> np.ndarray:
    """The sole's bounding rectangle (4, 2), counter-clockwise, at ``centre`` with its long axis at ``yaw``."""
    c, s = math.cos(yaw), math.sin(yaw)
    local = np.array([(-length / 2, -width / 2), (length / 2, -width / 2), (length / 2, width / 2),
                      (-length / 2, width / 2)])
    return np.asarray(centre, float)[None] + local @ np.array([[c, s], [-s, c]])


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull of (N, 2) points (Andrew's monotone chain)."""
    pts = sorted(set(map(tuple, np.round(np.asarray(points, float), 12))))
    if len(pts) <= 2:
        return np.array(pts, float)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1], float)


def swept_sole(start, end, yaw: float, length: float, width: float) -> np.ndarray:
    """The area the sole's rectangle covers moving from ``start`` to ``end`` at ``yaw`` (a convex polygon)."""
    corners = np.vstack([sole_rectangle(start, yaw, length, width), sole_rectangle(end, yaw, length, width)])
    return convex_hull(corners)


def distance_to_polygon(poly: np.ndarray, p=(0.0, 0.0)) -> float:
    """Distance from ``p`` to a counter-clockwise convex polygon (0 inside it)."""
    p = np.asarray(p, float)
    inside = True
    best = math.inf
    for a, b in zip(poly, np.roll(poly, -1, axis=0)):
        e = b - a
        if e[0] * (p[1] - a[1]) - e[1] * (p[0] - a[0]) < 0:
            inside = False
        n2 = float(e @ e)
        t = 0.0 if n2 <= 1e-18 else min(1.0, max(0.0, float((p - a) @ e) / n2))
        best = min(best, float(np.linalg.norm(p - a - t * e)))
    return 0.0 if inside else best


def keep_out_distance(poly: np.ndarray, bump, margin: float) -> float:
    """How far ``poly`` stays from ``bump``'s centre in units of its sigmas grown by ``margin`` (0: over it)."""
    c, s = math.cos(bump.angle), math.sin(bump.angle)
    d = np.asarray(poly, float) - np.asarray(bump.center, float)[None]
    whitened = np.column_stack([(c * d[:, 0] + s * d[:, 1]) / (bump.axes[0] + margin),
                                (-s * d[:, 0] + c * d[:, 1]) / (bump.axes[1] + margin)])
    return distance_to_polygon(whitened)  # a linear map keeps the polygon convex and counter-clockwise


def first_intrusion(poly: np.ndarray, bumps, sigmas: float, margin: float):
    """The first ``(index, distance in sigmas)`` of ``bumps`` whose keep-out ``poly`` enters, or None."""
    for k, b in enumerate(bumps):
        d = keep_out_distance(poly, b, margin)
        if d < sigmas:
            return k, d
    return None


def inside_polygon(poly: np.ndarray, p, margin: float = 0.0) -> bool:
    """Whether ``p`` lies inside a counter-clockwise convex polygon at least ``margin`` from its edges."""
    p = np.asarray(p, float)
    for a, b in zip(poly, np.roll(poly, -1, axis=0)):
        e = b - a
        n = math.hypot(e[0], e[1])
        if n <= 1e-12:
            continue
        if (e[0] * (p[1] - a[1]) - e[1] * (p[0] - a[0])) / n < margin:
            return False
    return True


def placed(shape: np.ndarray, centre, yaw: float) -> np.ndarray:
    """A shape given in the sole frame (e.g. ``IronTool.footprint()``) at ``centre`` turned to ``yaw``."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.asarray(centre, float)[None] + np.asarray(shape, float) @ np.array([[c, s], [-s, c]])
