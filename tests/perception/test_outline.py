"""The cloth's outline: a simple counter-clockwise polygon in the table frame, clipped to the work area."""

import math

import cv2
import numpy as np
import pytest

from perception.fusion import HeightMap
from perception.outline import ClothOutline, cloth_outline, is_simple, rasterize

CELL = 0.0015
ORIGIN = (-0.3, -0.25)
SHAPE = (333, 400)  # 0.4995 x 0.6 m, as the analysis rounds 0.5 m
WA = ((-0.3, -0.25), (0.3, 0.25))


def _grid() -> HeightMap:
    return HeightMap(np.zeros(SHAPE, np.float32), np.ones(SHAPE, bool), ORIGIN, CELL)


def _rect(center, size, angle):
    c, s = math.cos(angle), math.sin(angle)
    hx, hy = size[0] / 2, size[1] / 2
    return [(center[0] + c * x - s * y, center[1] + s * x + c * y) for x, y in ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))]


def _iou(a, b) -> float:
    return float((a & b).sum() / max(1, (a | b).sum()))


def _check_polygon(o: ClothOutline):
    p = np.asarray(o.polygon)
    assert is_simple(p)
    assert o.area > 0  # counter-clockwise
    assert p[:, 0].min() >= ORIGIN[0] - 1e-9 and p[:, 0].max() <= 0.3 + 1e-9
    assert p[:, 1].min() >= ORIGIN[1] - 1e-9 and p[:, 1].max() <= 0.25 + 1e-9


@pytest.mark.parametrize("center,size,angle", [((0.0, 0.0), (0.44, 0.38), 0.0), ((0.03, -0.02), (0.44, 0.38), 0.15),
                                               ((-0.04, 0.02), (0.40, 0.30), -0.2)])
def test_a_cloth_inside_the_work_area_is_outlined_where_it_lies(center, size, angle):
    hm = _grid()
    true = _rect(center, size, angle)
    mask = rasterize(true, ORIGIN, CELL, SHAPE)
    mask[100:130, 150:180] = False  # a hole (a dropout) inside is not part of the outline
    o = cloth_outline(mask, hm.valid, hm, WA)
    _check_polygon(o)
    assert not o.clipped and o.clipped_edges == ()
    assert _iou(rasterize(o.polygon, ORIGIN, CELL, SHAPE), rasterize(true, ORIGIN, CELL, SHAPE)) > 0.98
    assert len(o.polygon) <= 8  # a rectangle stays a few vertices, not a staircase
    for corner in true:  # every true corner is near a vertex
        assert min(math.dist(corner, v) for v in o.polygon) < 0.004


def test_a_cloth_beyond_the_work_area_is_clipped_to_it_and_says_so():
    hm = _grid()
    true = _rect((0.1, -0.05), (0.6, 0.5), 0.25)
    mask = rasterize(true, ORIGIN, CELL, SHAPE)
    o = cloth_outline(mask, hm.valid, hm, WA)
    _check_polygon(o)
    assert o.clipped and o.clipped_edges
    for a, b, clipped in o.edges():
        on_border = (abs(a[0] - b[0]) < 1e-9 and abs(abs(a[0] - 0.0) - 0.3) < 1e-9) or \
                    (abs(a[1] - b[1]) < 1e-9 and abs(abs(a[1]) - 0.25) < 1e-9)
        if math.dist(a, b) > 0.01:
            assert clipped == on_border, (a, b, clipped)
    # the seen edges lie on the true cloth's edges
    ref = rasterize(true, ORIGIN, CELL, SHAPE)
    assert _iou(rasterize(o.polygon, ORIGIN, CELL, SHAPE), ref) > 0.98


def test_an_edge_next_to_unseen_cells_is_clipped():
    hm = _grid()
    mask = rasterize(_rect((0.0, 0.0), (0.4, 0.3), 0.0), ORIGIN, CELL, SHAPE)
    seen = np.ones(SHAPE, bool)
    seen[:, 333:] = False  # the camera saw nothing beyond x = 0.2: the cloth's right part is not seen
    mask &= seen
    o = cloth_outline(mask, seen, hm, WA)
    _check_polygon(o)
    assert o.clipped
    right = [(a, b) for a, b, c in o.edges() if c]
    assert right and all(min(a[0], b[0]) > 0.19 for a, b in right)


def test_a_ragged_mask_still_gives_a_simple_polygon():
    hm = _grid()
    rng = np.random.default_rng(3)
    mask = rasterize(_rect((0.0, 0.0), (0.45, 0.35), 0.1), ORIGIN, CELL, SHAPE).astype(np.uint8)
    noise = (rng.random((SHAPE[0] // 6, SHAPE[1] // 6)) < 0.3).astype(np.uint8)
    edge = cv2.morphologyEx(mask, cv2.MORPH_GRADIENT, np.ones((9, 9), np.uint8)) > 0
    mask[edge] = cv2.resize(noise, SHAPE[::-1], interpolation=cv2.INTER_NEAREST)[edge]
    o = cloth_outline(mask > 0, hm.valid, hm, WA)
    _check_polygon(o)


def test_no_cloth_is_an_empty_clipped_outline_and_json_round_trips():
    hm = _grid()
    o = cloth_outline(np.zeros(SHAPE, bool), hm.valid, hm, WA)
    assert o.polygon == () and o.clipped and not o.contains(0, 0)
    full = cloth_outline(np.ones(SHAPE, bool), hm.valid, hm, WA)
    assert full.clipped and full.area == pytest.approx(0.3, rel=1e-3)
    assert full.contains(0.0, 0.0) and not full.contains(0.31, 0.0)
    again = ClothOutline.from_json(full.to_json())
    assert again.clipped_edges == full.clipped_edges and np.allclose(again.polygon, full.polygon, atol=1e-5)
