"""The faster stages give the results of the code they replaced, bit for bit.

The references are the previous implementations, kept here as the oracles: for the analysis, its stages in
series on one thread (``analysis.OVERLAP = False``); for the fusion (main at 8679dfa),
Open3D's ``VoxelBlockGrid`` integrating every block the frames touch, read back voxel by voxel; for the
classifier (main at a166af6), the dense SIFT of one orientation map at a time read one histogram cell at a
time, and the SVM's decision as one expression with its temporaries.
"""

from __future__ import annotations

import math
import threading

import cv2
import numpy as np
import open3d as o3d
import pytest

from perception import analysis, classifier, dsift, fusion, outline
from perception.classifier import PixelClassifier, feature_maps, features_at
from perception.discontinuity import cloth_mask, discontinuity_scan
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


# ------------------------------------------------------------------------------------------ classifier reference
def reference_dense_sift(image, rows, cols, size=12.0):
    """Upright descriptors as dsift.py's steps say, one orientation map and one histogram cell at a time."""
    cell = 3.0 * size / 2.0
    pad = int(math.ceil(cell * (dsift.N_CELLS / 2 + 1))) + 1
    L = cv2.GaussianBlur(image.astype(np.float32), (0, 0), dsift.BASE_SIGMA)
    dx = np.zeros_like(L)
    dy = np.zeros_like(L)
    dx[1:-1, 1:-1] = L[1:-1, 2:] - L[1:-1, :-2]
    dy[1:-1, 1:-1] = L[:-2, 1:-1] - L[2:, 1:-1]
    mag = np.hypot(dx, dy)
    obin = (np.arctan2(dy, dx) % (2 * math.pi)) * (8 / (2 * math.pi))
    o0 = np.floor(obin).astype(np.int32) % 8
    frac = (obin - np.floor(obin)).astype(np.float32)
    half = int(math.floor(cell))
    tri = np.maximum(0.0, 1.0 - np.abs(np.arange(-half, half + 1, dtype=np.float32)) / cell).astype(np.float32)
    pooled = []
    for o in range(8):
        m = np.where(o0 == o, mag * (1 - frac), 0) + np.where((o0 + 1) % 8 == o, mag * frac, 0)
        m = np.pad(m.astype(np.float32), pad)
        pooled.append(cv2.sepFilter2D(m, cv2.CV_32F, tri, tri, borderType=cv2.BORDER_CONSTANT))
    centers = np.arange(4) - 1.5
    offsets = np.round(centers * cell).astype(int)
    weights = np.exp(-(centers[:, None] ** 2 + centers[None, :] ** 2) / 8.0)
    r, c = rows + pad, cols + pad
    out = np.empty((len(r), 4, 4, 8), np.float32)
    for i, di in enumerate(offsets):
        for j, dj in enumerate(offsets):
            for o in range(8):
                out[:, i, j, o] = pooled[o][r + di, c + dj] * weights[i, j]
    d = out.reshape(len(r), -1)
    d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
    np.minimum(d, 0.2, out=d)
    d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
    return d


def reference_decision(m: PixelClassifier, X):
    Z = (X - m.mean) / m.scale
    d2 = (Z * Z).sum(1)[:, None] - 2 * Z @ m.landmarks.T + (m.landmarks ** 2).sum(1)[None, :]
    K = np.exp(-m.gamma * np.maximum(d2, 0))
    return K @ (m.normalization.T.astype(np.float64) @ m.coef.astype(np.float64)).astype(np.float32) + m.intercept


@pytest.fixture(scope="module")
def master_disc(master_scan):
    hm = fuse_height_map(master_scan.depth_frames, master_scan.work_area)
    disc = discontinuity_scan(master_scan.lights, hm, master_scan.color_K, master_scan.T_table_color)
    return hm, disc, cloth_mask(disc, hm)


def test_dense_sift_is_the_one_map_and_one_cell_at_a_time(master_disc):
    _, disc, _ = master_disc
    fm = feature_maps(disc)
    rows, cols = np.nonzero(disc.valid)  # every cell, the border's included
    for image in (fm.sift_image, fm.sift_ratio_image):
        assert np.array_equal(dsift.DenseSift(image, 12.0).at(rows, cols), reference_dense_sift(image, rows, cols))


@pytest.mark.parametrize("threads", [1, 2])
def test_the_shipped_models_scores_are_those_of_the_reference_features_and_decision(master_disc, threads, monkeypatch):
    monkeypatch.setattr(fusion, "THREADS", threads)
    hm, disc, cloth = master_disc
    model = PixelClassifier.load(None)
    assert model.sift_source == "both" and model.sift_octave == 0  # what the references stand for
    assert model.extra_sift == (("ratio", 6.0),)
    S = model.score_map(disc, mask=cloth, stride=1, hm=hm)
    fm = feature_maps(disc)  # no dense SIFT made ahead: each is made when read
    rows, cols = model.candidates(fm, cloth & disc.valid, 1)
    X = features_at(fm, rows, cols, model.sift_size, sift_source="both", extra_sift=model.extra_sift)
    assert np.array_equal(X[:, :128], reference_dense_sift(fm.sift_image, rows, cols))
    assert np.array_equal(X[:, 128:256], reference_dense_sift(fm.sift_ratio_image, rows, cols))
    assert np.array_equal(X[:, 256:384], reference_dense_sift(fm.sift_ratio_image, rows, cols, 6.0))
    f = reference_decision(model, X)
    assert np.array_equal(model.decision(X), f)
    ref = np.zeros_like(S)
    ref[rows, cols] = 1.0 / (1.0 + np.exp(np.clip(model.platt_a * f + model.platt_b, -50, 50)))
    assert len(rows) > 1000 and (ref > 0.5).sum() > 50  # the scan's wrinkles are scored
    assert np.array_equal(S, ref)


def test_the_candidate_criterion_of_a_list_of_maps_is_that_of_their_stack(master_disc):
    shading = feature_maps(master_disc[1]).shading
    stacked = np.maximum(np.max(shading[list(classifier.CANDIDATE_RIDGES)], axis=0),
                         classifier.EDGE_WEIGHT * np.max(shading[list(classifier.CANDIDATE_EDGES)], axis=0))
    assert np.array_equal(classifier.candidate_strength(list(shading)), stacked)
    assert np.array_equal(classifier.candidate_strength(shading), stacked)


# --------------------------------------------------------------------------------------------- outline reference
def reference_is_simple(p) -> bool:
    """The polygon test edge pair by edge pair, as it was (main at a166af6)."""
    def orient(p, q, r):
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])

    n = len(p)
    if n < 3 or len({(float(a), float(b)) for a, b in p}) < n:
        return False
    for i in range(n):
        for j in range(i + 2, n):
            if i == 0 and j == n - 1:
                continue
            a, b, c, d = p[i], p[(i + 1) % n], p[j], p[(j + 1) % n]
            if orient(a, b, c) * orient(a, b, d) < 0 and orient(c, d, a) * orient(c, d, b) < 0:
                return False
    x, y = p[:, 0], p[:, 1]
    return abs(0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))) > 0


def test_the_polygon_test_of_all_edge_pairs_at_once_is_the_pair_by_pair_one():
    rng = np.random.default_rng(3)
    seen = set()
    for k in range(1500):
        n = int(rng.integers(3, 40))
        if k % 3 == 0:  # star-shaped: simple
            ang = np.sort(rng.random(n)) * 2 * np.pi
            p = np.c_[np.cos(ang), np.sin(ang)] * (1 + 0.3 * rng.random(n))[:, None]
        elif k % 3 == 1:  # on a small lattice: touching, collinear and repeated vertices
            p = rng.integers(0, 6, (n, 2)).astype(float)
        else:
            p = rng.random((n, 2))
        expected = reference_is_simple(p)
        assert outline.is_simple(p) == expected
        seen.add(expected)
    assert seen == {True, False}


# ------------------------------------------------------------------------------------------- overlapped stages
def _same_analysis(a, b):
    assert np.array_equal(a.height_map.height, b.height_map.height)
    assert np.array_equal(a.curvature.shape_index, b.curvature.shape_index)
    assert [x.to_json() for x in a.bumps] == [x.to_json() for x in b.bumps]
    assert np.array_equal(a.discontinuity.combined, b.discontinuity.combined)
    assert np.array_equal(a.cloth_mask, b.cloth_mask)
    assert np.array_equal(a.score_map, b.score_map)
    assert [w.to_json() for w in a.wrinkles] == [w.to_json() for w in b.wrinkles]
    assert a.cloth.to_json() == b.cloth.to_json()


def _analysis_threads():
    return [t for t in threading.enumerate() if t.name.startswith("analysis-height")]


def test_the_overlapped_stages_give_the_analysis_in_series_and_leave_no_thread(master_scan, monkeypatch):
    monkeypatch.setattr(fusion, "THREADS", 2)
    monkeypatch.setattr(analysis, "OVERLAP", False)
    serial = analysis.analyze(master_scan)
    monkeypatch.setattr(analysis, "OVERLAP", True)
    overlapped = analysis.analyze(master_scan)
    _same_analysis(serial, overlapped)
    assert not _analysis_threads()
    # the height evidence's segments found beforehand are those find_segments finds from H itself
    from perception.standing import height_score
    an, cfg = overlapped, overlapped.config
    H = height_score(an.height_map, an.cloth_mask, k=cfg.standing_sigmas) * an.cloth_mask
    again = analysis.wrinkles_from_scores(an.score_map, an.cloth_mask, an.height_map, cfg, an.bumps,
                                          an.discontinuity, an.cloth, H)
    assert [w.to_json() for w in again] == [w.to_json() for w in an.wrinkles]
    assert list(overlapped.timings) == list(analysis.STAGES)
    assert overlapped.timings["total"] <= sum(v for k, v in overlapped.timings.items() if k != "total") + 1e-3


@pytest.mark.parametrize("where", ["bumps", "classifier", "both"])
def test_an_error_on_either_thread_is_the_one_the_stages_in_series_raise(master_scan, monkeypatch, where):
    from perception.errors import ModelError, ScanError

    monkeypatch.setattr(fusion, "THREADS", 2)
    monkeypatch.setattr(analysis, "OVERLAP", True)
    if where in ("bumps", "both"):
        def bad_bumps(*a, **k):
            raise ScanError("scan", "bumps failed")
        monkeypatch.setattr(analysis, "find_bumps", bad_bumps)
    if where in ("classifier", "both"):
        def bad_scores(*a, **k):
            raise ModelError("model", "scores failed")
        monkeypatch.setattr(PixelClassifier, "score_map", bad_scores)
    # in series the bumps ran first: with both failing, theirs is the error
    with pytest.raises(ModelError if where == "classifier" else ScanError):
        analysis.analyze(master_scan)
    assert not _analysis_threads()
