"""Depth fusion: every depth frame into one TSDF, read back as a height map.

The TSDF is the one of Open3D's tensor ``VoxelBlockGrid`` (``compute_unique_block_coordinates`` +
``integrate``, block resolution 8, as this module used until it was reproduced here), computed with numpy
in float32 in the same operations and order, so every voxel gets the same value bit for bit
(``tests/perception/test_speed_equivalence.py`` compares the two):

- each frame touches the blocks of 8^3 voxels that four points of every 8th pixel's ray fall in, from
  ``trunc`` before its depth reading to ``trunc`` behind (Open3D reads every 4th pixel of the half-size
  image passed to it);
- every voxel of a touched block projects to its pixel (truncated to integers); with a depth reading there,
  in front of it or at most ``trunc`` behind, the voxel's TSDF becomes the running mean of
  ``min(d - z, trunc) / trunc`` and its weight counts the frames.

The voxel loop (:func:`_integrate_blocks`), the clipping of the frames to the work area (:func:`_clip_pixels`),
the touched blocks' points (:func:`_touch_rays`) and the surface read-back (:func:`_surface_columns`) are
compiled by numba: one pass per voxel or pixel, in float32, the same operations in
the same order as the numpy passes they replaced (no fast-math, no fused multiply-add), so the same bits;
they release the GIL, so the frames' threads run them side by side. They are typed, so compiled when this
module is imported (about 4 s of CPU once, then read back from the cache beside the module, about 0.8 s).

Only the blocks over the voxel columns the height map is read from are integrated (Open3D integrated every
touched block, most of them never read). The height map is read straight from the voxels: the table frame
is the grid's world frame, so each vertical column of voxels is a ray from above and its topmost zero
crossing is the surface. Column heights are resampled bilinearly to the height-map cells. Cells no ray hit
(no frame saw them, or too few frames agreed) are marked invalid; :func:`fill_invalid` gives the later
stages a hole-free copy.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import cv2
import numba
import numpy as np

from .errors import ScanError

BLOCK = 8  # voxels along a block's edge (Open3D's block_resolution)
TOUCH_STRIDE = 8  # pixels between the rays whose blocks a frame touches (4 on the half-size image)
# threads preparing the frames, then integrating them, each into its own rows of voxels; the classifier's
# dense SIFT of its images runs on as many (perception.classifier.feature_maps)
THREADS = min(2, os.cpu_count() or 1)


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
    """Integrate ``depth_frames`` (list of :class:`perception.scan.DepthView`) and read back a height map.

    Depth readings whose table point falls outside the work area (plus ``margin``) or below the table by more
    than 5 cm are dropped before integration (they only cost blocks). Raises ScanError when no reading of
    any frame falls on the work area.
    """
    (x0, y0), (x1, y1) = work_area
    # the voxel columns the cells are resampled from (bilinear: the two about each cell centre, one more
    # either side for safety), in whole blocks
    need = [(int(math.floor((a + cell / 2) / voxel)) - 1, int(math.floor((b - cell / 2) / voxel)) + 2)
            for a, b in ((x0, x1), (y0, y1))]
    (bx0, bx1), (by0, by1) = [(lo // BLOCK, hi // BLOCK) for lo, hi in need]

    def prepare(f):  # the frame's clipped depth, camera, pose (table to camera) and touched blocks
        d = _clip_to_area(f, work_area, margin)
        if not np.any(d > 0):
            return None
        K = np.asarray(f.K, np.float64)
        extr = np.linalg.inv(f.T_table_camera)
        return d, K, extr, _touched_blocks(d, K, extr, voxel, trunc_voxels, float(d.max()) + 0.1)

    # frames are prepared, and then integrated, by THREADS threads (numpy releases the GIL in its loops)
    pool = ThreadPoolExecutor(THREADS) if THREADS > 1 else None
    try:
        return _fuse(list(pool.map(prepare, depth_frames)) if pool else [prepare(f) for f in depth_frames],
                     depth_frames, work_area, cell, voxel, trunc_voxels, (bx0, bx1, by0, by1), pool)
    finally:
        if pool:
            pool.shutdown()


def _fuse(prepared, depth_frames, work_area, cell, voxel, trunc_voxels, need, pool) -> HeightMap:
    (x0, y0), (x1, y1) = work_area
    bx0, bx1, by0, by1 = need
    frames, touched_lo = [], None
    for p in prepared:
        if p is None:
            continue
        d, K, extr, blocks = p
        if len(blocks):
            touched_lo = blocks.min(axis=0) if touched_lo is None else np.minimum(touched_lo, blocks.min(axis=0))
            blocks = blocks[(blocks[:, 0] >= bx0) & (blocks[:, 0] <= bx1) & (blocks[:, 1] >= by0) & (blocks[:, 1] <= by1)]
        frames.append((d, K, extr, blocks))
    if not frames:
        raise ScanError(getattr(depth_frames[0], "source", "<memory>"),
                        "no depth reading falls on the work area (wrong pose or all holes)")
    weight_threshold = float(min(3, max(1, len(frames) // 3)))
    zs = [b[:, 2] for *_, b in frames if len(b)]
    rows, cols = grid_shape(work_area, cell)
    if not zs:  # no reading on the columns the map reads
        return HeightMap(np.zeros((rows, cols), np.float32), np.zeros((rows, cols), bool), (x0, y0), cell)
    bz0, bz1 = int(min(z.min() for z in zs)), int(max(z.max() for z in zs))
    org = np.array([bx0, by0, bz0])
    shape = (bz1 - bz0 + 1, by1 - by0 + 1, bx1 - bx0 + 1)  # blocks (z, y, x)
    tsdf = np.zeros(tuple(n * BLOCK for n in shape), np.float32)  # voxels (z, y, x)
    weight = np.zeros_like(tsdf)
    touched = []
    for *_, blocks in frames:
        t = np.zeros(shape, bool)
        kb = blocks - org
        t[kb[:, 2], kb[:, 1], kb[:, 0]] = True
        touched.append(t)

    def into_rows(r0, r1):  # every frame in turn into the block rows r0..r1 (voxels of other rows untouched)
        for (d, K, extr, *_), t in zip(frames, touched):
            _integrate(tsdf[:, r0 * BLOCK:r1 * BLOCK], weight[:, r0 * BLOCK:r1 * BLOCK], t[:, r0:r1],
                       org + np.array([0, r0, 0]), d, K, extr, voxel, trunc_voxels)

    # the rows are split between the threads: each voxel is one thread's
    cuts = np.linspace(0, shape[1], THREADS + 1).round().astype(int)
    if pool is not None and shape[1] >= 2 * THREADS:
        list(pool.map(lambda r: into_rows(*r), zip(cuts[:-1], cuts[1:])))
    else:
        into_rows(0, shape[1])
    zgrid, zvalid = _surface(tsdf, weight, weight_threshold, bz0 * BLOCK, voxel)
    # the resampling coordinates are relative to the first voxel column of every block the frames touched
    # (as when all were integrated), the columns not integrated are empty
    lo = np.asarray(touched_lo[:2], np.int64) * BLOCK
    gx0, gy0 = lo[0] * voxel, lo[1] * voxel
    src_z = np.zeros((max(1, (by1 + 1) * BLOCK - lo[1]), max(1, (bx1 + 1) * BLOCK - lo[0])), np.float32)
    src_v = np.zeros(src_z.shape, bool)
    oy, ox = by0 * BLOCK - lo[1], bx0 * BLOCK - lo[0]
    sy, sx = max(0, -oy), max(0, -ox)
    src_z[oy + sy:oy + zgrid.shape[0], ox + sx:ox + zgrid.shape[1]] = zgrid[sy:, sx:]
    src_v[oy + sy:oy + zgrid.shape[0], ox + sx:ox + zgrid.shape[1]] = zvalid[sy:, sx:]
    return columns_to_height_map(src_z, src_v, (gx0, gy0), voxel, (x0, y0), (rows, cols), cell)


def columns_to_height_map(z: np.ndarray, valid: np.ndarray, origin, voxel: float, map_origin, shape,
                          cell: float) -> HeightMap:
    """The voxel columns' surface (``z``, ``valid``; column (0, 0) at ``origin``) resampled to the height
    map's cells (bilinear); a cell is valid when all four voxel columns around it are, the rest filled."""
    (gx0, gy0), (x0, y0), (rows, cols) = origin, map_origin, shape
    hm_x = x0 + (np.arange(cols, dtype=np.float32) + 0.5) * cell
    hm_y = y0 + (np.arange(rows, dtype=np.float32) + 0.5) * cell
    mx, my = [a.astype(np.float32) for a in np.meshgrid((hm_x - gx0) / voxel, (hm_y - gy0) / voxel)]
    height = cv2.remap(np.where(valid, z, 0).astype(np.float32), mx, my, cv2.INTER_LINEAR,
                       borderMode=cv2.BORDER_CONSTANT, borderValue=0)
    support = cv2.remap(valid.astype(np.float32), mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                        borderValue=0)
    inside = support > 0.999
    hm = HeightMap(np.where(inside, height, 0).astype(np.float32), inside, (x0, y0), cell)
    hm.height = fill_invalid(hm.height, hm.valid)
    return hm


_F32 = np.float32
# the compiled loops: typed, so compiled (or read from the cache beside this module) when it is imported, not
# at the first fusion: a process forked after the import (a sweep's missions) has them ready
# error_model="numpy": no test for a zero divisor before each division (none is zero: each divides by a
# camera depth > 0, a weight + 1, the truncation, a focal length, a block's size or a crossing's tb - ta < 0)
_JIT = dict(nogil=True, cache=True, boundscheck=False, error_model="numpy")


def _touched_blocks(d: np.ndarray, K: np.ndarray, extr: np.ndarray, voxel: float, trunc_voxels: float,
                    dmax: float) -> np.ndarray:
    """The blocks (N, 3) (x, y, z block indices) the frame's depth readings touch, each as often as a point does.

    As Open3D's ``DepthTouch`` given the half-size image (intrinsics halved) and its stride of 4: every 4th
    pixel of that image is a ray through the camera centre, unprojected at unit depth, and the blocks of four
    points evenly spaced from ``d - trunc`` to ``d + trunc`` along it are touched. float32 throughout.
    """
    half_shape = ((d.shape[0] + 1) // 2, (d.shape[1] + 1) // 2)
    step = TOUCH_STRIDE // 2
    rs, cs = half_shape[0] // step, half_shape[1] // step
    dd = d[::2, ::2][:rs * step:step, :cs * step:step]
    vs = _F32(voxel)
    trunc = vs * _F32(trunc_voxels)
    bsize = vs * _F32(BLOCK)
    dm = _F32(dmax)
    ok = (dd > 0) & (dd < dm)
    v, u = np.nonzero(ok)
    dd = dd[ok]
    Kh = np.asarray(K, np.float64) * np.array([[0.5], [0.5], [1.0]])
    fx, fy, cx, cy = _F32(Kh[0, 0]), _F32(Kh[1, 1]), _F32(Kh[0, 2]), _F32(Kh[1, 2])
    R, t = extr[:3, :3], extr[:3, 3]
    pose = np.eye(4)
    pose[:3, :3] = R.T
    pose[:3, 3] = -(R.T @ t)
    P = pose.astype(_F32)
    out = np.empty((4 * len(dd), 3), np.int64)
    _touch_rays(u, v, dd, P, _F32(step), cx, cy, fx, fy, trunc, dm, bsize, out)
    return out


@numba.njit("void(int64[:], int64[:], float32[:], float32[:, :], float32, float32, float32, float32, "
            "float32, float32, float32, float32, int64[:, :])", **_JIT)
def _touch_rays(u, v, dd, P, step, cx, cy, fx, fy, trunc, dm, bsize, out):
    """The block of each of the four points along every ray, float32 in Open3D's operations and order: the ray
    ``((x P[a, 0] + y P[a, 1]) + P[a, 2]) + P[a, 3] - o[a]`` of the unit-depth point ``x = ((u step - cx) 1) /
    fx`` (likewise y), the points ``o + t ray`` at ``t`` from ``max(d - trunc, 0)`` in three equal steps to
    ``min(d + trunc, dm)``, the block ``floor(p / bsize)``; point k of ray i is row ``k n + i``."""
    n = len(dd)
    one = np.float32(1.0)
    three = np.float32(3.0)
    for i in range(n):
        xc = (np.float32(u[i]) * step - cx) * one / fx
        yc = (np.float32(v[i]) * step - cy) * one / fy
        d = dd[i]
        t_min = max(d - trunc, np.float32(0.0))
        t_step = (min(d + trunc, dm) - t_min) / three
        r0 = ((xc * P[0, 0] + yc * P[0, 1]) + P[0, 2]) + P[0, 3] - P[0, 3]
        r1 = ((xc * P[1, 0] + yc * P[1, 1]) + P[1, 2]) + P[1, 3] - P[1, 3]
        r2 = ((xc * P[2, 0] + yc * P[2, 1]) + P[2, 2]) + P[2, 3] - P[2, 3]
        tt = t_min
        for k in range(4):
            out[k * n + i, 0] = math.floor((P[0, 3] + tt * r0) / bsize)
            out[k * n + i, 1] = math.floor((P[1, 3] + tt * r1) / bsize)
            out[k * n + i, 2] = math.floor((P[2, 3] + tt * r2) / bsize)
            tt = tt + t_step


def _integrate(tsdf, weight, touched, org, d, K, extr, voxel: float, trunc_voxels: float) -> None:
    """One frame into the voxel grids ``tsdf`` and ``weight`` ((z, y, x), from block ``org``), in place, over the
    ``touched`` blocks ((z, y, x) bool), as Open3D's ``integrate`` (float32, its operations in its order).

    Open3D's test of the reading against ``depth_max`` is left out: the fusion passes the frame's largest
    reading plus 10 cm, which no reading exceeds. The voxel coordinates' products with the pose's columns are
    computed here, the voxels by :func:`_integrate_blocks` (compiled; it releases the GIL)."""
    h, w = d.shape
    vs = _F32(voxel)
    E = extr.astype(_F32)
    # voxel coordinates in metres, as float(index) * voxel, and their products with the pose's columns
    nz, ny, nx = tsdf.shape
    x = (np.arange(nx) + org[0] * BLOCK).astype(_F32) * vs
    y = (np.arange(ny) + org[1] * BLOCK).astype(_F32) * vs
    z = (np.arange(nz) + org[2] * BLOCK).astype(_F32) * vs
    ex, ey, ez = [np.stack([c * E[a, i] for a in range(3)]) for i, c in enumerate((x, y, z))]
    _integrate_blocks(tsdf, weight, touched, ex, ey, ez, np.ascontiguousarray(E[:, 3]),
                      np.ascontiguousarray(d).ravel(), h, w, _F32(K[0, 0]), _F32(K[1, 1]), _F32(K[0, 2]),
                      _F32(K[1, 2]), vs * _F32(trunc_voxels))


@numba.njit("void(float32[:, :, :], float32[:, :, :], boolean[:, :, :], float32[:, ::1], float32[:, ::1], "
            "float32[:, ::1], float32[::1], float32[::1], int64, int64, float32, float32, float32, float32, "
            "float32)", **_JIT)
def _integrate_blocks(tsdf, weight, touched, ex, ey, ez, e3, flat, h, w, fx, fy, cx, cy, trunc):
    """The voxels of every touched block, one at a time, in float32 in Open3D's operations and order.

    A voxel's camera coordinate a is ``((ex[a, x] + ey[a, y]) + ez[a, z]) + e3[a]``; it projects to
    ``u = (x_c fx) / z_c + cx`` (as ``x_c fx * (1 / z_c)``), likewise ``v``; it reads the pixel
    ``(int(v), int(u))`` when ``z_c > 0`` and the pixel is on the image; with a reading ``d > 0`` there and
    ``d - z_c >= -trunc``, its TSDF becomes ``(w t + min(d - z_c, trunc) / trunc) * (1 / (w + 1))`` and its
    weight ``w + 1``. No operation is fused or reordered (numba's default: no fast-math, no contraction)."""
    nbz, nby, nbx = touched.shape
    one = np.float32(1.0)
    zero = np.float32(0.0)
    hm1 = np.float32(h - 1)
    wm1 = np.float32(w - 1)
    ntrunc = -trunc
    for bz in range(nbz):
        for by in range(nby):
            for bx in range(nbx):
                if not touched[bz, by, bx]:
                    continue
                for iz in range(bz * BLOCK, bz * BLOCK + BLOCK):
                    ez0, ez1, ez2 = ez[0, iz], ez[1, iz], ez[2, iz]
                    for iy in range(by * BLOCK, by * BLOCK + BLOCK):
                        ey0, ey1, ey2 = ey[0, iy], ey[1, iy], ey[2, iy]
                        for ix in range(bx * BLOCK, bx * BLOCK + BLOCK):
                            zc = ((ex[2, ix] + ey2) + ez2) + e3[2]
                            if not zc > zero:
                                continue
                            inv = one / zc
                            u = (((ex[0, ix] + ey0) + ez0) + e3[0]) * fx * inv + cx
                            v = (((ex[1, ix] + ey1) + ez1) + e3[1]) * fy * inv + cy
                            if not (v >= zero and u >= zero and v <= hm1 and u <= wm1):
                                continue
                            sdf = flat[np.int32(v) * w + np.int32(u)]
                            if not sdf > zero:
                                continue
                            sdf = sdf - zc
                            if not sdf >= ntrunc:
                                continue
                            if sdf > trunc:
                                sdf = trunc
                            sdf = sdf / trunc
                            wv = weight[iz, iy, ix]
                            tsdf[iz, iy, ix] = (wv * tsdf[iz, iy, ix] + sdf) * (one / (wv + one))
                            weight[iz, iy, ix] = wv + one


def _surface(tsdf: np.ndarray, weight: np.ndarray, weight_threshold: float, z0: int, voxel: float):
    """The TSDF's zero crossing in every vertical voxel column of the (z, y, x) grids: (z grid (m), valid).

    The table frame is the grid's world frame, so a vertical column of voxels is a ray from above; the
    surface is the topmost change from negative (behind the surface) to positive (in front), linearly
    interpolated, where both voxels were observed by at least ``weight_threshold`` frames. ``z0`` is the
    voxel index of the grid's first layer.
    """
    z = np.empty(tsdf.shape[1:], np.float32)
    has = np.zeros(tsdf.shape[1:], bool)
    _surface_columns(tsdf, weight, _F32(weight_threshold), int(z0), float(voxel), z, has)
    return z, has


@numba.njit("void(float32[:, :, :], float32[:, :, :], float32, int64, float64, float32[:, :], "
            "boolean[:, :])", **_JIT)
def _surface_columns(tsdf, weight, threshold, z0, voxel, z, has):
    """Per column, downwards from the top, the first voxel pair (below ``k``, above ``k + 1``) both weighed at
    least ``threshold`` with ``tsdf[k] < 0 <= tsdf[k + 1]``: ``z = float64(z0 + k + frac) * voxel`` in float32
    with ``frac = tb / (tb - ta)`` (float32); a column without one gets the top pair's ``k`` and ``frac = 0``
    (``has`` False)."""
    nz, ny, nx = tsdf.shape
    zero = np.float32(0.0)
    for y in range(ny):
        for x in range(nx):
            z[y, x] = np.float32(np.float64(z0 + nz - 2) * voxel)
    for k in range(nz - 2, -1, -1):  # layer by layer: the grids are (z, y, x)
        for y in range(ny):
            for x in range(nx):
                if has[y, x] or not (weight[k, y, x] >= threshold and weight[k + 1, y, x] >= threshold):
                    continue
                tb, ta = tsdf[k, y, x], tsdf[k + 1, y, x]
                if tb < zero and ta >= zero:
                    has[y, x] = True
                    z[y, x] = np.float32((np.float64(z0 + k) + np.float64(tb / (tb - ta))) * voxel)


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
    cached pixel grid (:func:`_clip_pixels`, compiled: each coordinate a few float32 operations a pixel).
    """
    d = np.ascontiguousarray(f.depth_m, np.float32)
    K, T = np.asarray(f.K, float), np.asarray(f.T_table_camera, float)
    xn, yn = _rays(K, d.shape)
    (x0, y0), (x1, y1) = work_area
    # the bounds in float32, as numpy compares a float32 array with a Python float
    lo = np.array([x0 - margin, y0 - margin, -0.05], np.float32)
    hi = np.array([x1 + margin, y1 + margin, np.inf], np.float32)
    out = np.empty_like(d)
    _clip_pixels(d, xn.ravel(), yn.ravel(), T[:3, :3].astype(np.float32), T[:3, 3].astype(np.float32), lo, hi,
                 out)
    return out


@numba.njit("void(float32[:, :], float32[:], float32[:], float32[:, :], float32[:], float32[:], "
            "float32[:], float32[:, :])", **_JIT)
def _clip_pixels(d, xn, yn, R, t, lo, hi, out):
    """``out = d`` where ``d > 0`` and every table coordinate ``d ((R[a, 0] xn + R[a, 1] yn) + R[a, 2]) + t[a]``
    is strictly between ``lo[a]`` and ``hi[a]``, else 0 (float32, in that order of operations)."""
    h, w = d.shape
    zero = np.float32(0.0)
    for i in range(h):
        y = yn[i]
        for j in range(w):
            dv = d[i, j]
            keep = dv > zero
            if keep:
                x = xn[j]
                for a in range(3):
                    c = dv * ((R[a, 0] * x + R[a, 1] * y) + R[a, 2]) + t[a]
                    if not (c > lo[a] and c < hi[a]):
                        keep = False
                        break
            out[i, j] = dv if keep else zero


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
