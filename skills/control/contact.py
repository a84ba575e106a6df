"""The iron against the cloth: how high the cloth stands, and whether the sole's whole footprint keeps above it.

The iron may touch the cloth only where the plan says (press and slide segments). Everywhere
else -- the transits between actions, the way to the iron rest and back -- every sample of the
motion keeps the lowest point of the sole (one of its footprint's corners, the sole being flat
and rigid) at least ``margin`` above the highest the cloth stands anywhere under the footprint.
Checking the centre alone is not enough: a sole tilted 20 deg on a joint-space transit puts its
edge 4 cm below its centre (issue 12: 9-10 mm into the cloth, dragged 7 cm).

The cloth's height is bounded by :class:`skills.planning.surface.ClothSurface` (the analysis'
bumps plus an allowance); a sample is checked against the highest that bound reaches within the
sole's circumscribed radius of the sole's centre.

:class:`SoleClearance` finds the first sample of a trajectory that breaks this, by conservative
advancement as in :mod:`.clearance`: no point of the iron moves more than the lever-weighted sum
of the iron arm's joint changes, so after a checked sample with ``g`` metres to spare the next
sample that can break the margin is the last one before that bound reaches ``g`` (divided by one plus
the steepest slope of the cloth's bound, which moves under the sole too).
"""

from __future__ import annotations

import math

import numpy as np

from skills.planning.surface import ClothSurface

from .baxter_model import SOLE_FRAME, BaxterModel
from .clearance import LEVER

MARGIN = 0.01  # m the sole's lowest point keeps above the cloth's bound outside planned contact


class SoleClearance:
    """How far the sole's footprint stays above a :class:`ClothSurface` along a trajectory."""

    def __init__(self, model: BaxterModel, footprint: np.ndarray, arm: str, margin: float = MARGIN):
        self.model = model
        shape = np.asarray(footprint, float)
        self.corners = np.column_stack([shape, np.zeros(len(shape)), np.ones(len(shape))])
        self.radius = float(np.max(np.linalg.norm(shape, axis=1)))
        self.arm = model.arm_slice(arm)
        self.margin = margin
        self.lever = LEVER[self.arm]

    def gap(self, q: np.ndarray, surface: ClothSurface) -> tuple[float, tuple[float, float], float]:
        """(height of the sole's lowest corner above the cloth's bound, where, the sole's tilt in degrees)."""
        T = self.model.pose(SOLE_FRAME, q)
        corners = self.corners @ T.T
        low = float(corners[:, 2].min())
        xy = (float(T[0, 3]), float(T[1, 3]))
        tilt = math.degrees(math.acos(max(-1.0, min(1.0, float(T[2, 2])))))
        return low - surface.height_near(xy, self.radius), xy, tilt

    def first_violation(self, positions: np.ndarray, surface: ClothSurface, margin: float | None = None):
        """The first sample whose sole comes within ``margin`` (default: this model's) of the cloth, as
        (index, gap in m, sole centre xy, tilt in deg), or None."""
        margin = self.margin if margin is None else margin
        n = len(positions)
        if n == 0:
            return None
        moved = (np.abs(np.diff(positions[:, self.arm], axis=0)) * self.lever).sum(axis=1)
        path = np.concatenate([[0.0], np.cumsum(moved)])
        spread = 1.0 + surface.slope
        k = 0
        while True:
            g, xy, tilt = self.gap(positions[k], surface)
            if g < margin:
                return k, g, xy, tilt
            if k == n - 1:
                return None
            nxt = int(np.searchsorted(path, path[k] + (g - margin) / spread, side="right")) - 1
            k = min(n - 1, max(nxt, k + 1))
