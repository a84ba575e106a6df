"""How high the cloth stands: the bound the iron's footprint keeps above outside planned contact.

The bound is the analysis' bumps (Gaussians of their height and axes) plus an ``allowance`` for
what the bump model does not describe: wrinkles and folds (at most 6 mm in the simulator's
envelope), bumps below the detection threshold (3 mm), the cloth's thickness. The mission and
``ironing plan`` build it from the same analysis, so both plan the same motions (the fused height
map is not in an ``ironing-analysis/1`` file).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

ALLOWANCE = 0.008  # m above the bump model the cloth may stand (wrinkles, folds, thickness)


@dataclass(frozen=True)
class ClothSurface:
    """An upper bound of the cloth's height (m, table frame): ``surface_z`` + the bumps + ``allowance``.

    ``bumps``: (centre (x, y), axes (std, std), angle, height) of each, e.g. from ``BumpTarget`` s."""

    bumps: tuple = ()
    allowance: float = ALLOWANCE
    surface_z: float = 0.0

    @classmethod
    def of(cls, bumps=(), allowance: float = ALLOWANCE, surface_z: float = 0.0) -> "ClothSurface":
        """From objects with ``center``, ``axes``, ``angle``, ``height`` (bump targets or perception's bumps)."""
        return cls(tuple((tuple(map(float, b.center[:2])), tuple(map(float, b.axes[:2])), float(b.angle),
                          float(b.height)) for b in bumps), allowance, surface_z)

    @property
    def slope(self) -> float:
        """An upper bound of how fast :meth:`height_near` changes per metre of ``xy`` (the steepest flank of
        each bump's Gaussian, h / sigma e^-1/2, summed)."""
        return sum(height / max(axes) * math.exp(-0.5) for _, axes, _, height in self.bumps)

    def height_near(self, xy, radius: float) -> float:
        """The highest the cloth may stand within ``radius`` of ``xy``: each bump's Gaussian taken at its long
        sigma in every direction, at the point of the disc nearest its centre."""
        h = self.surface_z + self.allowance
        for (cx, cy), axes, _, height in self.bumps:
            d = max(0.0, math.hypot(xy[0] - cx, xy[1] - cy) - radius)
            s = max(axes)
            h += height * math.exp(-0.5 * (d / s) ** 2)
        return h
