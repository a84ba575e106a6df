"""Depth fusion: every depth frame into one TSDF (Open3D tensor ``VoxelBlockGrid``), read back as a height map.

The legacy ``ScalableTSDFVolume`` stays empty in Open3D 0.20, hence the tensor grid. The height map is read
straight from the voxels: the table frame is the grid's world frame, so each vertical column of voxels is a
ray from above and its topmost zero crossing is the surface (exact, and faster than ``ray_cast`` from a
far virtual camera, which spends its time on the range map). Column heights are resampled bilinearly
to the height-map cells. Cells no ray hit (no frame saw them, or too few frames agreed)
are marked invalid; :func:`fill_invalid` gives the later stages a hole-free copy.
"""

from __future__ import annotations

from dataclasses import dataclass

import math

import numpy as np
import open3d as o3d
import cv2

from .errors import ScanError



@dataclass
class HeightMap:
    """Heights (m, table frame z) on a regular grid over the work area.

    ``height[r, c]`` is the cell centred at ``x = x0 + (c + 0.5) * cell``, ``y = y0 + (r + 0.5) * cell``
    (row index grows with y: plot with ``origin="lower"``). ``valid`` is False where no reading exists;
    ``height`` there holds the filled value from the neighbours (see :func:`fill_invalid`).
    """

    height: np.ndarray
    valid: np.ndarray
    origin: tuple
    cell: float

    @property
    def shape(self) -> tuple:
        return self.height.shape

    def cell_centers(self) -> tuple[np.ndarray, np.ndarray]:
        """X, Y arrays (same shape as ``height``) of the table-frame cell centres."""
        h, w = self.shape
        xs = self.origin[0] + (np.arange(w) + 0.5) * self.cell
        ys = self.origin[1] + (np.arange(h) + 0.5) * self.cell
        return np.meshgrid(xs.astype(np.float32), ys.astype(np.float32))

    def to_xy(self, col, row) -> tuple[np.ndarray, np.ndarray]:
        """Table (x, y) of fractional cell coordinates."""
        return self.origin[0] + (np.asarray(col) + 0.5) * self.cell, self.origin[1] + (np.asarray(row) + 0.5) * self.cell


def grid_shape(work_area, cell: float) -> tuple[int, int]:
    (x0, y0), (x1, y1) = work_area
    return int(round((y1 - y0) / cell)), int(round((x1 - x0) / cell))


def fuse_height_map(depth_frames, work_area, cell: float = 0.0015, voxel: float = 0.003,
                    trunc_voxels: float = 4.0, margin: float = 0.03) -> HeightMap:
    """Integrate ``depth_frames`` (list of :class:`perception.scan.DepthView`) and ray cast a height map.

    Depth readings whose table point falls outside the work area (plus ``margin``) or below the table by more
    than 5 cm are dropped before integration (they only cost blocks). Raises ScanError when no reading of
    any frame falls on the work area.
    """
    (x0, y0), (x1, y1) = work_area
    # the block budget covers the work area a few blocks deep: allocating far more costs real time
    block = 8 * voxel
    nblocks = int(math.ceil((x1 - x0 + 2 * margin) / block + 1) * math.ceil((y1 - y0 + 2 * margin) / block + 1) * 8)
    vbg = o3d.t.geometry.VoxelBlockGrid(attr_names=("tsdf", "weight"), attr_dtypes=(o3d.core.float32, o3d.core.float32),
                                        attr_channels=((1,), (1,)), voxel_size=voxel, block_resolution=8,
                                        block_count=max(nblocks, 1000))
    used = 0
    for f in depth_frames:
        d = _clip_to_area(f, work_area, margin)
        if not np.any(d > 0):
            continue
        used += 1
        depth = o3d.t.geometry.Image(o3d.core.Tensor(np.ascontiguousarray(d)))
        K = o3d.core.Tensor(np.asarray(f.K, np.float64))
        extr = o3d.core.Tensor(np.linalg.inv(f.T_table_camera))
        dmax = float(d.max()) + 0.1
        # blocks are 8 voxels wide: every other pixel finds the same ones, at a quarter of the cost
        half = o3d.t.geometry.Image(o3d.core.Tensor(np.ascontiguousarray(d[::2, ::2])))
        Kh = np.asarray(f.K, np.float64) * np.array([[0.5], [0.5], [1.0]])
        blocks = vbg.compute_unique_block_coordinates(half, o3d.core.Tensor(Kh), extr, 1.0, dmax, trunc_voxels)
        vbg.integrate(blocks, depth, K, extr, 1.0, dmax, trunc_voxels)
    if used == 0:
        raise ScanError(getattr(depth_frames[0], "source", "<memory>"),
                        "no depth reading falls on the work area (wrong pose or all holes)")
    weight_threshold = float(min(3, max(1, used // 3)))
    zgrid, zvalid, gx0, gy0 = _surface_from_columns(vbg, voxel, weight_threshold)
    rows, cols = grid_shape(work_area, cell)
    hm_x = x0 + (np.arange(cols, dtype=np.float32) + 0.5) * cell
    hm_y = y0 + (np.arange(rows, dtype=np.float32) + 0.5) * cell
    mx, my = [a.astype(np.float32) for a in np.meshgrid((hm_x - gx0) / voxel, (hm_y - gy0) / voxel)]
    # resample the voxel-column surface to the cells; a cell is valid when all four voxel columns are
    height = cv2.remap(np.where(zvalid, zgrid, 0).astype(np.float32), mx, my, cv2.INTER_LINEAR,
                       borderMode=cv2.BORDER_CONSTANT, borderValue=0)
    support = cv2.remap(zvalid.astype(np.float32), mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                        borderValue=0)
    valid = support > 0.999
    hm = HeightMap(np.where(valid, height, 0).astype(np.float32), valid, (x0, y0), cell)
    hm.height = fill_invalid(hm.height, hm.valid)
    return hm


def _surface_from_columns(vbg, voxel: float, weight_threshold: float):
    """The TSDF's zero crossing in every vertical voxel column: (z grid, valid, x of column 0, y of row 0).

    The table frame is the grid's world frame, so a vertical column of voxels is a ray from above; the
    surface is the topmost change from negative (behind the surface) to positive (in front), linearly
    interpolated, where both voxels were observed by at least ``weight_threshold`` frames.
    """
    coords, flat = vbg.voxel_coordinates_and_flattened_indices()
    xyz = coords.numpy()
    flat = flat.numpy()
    tsdf = vbg.attribute("tsdf").reshape((-1,)).numpy()[flat]
    weight = vbg.attribute("weight").reshape((-1,)).numpy()[flat]
    ijk = np.round(xyz / voxel).astype(np.int64)
    lo = ijk.min(axis=0)
    ijk -= lo
    n = ijk.max(axis=0) + 1
    T = np.full((n[1], n[0], n[2]), np.nan, np.float32)  # (y, x, z)
    ok = weight >= weight_threshold
    T[ijk[ok, 1], ijk[ok, 0], ijk[ok, 2]] = tsdf[ok]
    below, above = T[:, :, :-1], T[:, :, 1:]
    cross = (below < 0) & (above >= 0)
    has = cross.any(axis=2)
    nz = cross.shape[2]
    k = nz - 1 - np.argmax(cross[:, :, ::-1], axis=2)  # topmost crossing
    tb = np.take_along_axis(below, k[..., None], 2)[..., 0]
    ta = np.take_along_axis(above, k[..., None], 2)[..., 0]
    frac = np.where(has, tb / np.where(has, tb - ta, 1), 0)
    z = (lo[2] + k + frac) * voxel
    return z.astype(np.float32), has, lo[0] * voxel, lo[1] * voxel


_RAYS: dict = {}


def _rays(K: np.ndarray, shape) -> tuple[np.ndarray, np.ndarray]:
    """Normalised image coordinates ((u - cx) / fx, (v - cy) / fy) of every pixel, cached per camera."""
    key = (tuple(np.asarray(K, float).ravel()), tuple(shape))
    if key not in _RAYS:
        h, w = shape
        xn = ((np.arange(w, dtype=np.float32) - K[0, 2]) / K[0, 0])[None, :]
        yn = ((np.arange(h, dtype=np.float32) - K[1, 2]) / K[1, 1])[:, None]
        _RAYS[key] = (xn.astype(np.float32), yn.astype(np.float32))
    return _RAYS[key]


def _clip_to_area(f, work_area, margin) -> np.ndarray:
    """The frame's depth with readings off the work area set to 0 (a hole).

    A pixel's table point is ``t + d * (R @ ray)``; the ray's table-frame components are rank-one sums of the
    cached pixel grid, so each coordinate costs a few float32 operations on the image.
    """
    d = np.asarray(f.depth_m, np.float32)
    K, T = np.asarray(f.K, float), np.asarray(f.T_table_camera, float)
    xn, yn = _rays(K, d.shape)
    R, t = T[:3, :3].astype(np.float32), T[:3, 3].astype(np.float32)
    (x0, y0), (x1, y1) = work_area
    keep = d > 0
    for axis, lo, hi in ((0, x0 - margin, x1 + margin), (1, y0 - margin, y1 + margin), (2, -0.05, np.inf)):
        c = d * (R[axis, 0] * xn + R[axis, 1] * yn + R[axis, 2])
        c += t[axis]
        keep &= (c > lo) & (c < hi)
    return np.where(keep, d, np.float32(0))


def fill_invalid(height: np.ndarray, valid: np.ndarray, max_iter: int = 8) -> np.ndarray:
    """``height`` with invalid cells replaced by a normalised-convolution average of valid neighbours.

    Holes are filled from their rim inwards at growing scales; cells still unreached are set to the median of
    the valid heights (0 when nothing is valid).
    """
    out = np.where(valid, height, 0).astype(np.float32)
    if valid.all():
        return out
    if not valid.any():
        return np.zeros_like(out)
    m = valid.astype(np.float32)
    filled = out.copy()
    known = valid.copy()
    sigma = 1.5
    for _ in range(max_iter):
        num = cv2.GaussianBlur(filled * known, (0, 0), sigma)
        den = cv2.GaussianBlur(known.astype(np.float32), (0, 0), sigma)
        take = (~known) & (den > 1e-3)
        filled[take] = num[take] / den[take]
        known = known | take
        if known.all():
            break
        sigma *= 2
    filled[~known] = float(np.median(out[m > 0]))
    return filled
