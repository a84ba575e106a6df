"""The cloth mask: the albedo, texture and height evidence; the height-only fallback and its 60% rule."""

import cv2
import numpy as np

from perception.discontinuity import Discontinuity, cloth_mask
from perception.fusion import HeightMap

CELL = 0.0015
ORIGIN = (-0.3, -0.25)
SHAPE = (333, 400)
X, Y = np.meshgrid(ORIGIN[0] + (np.arange(SHAPE[1]) + 0.5) * CELL, ORIGIN[1] + (np.arange(SHAPE[0]) + 0.5) * CELL)
CLOTH = (np.abs(X) < 0.1) & (Y > -0.15) & (Y < 0.2)
FAR_SIDE = Y > 0.19  # the dim, noisy far side of the table: darker than the reference under both lamps


def _scene(albedo_regions, height, seed=0):
    rng = np.random.default_rng(seed)
    a = np.ones(SHAPE, np.float32)
    for region, value in albedo_regions:
        a[region] = value
    n1 = (a + 0.02 * rng.standard_normal(SHAPE)).astype(np.float32)
    n2 = (a + 0.02 * rng.standard_normal(SHAPE)).astype(np.float32)
    valid = np.ones(SHAPE, bool)
    valid[:20, :20] = False  # a corner no camera saw
    d = Discontinuity(n1, n2, np.sqrt(n1 * n1 + n2 * n2), valid)
    return d, HeightMap(height.astype(np.float32), valid, ORIGIN, CELL)


def _iou(a, b) -> float:
    return float((a & b).sum() / max(1, (a | b).sum()))


def test_a_darker_raised_cloth_is_its_own_mask():
    d, hm = _scene([(CLOTH, 0.7)], 0.001 * CLOTH)
    assert _iou(cloth_mask(d, hm), CLOTH) > 0.97


def _inside(m, region) -> float:
    return float((m & region).sum() / max(1, m.sum()))


# the height evidence is eroded by 6 mm (on a fused map the step spreads that far onto the table): on these
# sharp synthetic steps the mask lies up to 6 mm inside the edge, IoU about 0.93
def test_a_cloth_matching_the_table_is_found_by_its_height():
    d, hm = _scene([], 0.001 * CLOTH)
    m = cloth_mask(d, hm)
    assert _iou(m, CLOTH) > 0.9 and _inside(m, CLOTH) > 0.99


def test_when_the_far_side_joins_the_cloth_the_height_alone_gives_the_cloth():
    # albedo evidence: the cloth and the far side, one T-shaped region far from solid
    d, hm = _scene([(CLOTH, 0.7), (FAR_SIDE, 0.85)], 0.001 * CLOTH)
    m = cloth_mask(d, hm)
    assert _iou(m, CLOTH) > 0.9 and _inside(m, CLOTH) > 0.99


def test_a_cloth_too_thin_to_stand_up_is_not_taken_for_its_bump():
    # the same cloth at table level with one broad bump: the height evidence is the bump, holding under 60%
    # of the albedo evidence, so no boundary is trusted: the whole seen area
    bump = 0.01 * np.exp(-0.5 * (X ** 2 + Y ** 2) / 0.04 ** 2) * CLOTH
    d, hm = _scene([(CLOTH, 0.7), (FAR_SIDE, 0.85)], bump)
    assert np.array_equal(cloth_mask(d, hm), d.valid)


def _print():
    """Printed discs of 8 mm radius: a chain through the bump from corner to corner, and a few apart."""
    discs = np.zeros(SHAPE, bool)
    for cx, cy in [(0.02 + 0.011 * k, 0.03 + 0.022 * k) for k in range(-7, 8) if abs(k) > 1] + [(-0.06, 0.15)]:
        discs |= (X - cx) ** 2 + (Y - cy) ** 2 < 0.008 ** 2
    return discs


def test_a_thin_cloth_matching_the_table_is_grown_from_its_bump():
    # alt_render askew scene 407: a 0.4 mm cloth of the table's albedo with printed discs and a bump; only the
    # bump stands 0.6 mm up, the print joined to it is no solid region, and the mask was the bump (46%)
    rng = np.random.default_rng(3)
    discs = _print()
    bump = 0.01 * np.exp(-0.5 * ((X - 0.02) ** 2 + (Y - 0.03) ** 2) / 0.03 ** 2) * CLOTH
    height = cv2.GaussianBlur((0.0004 * CLOTH + bump).astype(np.float32), (0, 0), 2.0)  # the fusion's smoothing
    height += (0.00005 * rng.standard_normal(SHAPE)).astype(np.float32)
    d, hm = _scene([(discs & CLOTH, 0.6)], height)
    m = cloth_mask(d, hm)
    # the thin evidence is eroded by 9 mm (THIN_ERODE), on this 20 cm wide cloth IoU 0.90 (the bump alone: 0.32)
    assert _iou(m, CLOTH) > 0.85 and _inside(m, CLOTH) > 0.99


def test_a_thin_cloth_with_nothing_standing_up_is_not_grown_from_the_table():
    # the same cloth without its bump: no cell stands 0.6 mm up, nothing to grow from: the whole seen area
    discs = _print()
    height = cv2.GaussianBlur((0.0004 * CLOTH).astype(np.float32), (0, 0), 2.0)
    d, hm = _scene([(discs & CLOTH, 0.6)], height)
    assert np.array_equal(cloth_mask(d, hm), d.valid)
