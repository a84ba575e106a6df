"""The cloth's state and its height field.

One :class:`Cloth` holds what the physics changes (current bump heights and
the amplitude profile along every wrinkle) and turns it into a height map
over a regular grid (``resolution`` <= 1.5 mm) with an albedo map. The grid
covers the cloth rectangle only; the bare table around it is the plane z = 0.

Shapes (heights above the flat cloth top, which lies ``thickness`` above the
table):

- a bump is a smooth anisotropic Gaussian ``h exp(-u^2/2s1^2 - v^2/2s2^2)``
  in its own axes (u along ``angle``);
- a wrinkle is a ridge with a triangular cross-section of full base width
  ``width`` and apex height ``A(t)`` (the apex is a crease: not smooth), with
  rounded (conical) ends. ``A(t)`` is sampled every ~2 mm along the wrinkle
  so that ironing a part of it lowers only that part.

A wrinkle that lies on or next to a bump (closest distance below
``on_bump_mahalanobis`` in that bump's sigmas) rides on it: its amplitude is
scaled by the bump's current height over its initial height, so pulling the
bump away removes it too.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .scenario import Bump, Scenario, Wrinkle

WRINKLE_SAMPLE_STEP = 0.002  # m between amplitude samples along a wrinkle


@dataclass
class BumpState:
    spec: Bump
    height: float  # current peak height (m)
    initial_height: float

    @property
    def axes(self) -> tuple[np.ndarray, np.ndarray]:
        c, s = np.cos(self.spec.angle), np.sin(self.spec.angle)
        return np.array([c, s]), np.array([-s, c])

    def mahalanobis(self, xy: np.ndarray) -> np.ndarray:
        """Distance of points (..., 2) from the centre in units of the bump's sigmas."""
        a1, a2 = self.axes
        d = np.asarray(xy, float) - np.asarray(self.spec.center)
        return np.hypot(d @ a1 / self.spec.sigma[0], d @ a2 / self.spec.sigma[1])

    def as_truth(self) -> dict:
        return {"center": list(self.spec.center), "sigma": list(self.spec.sigma), "angle": self.spec.angle,
                "height": self.height, "initial_height": self.initial_height}


@dataclass
class WrinkleState:
    p0: np.ndarray
    p1: np.ndarray
    height: float  # initial ridge height
    width: float
    amp: np.ndarray  # (N,) fraction of ``height`` left at each sample along p0 -> p1
    on_bump: int | None = None  # index of the bump it rides on
    origin: str = "scenario"  # "scenario" or "crease" (made by ironing a bump)

    @property
    def length(self) -> float:
        return float(np.linalg.norm(self.p1 - self.p0))

    def samples(self) -> np.ndarray:
        """(N, 2) table-frame points of the amplitude samples."""
        t = np.linspace(0.0, 1.0, len(self.amp))
        return self.p0 + t[:, None] * (self.p1 - self.p0)

    def standing_length(self, bump_ratio: float, min_height: float) -> float:
        """Length (m) of the wrinkle that still stands at least ``min_height`` high."""
        if len(self.amp) < 2:
            return 0.0
        current = self.height * self.amp * bump_ratio
        return float(np.count_nonzero(current >= min_height) * self.length / (len(current) - 1))

    def as_truth(self, bump_ratio: float, index: int) -> dict:
        current = self.height * self.amp * bump_ratio
        return {"index": index, "p0": self.p0.tolist(), "p1": self.p1.tolist(), "height": self.height,
                "width": self.width, "on_bump": self.on_bump is not None, "bump": self.on_bump,
                "origin": self.origin, "max_height": float(current.max(initial=0.0)),
                "mean_height": float(current.mean()) if len(current) else 0.0}


def new_wrinkle(w: Wrinkle, on_bump: int | None = None, origin: str = "scenario") -> WrinkleState:
    n = max(2, int(np.ceil(w.length / WRINKLE_SAMPLE_STEP)) + 1)
    return WrinkleState(np.array(w.p0, float), np.array(w.p1, float), w.height, w.width, np.ones(n), on_bump, origin)


def _segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance of points (..., 2) to segment ab, and the clamped parameter t in [0, 1]."""
    ab = b - a
    t = np.clip(((points - a) @ ab) / max(float(ab @ ab), 1e-12), 0.0, 1.0)
    closest = a + t[..., None] * ab
    return np.linalg.norm(points - closest, axis=-1), t


@dataclass
class Cloth:
    """The cloth on the table; see the module docstring. ``version`` counts changes (for render caches)."""

    size: tuple[float, float]
    thickness: float
    bumps: list[BumpState]
    wrinkles: list[WrinkleState]
    albedo_base: float
    texture: str
    contrast: float
    table_albedo: float
    seed: int
    resolution: float = 0.001
    version: int = 0
    _albedo: np.ndarray | None = field(default=None, repr=False)

    @classmethod
    def from_scenario(cls, sc: Scenario, resolution: float | None = None) -> "Cloth":
        """The initial cloth of a scenario. ``resolution`` defaults to 1 mm, or 1.5 mm for cloths larger than
        0.4 m^2 (keeps the mesh under ~0.8 M triangles so ray casting stays fast)."""
        if resolution is None:
            resolution = 0.001 if sc.cloth_size[0] * sc.cloth_size[1] <= 0.4 else 0.0015
        if not 0 < resolution <= 0.0015:
            raise ValueError(f"cloth grid resolution {resolution} m: must be in (0, 1.5 mm]")
        bumps = [BumpState(b, b.height, b.height) for b in sc.bumps]
        wrinkles = [new_wrinkle(w, _riding_bump(w, bumps, sc.physics.on_bump_mahalanobis)) for w in sc.wrinkles]
        return cls(sc.cloth_size, sc.thickness, bumps, wrinkles, sc.albedo_base, sc.texture, sc.contrast,
                   sc.table_albedo, sc.seed, resolution)

    # -- geometry -----------------------------------------------------
    @property
    def half(self) -> tuple[float, float]:
        return self.size[0] / 2, self.size[1] / 2

    def grid_axes(self) -> tuple[np.ndarray, np.ndarray]:
        """x (nx,) and y (ny,) coordinates of the height-map grid, edges included."""
        hx, hy = self.half
        nx = int(np.ceil(self.size[0] / self.resolution)) + 1
        ny = int(np.ceil(self.size[1] / self.resolution)) + 1
        return np.linspace(-hx, hx, nx), np.linspace(-hy, hy, ny)

    def contains(self, xy: np.ndarray, margin: float = 0.0) -> np.ndarray:
        hx, hy = self.half
        xy = np.asarray(xy, float)
        return (np.abs(xy[..., 0]) <= hx + margin) & (np.abs(xy[..., 1]) <= hy + margin)

    def edge_distance(self, xy: np.ndarray) -> float:
        """Distance of a point to the cloth's boundary (inside or outside)."""
        hx, hy = self.half
        x, y = abs(float(xy[0])), abs(float(xy[1]))
        if x <= hx and y <= hy:
            return min(hx - x, hy - y)
        return float(np.hypot(max(x - hx, 0.0), max(y - hy, 0.0)))

    def relief_boxes(self, margin: float = 0.0) -> list[tuple[float, float, float, float]]:
        """(xmin, xmax, ymin, ymax) around every raised feature (bumps to 4 sigma), grown by ``margin``."""
        boxes = []
        for b in self.bumps:
            if b.height > 0:
                r = 4.0 * max(b.spec.sigma) + margin
                boxes.append((b.spec.center[0] - r, b.spec.center[0] + r, b.spec.center[1] - r, b.spec.center[1] + r))
        for w in self.wrinkles:
            if w.amp.max(initial=0.0) > 0:
                lo = np.minimum(w.p0, w.p1) - w.width - margin
                hi = np.maximum(w.p0, w.p1) + w.width + margin
                boxes.append((lo[0], hi[0], lo[1], hi[1]))
        return boxes

    def bump_ratio(self, wrinkle: WrinkleState) -> float:
        if wrinkle.on_bump is None:
            return 1.0
        b = self.bumps[wrinkle.on_bump]
        return b.height / b.initial_height if b.initial_height > 0 else 0.0

    def wrinkle_heights(self, wrinkle: WrinkleState) -> np.ndarray:
        """Current apex height (m) at each amplitude sample."""
        return wrinkle.height * wrinkle.amp * self.bump_ratio(wrinkle)

    def heights(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Height above the flat cloth top on the grid ``x`` (nx,) by ``y`` (ny,): array (ny, nx)."""
        X, Y = np.meshgrid(x, y)
        H = np.zeros_like(X)
        for b in self.bumps:
            if b.height <= 0:
                continue
            r = 4.0 * max(b.spec.sigma)
            ix = slice(*np.searchsorted(x, [b.spec.center[0] - r, b.spec.center[0] + r]))
            iy = slice(*np.searchsorted(y, [b.spec.center[1] - r, b.spec.center[1] + r]))
            P = np.stack([X[iy, ix], Y[iy, ix]], -1)
            H[iy, ix] += b.height * np.exp(-0.5 * b.mahalanobis(P) ** 2)
        for w in self.wrinkles:
            amp = self.wrinkle_heights(w)
            if amp.max(initial=0.0) <= 0:
                continue
            lo = np.minimum(w.p0, w.p1) - w.width
            hi = np.maximum(w.p0, w.p1) + w.width
            ix = slice(*np.searchsorted(x, [lo[0], hi[0]]))
            iy = slice(*np.searchsorted(y, [lo[1], hi[1]]))
            P = np.stack([X[iy, ix], Y[iy, ix]], -1)
            d, t = _segment_distance(P, w.p0, w.p1)
            a = np.interp(t, np.linspace(0.0, 1.0, len(amp)), amp)
            ridge = a * np.clip(1.0 - 2.0 * d / w.width, 0.0, None)
            H[iy, ix] += ridge  # a wrinkle on a bump sits on top of it
        return H

    def height_map(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x, y, Z): Z (ny, nx) is the table-frame height of the cloth's top surface."""
        x, y = self.grid_axes()
        return x, y, self.thickness + self.heights(x, y)

    def features_at(self, xy: np.ndarray) -> np.ndarray:
        """Height above the flat cloth top at arbitrary points (N, 2) (0 off the cloth)."""
        P = np.atleast_2d(np.asarray(xy, float))
        H = np.zeros(len(P))
        for b in self.bumps:
            if b.height > 0:
                H += b.height * np.exp(-0.5 * b.mahalanobis(P) ** 2)
        for w in self.wrinkles:
            amp = self.wrinkle_heights(w)
            if amp.max(initial=0.0) <= 0:
                continue
            d, t = _segment_distance(P, w.p0, w.p1)
            near = d < w.width / 2
            if near.any():
                a = np.interp(t[near], np.linspace(0.0, 1.0, len(amp)), amp)
                H[near] += a * (1.0 - 2.0 * d[near] / w.width)
        return np.where(self.contains(P), H, 0.0)

    def surface_at(self, xy: np.ndarray) -> np.ndarray:
        """Table-frame z of the top surface at points (N, 2): the cloth top, or 0 on the bare table."""
        P = np.atleast_2d(np.asarray(xy, float))
        return np.where(self.contains(P), self.thickness + self.features_at(P), 0.0)

    # -- albedo -------------------------------------------------------
    def albedo_map(self) -> np.ndarray:
        """(ny, nx) albedo of the cloth on the height-map grid (fixed: texture does not change)."""
        if self._albedo is None:
            self._albedo = make_albedo(self.texture, self.albedo_base, self.contrast, *self.grid_axes(), self.seed)
        return self._albedo

    def albedo_at(self, xy: np.ndarray) -> np.ndarray:
        """Albedo at points (..., 2): the cloth texture (nearest grid cell), the table's outside it."""
        xy = np.asarray(xy, float)
        x, y = self.grid_axes()
        A = self.albedo_map()
        # the grid's own spacing (size / cells), which is the resolution only when that divides the size
        ix = np.clip(np.rint((xy[..., 0] - x[0]) / (x[1] - x[0])).astype(int), 0, len(x) - 1)
        iy = np.clip(np.rint((xy[..., 1] - y[0]) / (y[1] - y[0])).astype(int), 0, len(y) - 1)
        return np.where(self.contains(xy), A[iy, ix], self.table_albedo)

    def changed(self) -> None:
        self.version += 1


def _riding_bump(w: Wrinkle, bumps: list[BumpState], limit: float) -> int | None:
    """Index of the bump a wrinkle lies on or next to (closest point within ``limit`` sigmas), or None."""
    best, best_d = None, limit
    pts = np.linspace(np.array(w.p0), np.array(w.p1), 64)
    for i, b in enumerate(bumps):
        d = float(b.mahalanobis(pts).min())
        if d <= best_d:
            best, best_d = i, d
    return best


def make_albedo(texture: str, base: float, contrast: float, x: np.ndarray, y: np.ndarray, seed: int) -> np.ndarray:
    """Albedo texture on a grid: none (uniform), weave (fine 2-3 mm thread pattern), stripes
    (1-3 cm stripes at a random angle), print (blotches with sharp edges, the hardest for the light scan).
    Values are ``base * (1 + contrast * pattern)`` clipped to (0.02, 1)."""
    rng = np.random.default_rng([seed, 17])
    X, Y = np.meshgrid(x, y)
    if texture == "none":
        pattern = np.zeros_like(X)
    elif texture == "weave":
        p = rng.uniform(0.002, 0.004)
        a = rng.uniform(0, np.pi)
        u = X * np.cos(a) + Y * np.sin(a)
        v = -X * np.sin(a) + Y * np.cos(a)
        pattern = np.sign(np.sin(2 * np.pi * u / p)) * np.sign(np.sin(2 * np.pi * v / p)) * 0.5 \
            + 0.5 * np.sin(2 * np.pi * u / p) * np.sin(2 * np.pi * v / p)
    elif texture == "stripes":
        p = rng.uniform(0.01, 0.03)
        a = rng.uniform(0, np.pi)
        u = X * np.cos(a) + Y * np.sin(a)
        pattern = np.sign(np.sin(2 * np.pi * u / p))
    elif texture == "print":
        import cv2

        small = rng.standard_normal((max(4, len(y) // 40), max(4, len(x) // 40)))
        field_ = cv2.resize(small, (len(x), len(y)), interpolation=cv2.INTER_CUBIC)
        pattern = np.where(field_ > 0.6, 1.0, np.where(field_ < -0.6, -1.0, 0.0))
    else:
        raise ValueError(f"unknown texture {texture!r}")
    return np.clip(base * (1.0 + contrast * pattern), 0.02, 1.0)
