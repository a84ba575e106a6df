"""The cloth's outline on the table: a posed rectangle that a pull can drag out of shape.

The outline is the cloth's boundary, sampled every ``OUTLINE_STEP`` (corners included) counter-clockwise in
the cloth's own frame and placed on the table by the cloth's pose, plus a displacement per vertex (table
frame) that pulls add (:meth:`ClothOutline.drag`). While no pull has moved it, every test is the exact
rectangle test in the cloth frame (for an unposed cloth: ``|x| <= hx and |y| <= hy``, as before poses and
pulls existed); once moved, the dragged polygon decides.

Drag rule (docs/simulation.md, "Pulling"): a grasped edge follows the gripper. A displacement ``d`` of the
grasping tip at ``g`` moves every outline vertex ``p`` by ``d' exp(-|p - g|^2 / 2 R^2)`` (``R`` =
``DRAG_RADIUS``), where ``d'`` is ``d`` without its part into the cloth (pushing an edge inwards bunches the
cloth under the gripper: the edge does not move in). The inside of the cloth (bumps, wrinkles) stays where it
is: the slack a pull takes up comes out of the bumps.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .geometry import Pose2D, closest_edge_normal, inside_polygon, polygon_distance, simplify_polygon

OUTLINE_STEP = 0.005  # m between outline vertices
DRAG_RADIUS = 0.05  # m: how far along the edge a grasp drags it (Gaussian radius)
REPORT_TOLERANCE = 0.0002  # m: vertices closer than this to the line of their neighbours are not reported


def _rectangle_ring(hx: float, hy: float, step: float) -> np.ndarray:
    """Counter-clockwise ring of points on the rectangle |u| <= hx, |v| <= hy, corners exactly included."""
    corners = [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)]
    ring = []
    for (x0, y0), (x1, y1) in zip(corners, corners[1:] + corners[:1]):
        n = max(1, int(np.ceil(np.hypot(x1 - x0, y1 - y0) / step)))
        t = np.arange(n) / n
        ring.append(np.column_stack([x0 + t * (x1 - x0), y0 + t * (y1 - y0)]))
        ring[-1][0] = (x0, y0)
    return np.concatenate(ring)


@dataclass
class ClothOutline:
    """The boundary of a cloth of ``size`` placed at ``pose``; see the module docstring."""

    size: tuple[float, float]
    pose: Pose2D = field(default_factory=Pose2D)

    def __post_init__(self) -> None:
        self.half = (self.size[0] / 2, self.size[1] / 2)
        self._ring_local = _rectangle_ring(*self.half, OUTLINE_STEP)
        self._ring = self.pose.to_table(self._ring_local)
        self.displacement = np.zeros_like(self._ring)
        self.moved = 0.0  # largest vertex displacement so far (m)
        self._moved_box = (np.zeros(2), np.zeros(2))

    @property
    def deformed(self) -> bool:
        return self.moved > 0.0

    def polygon(self) -> np.ndarray:
        """The outline now (N, 2), table frame, counter-clockwise."""
        return self._ring + self.displacement

    def corners(self) -> np.ndarray:
        """The posed rectangle's four corners (table frame, counter-clockwise), before any drag."""
        hx, hy = self.half
        return self.pose.to_table(np.array([(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)]))

    def reported(self) -> np.ndarray:
        """The outline as ground truth reports it: the four corners while undragged, else the dragged
        polygon without its collinear vertices."""
        if not self.deformed:
            return self.corners()
        return simplify_polygon(self.polygon(), REPORT_TOLERANCE)

    def local_bounds(self) -> tuple[float, float, float, float]:
        """(umin, umax, vmin, vmax) of the outline in the cloth frame."""
        if not self.deformed:
            hx, hy = self.half
            return -hx, hx, -hy, hy
        uv = self.pose.to_local(self.polygon())
        return float(uv[:, 0].min()), float(uv[:, 0].max()), float(uv[:, 1].min()), float(uv[:, 1].max())

    # -- tests ----------------------------------------------------------
    def contains(self, xy, margin: float = 0.0) -> np.ndarray:
        """Points (..., 2) on the cloth; ``margin`` > 0 also takes points up to that far outside it."""
        xy = np.asarray(xy, float)
        hx, hy = self.half
        uv = self.pose.to_local(xy)
        if not self.deformed:
            return (np.abs(uv[..., 0]) <= hx + margin) & (np.abs(uv[..., 1]) <= hy + margin)
        # only points near the part of the edge a drag moved need the polygon test; elsewhere the rectangle holds
        shape = xy.shape[:-1]
        xy, uv = xy.reshape(-1, 2), uv.reshape(-1, 2)
        m = self.moved + margin
        outer = (np.abs(uv[..., 0]) <= hx + m) & (np.abs(uv[..., 1]) <= hy + m)
        inner = (np.abs(uv[..., 0]) <= hx - m) & (np.abs(uv[..., 1]) <= hy - m)
        out = (np.abs(uv[..., 0]) <= hx + margin) & (np.abs(uv[..., 1]) <= hy + margin)
        lo, hi = self._moved_box
        near = m + OUTLINE_STEP  # (an edge from a moved vertex to its unmoved neighbour reaches one step out)
        band = outer & ~inner & np.all((xy >= lo - near) & (xy <= hi + near), axis=-1)
        if band.any():
            pts = xy[band]
            ok = inside_polygon(self.polygon(), pts)
            if margin > 0:
                ok |= polygon_distance(self.polygon(), pts) <= margin
            out[band] = ok
        return out.reshape(shape)

    def edge_distance(self, xy) -> float:
        """Distance of one point to the cloth's edge (inside or outside)."""
        if self.deformed:
            return float(polygon_distance(self.polygon(), np.asarray(xy, float)[None, :2])[0])
        hx, hy = self.half
        u, v = self.pose.to_local(np.asarray(xy, float)[:2])
        x, y = abs(float(u)), abs(float(v))
        if x <= hx and y <= hy:
            return min(hx - x, hy - y)
        return float(np.hypot(max(x - hx, 0.0), max(y - hy, 0.0)))

    # -- the drag ---------------------------------------------------------
    def drag(self, grip, d) -> bool:
        """Move the edge grasped at ``grip`` by the tip's displacement ``d`` (table xy); True if it moved."""
        grip, d = np.asarray(grip, float)[:2], np.asarray(d, float)[:2]
        poly = self.polygon()
        n = closest_edge_normal(poly, grip)
        d = d - min(0.0, float(d @ n)) * n
        if float(np.hypot(*d)) < 1e-12:
            return False
        r2 = np.sum((poly - grip) ** 2, axis=1)
        w = np.exp(-0.5 * r2 / DRAG_RADIUS ** 2)
        w[w < 1e-6] = 0.0
        if not w.any():
            return False
        self.displacement += w[:, None] * d
        shift = np.hypot(self.displacement[:, 0], self.displacement[:, 1])
        self.moved = float(shift.max())
        # the table-frame box of every vertex that moved, where it was and where it is
        k = shift > 0
        both = np.vstack([self._ring[k], self._ring[k] + self.displacement[k]])
        self._moved_box = (both.min(axis=0), both.max(axis=0))
        return True
