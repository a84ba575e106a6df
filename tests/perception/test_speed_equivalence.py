"""The faster stages give the results of the code they replaced, bit for bit.

The reference is the previous implementation (main at 8679dfa), kept here as the oracle: Open3D's
``VoxelBlockGrid`` integrating every block the frames touch, read back voxel by voxel.
"""

from __future__ import annotations

import math

import numpy as np
import open3d as o3d
import pytest

from perception import fusion
from perception.fusion import columns_to_height_map, fuse_height_map, grid_shape
from perception.scan import load_scan


# ------------------------------------------------------------------------------------------- fusion reference
def _reference_surface(vbg, voxel, weight_threshold):
    coords, flat = vbg.voxel_coordinates_and_flattened_indices()
    xyz = coords.numpy()
    flat = flat.numpy()
    tsdf = vbg.attribute("tsdf").reshape((-1,)).numpy()[flat]
    weight = vbg.attribute("weight").reshape((-1,)).numpy()[flat]
    ijk = np.round(xyz / voxel).astype(np.int64)
    lo = ijk.min(axis=0)
    ijk -= lo
    n = ijk.max(axis=0) + 1
    T = np.full((n[1], n[0], n[2]), np.nan, np.float32)
    ok = weight >= weight_threshold
    T[ijk[ok, 1], ijk[ok, 0], ijk[ok, 2]] = tsdf[ok]
    below, above = T[:, :, :-1], T[:, :, 1:]
    cross = (below < 0) & (above >= 0)
    has = cross.any(axis=2)
    nz = cross.shape[2]
    k = nz - 1 - np.argmax(cross[:, :, ::-1], axis=2)
    tb = np.take_along_axis(below, k[..., None], 2)[..., 0]
    ta = np.take_along_axis(above, k[..., None], 2)[..., 0]
    frac = np.where(has, tb / np.where(has, tb - ta, 1), 0)
    z = (lo[2] + k + frac) * voxel
    return z.astype(np.float32), has, lo[0] * voxel, lo[1] * voxel


def reference_fuse(depth_frames, work_area, cell=0.0015, voxel=0.004, trunc_voxels=4.0, margin=0.03):
    (x0, y0), (x1, y1) = work_area
    block = 8 * voxel
    nblocks = int(math.ceil((x1 - x0 + 2 * margin) / block + 1) * math.ceil((y1 - y0 + 2 * margin) / block + 1) * 8)
    vbg = o3d.t.geometry.VoxelBlockGrid(attr_names=("tsdf", "weight"), attr_dtypes=(o3d.core.float32, o3d.core.float32),
                                        attr_channels=((1,), (1,)), voxel_size=voxel, block_resolution=8,
                                        block_count=max(nblocks, 1000))
    used = 0
    for f in depth_frames:
        d = fusion._clip_to_area(f, work_area, margin)
        if not np.any(d > 0):
            continue
        used += 1
        depth = o3d.t.geometry.Image(o3d.core.Tensor(np.ascontiguousarray(d)))
        K = o3d.core.Tensor(np.asarray(f.K, np.float64))
        extr = o3d.core.Tensor(np.linalg.inv(f.T_table_camera))
        dmax = float(d.max()) + 0.1
        half = o3d.t.geometry.Image(o3d.core.Tensor(np.ascontiguousarray(d[::2, ::2])))
        Kh = np.asarray(f.K, np.float64) * np.array([[0.5], [0.5], [1.0]])
        blocks = vbg.compute_unique_block_coordinates(half, o3d.core.Tensor(Kh), extr, 1.0, dmax, trunc_voxels)
        vbg.integrate(blocks, depth, K, extr, 1.0, dmax, trunc_voxels)
    weight_threshold = float(min(3, max(1, used // 3)))
    zgrid, zvalid, gx0, gy0 = _reference_surface(vbg, voxel, weight_threshold)
    # the resampling to cells is the same step in both (what is compared is the TSDF's surface)
    return columns_to_height_map(zgrid, zvalid, (gx0, gy0), voxel, (x0, y0), grid_shape(work_area, cell), cell)


@pytest.fixture(scope="module")
def master_scan(scan_master):
    return load_scan(scan_master)


@pytest.mark.parametrize("cell, voxel", [(0.0015, 0.004), (0.002, 0.003), (0.001, 0.005)])
def test_the_height_map_is_the_one_of_every_touched_block_read_voxel_by_voxel(master_scan, cell, voxel):
    ref = reference_fuse(master_scan.depth_frames, master_scan.work_area, cell=cell, voxel=voxel)
    new = fuse_height_map(master_scan.depth_frames, master_scan.work_area, cell=cell, voxel=voxel)
    assert ref.height.max() > 0.012  # the scan's 18 mm bump is on the map
    assert np.array_equal(ref.valid, new.valid)
    assert np.array_equal(ref.height, new.height)


@pytest.mark.parametrize("threads", [1, 2])
def test_a_work_area_off_centre_and_a_frame_half_holes_give_the_same_map_too(master_scan, threads, monkeypatch):
    monkeypatch.setattr(fusion, "THREADS", threads)
    (x0, y0), (x1, y1) = master_scan.work_area
    area = ((x0 + 0.07, y0 + 0.03), (x1 - 0.11, y1 - 0.02))
    frames = list(master_scan.depth_frames)
    frames[2] = type(frames[2])(np.where(np.arange(640) < 320, frames[2].depth_m, 0).astype(np.float32),
                                frames[2].K, frames[2].T_table_camera)  # half a frame is holes
    ref = reference_fuse(frames, area, voxel=0.004)
    new = fuse_height_map(frames, area, voxel=0.004)
    assert np.array_equal(ref.valid, new.valid) and np.array_equal(ref.height, new.height)
