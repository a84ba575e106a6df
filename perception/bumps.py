"""Height bumps from the fused height map: Hessian at a coarse scale, shape index, regions, volume, PCA, GMM.

Shape index convention (pinned by tests): with ``k1 >= k2`` the eigenvalues of ``-H`` (H the Hessian of the
height, z up, so a cap has positive curvatures), ``S = (2/pi) * atan2(k1 + k2, k1 - k2)``: dome +1, ridge
+1/2, saddle 0, rut -1/2, cup -1 (Koenderink & van Doorn 1992). The paper keeps ``S in [-1/8, 5/8)`` (saddle
to ridge: the ridge points of elongated bumps). The caps of round bumps have S near +1 and would be lost, so
the window used here is ``[-1/8, 1]``: every convex-or-ridge-like point high enough above the table.

A bump is then one connected region of such points whose highest point is a local maximum of the smoothed
height within 2 scales (else it is the flank of a bigger bump or the saddle between two) and which is
smooth: its peak on the coarse-scale map keeps at least ``min_smoothness`` (0.65) of its fine-scale peak. A
Gaussian bump of sigma 1.5 cm keeps 0.78 at the default 8 mm scale; a wrinkle 1 cm wide keeps about 0.25,
and a cluster of parallel wrinkles, which the coarse scale blurs into one hump, about 0.5. With
- its *support*: the cells around the region above 10% of its peak, both measured from the level of the
  cloth around it (:func:`cloth_level`; 0 on the bare table), split between neighbouring regions by
  nearest region,
- ``center`` and the principal axes from a height-weighted PCA of the support (the bump read as a 2-D
  Gaussian density); ``axes`` are standard deviations,
- ``volume`` = sum of heights above that level over the support x cell area (``height`` stays the peak
  above the table).
Truncating a Gaussian at 10% of its peak keeps 90% of its volume and 74.4% of its variance along each axis;
both are corrected for, so an exact Gaussian bump gets its own sigma and volume back (tested).

A hump made of overlapping bumps (one summit, two or three Gaussians) is split into its components by
:mod:`perception.bumpsplit`. The GMM has one component per bump: mean ``center``, covariance ``R diag(axes^2) R^T``. ``Q(p | k)`` is that
Gaussian scaled to 1 at the centre, ``exp(-m^2 / 2)`` with m the Mahalanobis distance (paper section III-C).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from .bumpsplit import split_hump
from .fusion import HeightMap

# moments of a 2-D Gaussian truncated at the level c * peak (c = SUPPORT_LEVEL), see the module docstring
SUPPORT_LEVEL = 0.1
_VOLUME_KEPT = 1.0 - SUPPORT_LEVEL
_RHO2_HALF = math.log(1.0 / SUPPORT_LEVEL)
_VARIANCE_KEPT = (1.0 - (1.0 + _RHO2_HALF) * SUPPORT_LEVEL) / _VOLUME_KEPT


@dataclass
class Bump:
    """A smooth height bump: centre (x, y), std devs ``axes`` (first >= second), ``angle`` of the first axis."""

    center: tuple
    axes: tuple
    angle: float
    height: float
    volume: float
    region: np.ndarray | None = None  # bool mask of the support on the height-map grid (for figures)

    def covariance(self) -> np.ndarray:
        c, s = math.cos(self.angle), math.sin(self.angle)
        R = np.array([[c, -s], [s, c]])
        return R @ np.diag([self.axes[0] ** 2, self.axes[1] ** 2]) @ R.T

    def q(self, x, y, reach: float = 1.0) -> np.ndarray:
        """Q(p | k): 1 at the centre, ``exp(-m^2/2)`` at Mahalanobis distance m in units of ``reach`` x axes."""
        c, s = math.cos(self.angle), math.sin(self.angle)
        dx, dy = np.asarray(x) - self.center[0], np.asarray(y) - self.center[1]
        u, v = c * dx + s * dy, -s * dx + c * dy
        return np.exp(-0.5 * ((u / (reach * self.axes[0])) ** 2 + (v / (reach * self.axes[1])) ** 2))

    def to_json(self) -> dict:
        return {"center": [float(self.center[0]), float(self.center[1])],
                "axes": [float(self.axes[0]), float(self.axes[1])], "angle": float(self.angle),
                "height": float(self.height), "volume": float(self.volume)}


@dataclass
class Curvature:
    """Per-cell shape index ``S`` in [-1, 1], curvedness ``C`` (1/m) and the smoothed height used."""

    shape_index: np.ndarray
    curvedness: np.ndarray
    smoothed: np.ndarray


def shape_index(height: np.ndarray, cell: float, scale: float) -> Curvature:
    """Shape index and curvedness of ``height`` (m) smoothed by a Gaussian of ``scale`` metres."""
    hs = cv2.GaussianBlur(height.astype(np.float32), (0, 0), max(scale / cell, 0.5), borderType=cv2.BORDER_REPLICATE)
    hy, hx = np.gradient(hs, cell)
    hxy, hxx = np.gradient(hx, cell)
    hyy, _ = np.gradient(hy, cell)
    hxy = 0.5 * (hxy + np.gradient(hy, cell, axis=1))
    # eigenvalues of -H, k1 >= k2
    a, b, c = -hxx, -hyy, -hxy
    mean = 0.5 * (a + b)
    rad = np.sqrt(0.25 * (a - b) ** 2 + c * c)
    k1, k2 = mean + rad, mean - rad
    S = (2.0 / math.pi) * np.arctan2(k1 + k2, k1 - k2)
    C = np.sqrt(0.5 * (k1 * k1 + k2 * k2))
    return Curvature(S.astype(np.float32), C.astype(np.float32), hs)


@dataclass
class BumpParams:
    """Tunables of bump detection (all SI). See :class:`perception.config.AnalysisConfig` for the defaults."""

    scale: float = 0.008  # Gaussian smoothing before the Hessian (coarse scale)
    window: tuple = (-0.125, 1.0)  # shape-index window of bump points (paper's [-1/8, 5/8) widened to caps)
    min_height: float = 0.003  # a bump point stands this far above the table on the smoothed map
    min_curvedness: float = 2.0  # 1/m: flatter cells are not bump points (noise on a flat cloth)
    min_volume: float = 1.0e-5  # m^3: smaller regions are discarded
    min_smoothness: float = 0.65  # coarse-scale peak / fine-scale peak: lower is a sharp ridge, not a bump
    split: bool = True  # split a hump made of overlapping bumps (perception.bumpsplit)
    min_split_sigma: float = 0.012  # m: a split component thinner than this is a fold, not a bump


def find_bumps(hm: HeightMap, params: BumpParams | None = None) -> tuple[list[Bump], Curvature]:
    """Bumps of the height map, largest volume first, and the curvature maps (for figures)."""
    p = params or BumpParams()
    curv = shape_index(hm.height, hm.cell, p.scale)
    hs = curv.smoothed
    S = curv.shape_index
    points = (S >= p.window[0]) & (S <= p.window[1]) & (curv.curvedness >= p.min_curvedness) \
        & (hs >= p.min_height) & hm.valid
    n, labels = cv2.connectedComponents(points.astype(np.uint8), connectivity=8)
    if n <= 1:
        return [], curv
    # nearest candidate region for every cell, to split supports between neighbouring bumps
    dist_src = (labels == 0).astype(np.uint8)
    _, nearest = cv2.distanceTransformWithLabels(dist_src, cv2.DIST_L2, 5, labelType=cv2.DIST_LABEL_CCOMP)
    comp_of_label = np.zeros(nearest.max() + 1, np.int32)
    comp_of_label[nearest[labels > 0]] = labels[labels > 0]
    owner = comp_of_label[nearest]
    X, Y = hm.cell_centers()
    area = hm.cell * hm.cell
    h = np.where(hm.valid, hm.height, 0).astype(np.float64)
    # the support is cut on a lightly smoothed map (noise only), so the truncation level is the bump's own
    hl = cv2.GaussianBlur(hm.height.astype(np.float32), (0, 0), 1.5, borderType=cv2.BORDER_REPLICATE)
    # a bump has a summit: a region whose highest point is not a local maximum of the smoothed height is
    # the flank of a bigger bump, or the saddle between two (seen on the simulator's crowded scenes)
    k = 2 * int(round(2 * p.scale / hm.cell)) + 1
    local_max = hs >= cv2.dilate(hs, np.ones((k, k), np.uint8)) - 1e-6
    bumps = []
    for lab in range(1, n):
        region = labels == lab
        top = np.unravel_index(np.argmax(np.where(region, hs, -np.inf)), hs.shape)
        if not local_max[top]:
            continue
        peak = float(hl[region].max())
        if float(hs[region].max()) < p.min_smoothness * peak:
            continue  # sharp: wrinkles (or a cluster of them) that the coarse scale blurs into a hump
        base = cloth_level(hl, region, hm.valid)
        above = (hl - base >= SUPPORT_LEVEL * (peak - base)) & (owner == lab)
        nc, comps = cv2.connectedComponents(above.astype(np.uint8), connectivity=8)
        hit = np.bincount(comps[region], minlength=nc)
        hit[0] = 0
        support = comps == int(np.argmax(hit))
        w = np.clip(h[support] - base, 0, None)
        vol = float(w.sum() * area) / _VOLUME_KEPT
        if vol < p.min_volume or w.sum() <= 0:
            continue
        xs, ys = X[support].astype(np.float64), Y[support].astype(np.float64)
        parts = split_hump(np.stack([xs, ys], 1), h[support] - base, _VARIANCE_KEPT, p.min_height, p.min_split_sigma) \
            if p.split else None
        if parts:
            for c in parts:
                region_c = np.zeros_like(support)
                region_c[np.nonzero(support)[0][c.members], np.nonzero(support)[1][c.members]] = True
                vol_c = c.amplitude * 2 * math.pi * math.sqrt(max(np.linalg.det(c.cov), 0.0))
                if vol_c >= p.min_volume:
                    bumps.append(_bump_from_cov(c.center, c.cov, float(h[region_c].max()), vol_c, region_c))
            continue
        mx, my = float((w * xs).sum() / w.sum()), float((w * ys).sum() / w.sum())
        dx, dy = xs - mx, ys - my
        cov = np.array([[(w * dx * dx).sum(), (w * dx * dy).sum()], [(w * dx * dy).sum(), (w * dy * dy).sum()]])
        cov /= w.sum() * _VARIANCE_KEPT
        bumps.append(_bump_from_cov((mx, my), cov, float(h[support].max()), vol, support))
    bumps.sort(key=lambda b: -b.volume)
    return bumps, curv


def cloth_level(height: np.ndarray, region: np.ndarray, valid: np.ndarray, inner: float = 2.0, outer: float = 3.0,
                min_cloth: float = 0.0003) -> float:
    """The height of the cloth the bump stands on (m).

    The lower quartile, over a ring ``inner``..``outer`` times the region's own extent from its centre (the
    region read as an ellipse of its second moments, so the ring follows an elongated bump), of the cells
    standing above ``min_cloth`` (the bare table is not the cloth's level); 0 when less than half the ring
    is cloth.
    The lower quartile, not the median: the ring also holds wrinkles, above the cloth.

    The support is cut at 10% of the peak *above this level*, and weighed by the height above it: cut at
    10% of the peak above the table, a 8-10 mm bump on a 1 mm cloth took in the cloth around it, its wrinkles
    included, and came out with 2-3 times its sigma (measured on the simulator's scenes of
    ``bench/perception.py``), holding permanent wrinkles 5-8 cm away off the iron.
    """
    rs, cs = np.nonzero(region)
    if len(rs) < 3:
        return 0.0
    m = np.array([rs.mean(), cs.mean()])
    cov = np.cov(np.stack([rs, cs]).astype(np.float64)) + np.eye(2) * 0.25
    # a uniform ellipse of semi-axis a has variance a^2 / 4 along it: the region's edge is at m = 2
    pad = int(math.ceil(outer * 2 * math.sqrt(np.linalg.eigvalsh(cov).max()))) + 2
    r0, r1 = max(0, rs.min() - pad), min(region.shape[0], rs.max() + pad + 1)
    c0, c1 = max(0, cs.min() - pad), min(region.shape[1], cs.max() + pad + 1)
    R, C = np.mgrid[r0:r1, c0:c1]
    d = np.stack([R - m[0], C - m[1]], -1)
    mahal = np.sqrt(np.einsum("...i,ij,...j->...", d, np.linalg.inv(cov), d)) / 2
    ring = (mahal >= inner) & (mahal <= outer) & valid[r0:r1, c0:c1]
    v = height[r0:r1, c0:c1][ring]
    v = v[v > min_cloth]
    return float(np.percentile(v, 25)) if len(v) >= max(10, 0.5 * ring.sum()) else 0.0


def _bump_from_cov(center, cov, height, volume, region) -> Bump:
    evals, evecs = np.linalg.eigh(cov)
    order = np.argsort(evals)[::-1]
    evals, evecs = evals[order], evecs[:, order]
    angle = math.atan2(evecs[1, 0], evecs[0, 0])
    angle = (angle + math.pi / 2) % math.pi - math.pi / 2  # an axis, not a direction: in [-pi/2, pi/2)
    return Bump((float(center[0]), float(center[1])), (math.sqrt(max(evals[0], 1e-12)), math.sqrt(max(evals[1], 1e-12))),
                angle, height, volume, region)


def bump_q(bumps: list[Bump], x, y, reach: float = 1.0) -> np.ndarray:
    """Q at points (x, y): ``prod_j (1 - Q(p | k_j))`` over all bumps (1 when there is none)."""
    q = np.ones(np.broadcast(np.asarray(x), np.asarray(y)).shape)
    for b in bumps:
        q = q * (1.0 - b.q(x, y, reach))
    return q
