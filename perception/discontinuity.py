"""The discontinuity scan: each light image divided by its reference, rectified onto the height-map grid.

``I'_k = I_k / I_ref_k`` removes the light's fall-off, the vignetting and the table's own texture (the
reference is the bare table under the same light). The paper's combined image is
``I = sqrt(I'_1^2 + I'_2^2)``. Both normalised images are kept: with a Lambertian cloth
``I'_k = a * s_k`` (albedo ratio a, shading s_k), so ``log I'_1 - log I'_2`` holds shading only — a printed
or striped albedo cancels, a fold does not (except a fold whose cross-section tilts equally towards both
lights; the classifier also sees each image's own ridges for those).

Rectification: every height-map cell's surface point ``(x, y, h(x, y))`` is projected into the colour camera
and the normalised images are sampled there (bilinear), so the classifier, the Hough transform and the
bump Gaussians all work in the same table-frame grid, whatever the camera pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .fusion import HeightMap

MIN_REFERENCE = 0.03  # reference pixels darker than this fraction of the work area's brightness are unusable
MIN_REFERENCE_ABS = 1e-4  # ... and never below this (a 16-bit count of about 6)
THIN_CLOTH = 0.00025  # m: a thin cloth's height above the table on the map blurred by THIN_SIGMA
THIN_SIGMA = 0.0075  # m: that blur (the table's fused noise there stays under 0.21 mm on most scans)
THIN_ERODE = 0.009  # m: the blur's spread of a 0.5-1 mm step beyond the cloth's edge, and the fusion's


@dataclass
class Discontinuity:
    """Normalised images on the height-map grid (NaN-free; ``valid`` marks cells seen in all four images)."""

    norm1: np.ndarray
    norm2: np.ndarray
    combined: np.ndarray
    valid: np.ndarray

    @property
    def log_ratio(self) -> np.ndarray:
        """``log I'_1 - log I'_2``: shading only, the albedo cancels."""
        return np.log(np.maximum(self.norm1, 1e-3)) - np.log(np.maximum(self.norm2, 1e-3))


def normalise(image: np.ndarray, reference: np.ndarray, brightness: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``image / reference`` and the mask of pixels with a usable reference.

    "Usable" is relative to ``brightness``, the reference's brightness where it matters (a dim 16-bit
    exposure is still good data): :data:`MIN_REFERENCE` of it. By default the reference's 99th percentile.
    """
    if brightness is None:
        brightness = float(np.percentile(reference, 99))
    ok = reference > max(MIN_REFERENCE_ABS, MIN_REFERENCE * brightness)
    out = np.where(ok, image / np.where(ok, reference, 1.0), 0.0).astype(np.float32)
    return out, ok


def projection_maps(hm: HeightMap, K: np.ndarray, T_table_camera: np.ndarray, image_shape) -> tuple:
    """(map_u, map_v, inside) for cv2.remap: the colour pixel seen at every height-map cell's surface point."""
    X, Y = hm.cell_centers()
    Z = hm.height.astype(np.float32)
    T_cam_table = np.linalg.inv(T_table_camera).astype(np.float32)
    R, t = T_cam_table[:3, :3], T_cam_table[:3, 3]
    xc = R[0, 0] * X + R[0, 1] * Y + R[0, 2] * Z + t[0]
    yc = R[1, 0] * X + R[1, 1] * Y + R[1, 2] * Z + t[1]
    zc = R[2, 0] * X + R[2, 1] * Y + R[2, 2] * Z + t[2]
    front = zc > 1e-3
    zc = np.where(front, zc, 1.0)
    u = (K[0, 0] * xc / zc + K[0, 2]).astype(np.float32)
    v = (K[1, 1] * yc / zc + K[1, 2]).astype(np.float32)
    h, w = image_shape[:2]
    inside = front & (u >= 0) & (u <= w - 1) & (v >= 0) & (v <= h - 1)
    return u, v, inside


def rectify(img: np.ndarray, maps, interpolation=cv2.INTER_LINEAR) -> np.ndarray:
    u, v, _ = maps
    return cv2.remap(img, u, v, interpolation, borderMode=cv2.BORDER_CONSTANT, borderValue=0)


def discontinuity_scan(lights, hm: HeightMap, color_K: np.ndarray, T_table_color: np.ndarray) -> Discontinuity:
    """Normalise both lights (list of :class:`perception.scan.LightView`) and rectify them onto ``hm``'s grid."""
    maps = projection_maps(hm, color_K, T_table_color, lights[0].image.shape)
    valid = maps[2].copy()
    norms = []
    for lv in lights:
        # the brightness over the work area, not over the whole image: a low lamp near the image's edge
        # overexposes bare table outside the work area, and 3% of that blanked the far side of the cloth
        # (a lamp 8 cm high, 63 cm from the centre: 16-bit counts of 200-340, a signal to noise of 60)
        seen = rectify(lv.reference.astype(np.float32), maps)[maps[2]]
        n, ok = normalise(lv.image, lv.reference, float(np.percentile(seen, 99)) if seen.size else None)
        norms.append(rectify(n, maps))
        valid &= rectify(ok.astype(np.uint8), maps, cv2.INTER_NEAREST) > 0
    n1, n2 = [np.where(valid, n, 0).astype(np.float32) for n in norms]
    return Discontinuity(n1, n2, np.sqrt(n1 * n1 + n2 * n2), valid)


def _shared_detail(d: Discontinuity, sigma: float, correlation: float, floor: float) -> np.ndarray:
    """Cells where the detail (image minus its blur at ``sigma`` cells) of both normalised images is
    correlated above ``correlation`` and at least ``floor`` relative to the image, shrunk by the 2.5 sigma
    that the detail of the cloth's own edge spreads onto the table."""
    h1 = np.where(d.valid, d.norm1 - cv2.GaussianBlur(d.norm1, (0, 0), sigma), 0)
    h2 = np.where(d.valid, d.norm2 - cv2.GaussianBlur(d.norm2, (0, 0), sigma), 0)
    c12 = cv2.GaussianBlur(h1 * h2, (0, 0), sigma)
    v1 = cv2.GaussianBlur(h1 * h1, (0, 0), sigma)
    v2 = cv2.GaussianBlur(h2 * h2, (0, 0), sigma)
    m = (c12 > correlation * np.sqrt(v1 * v2)) & (c12 > floor ** 2 * np.abs(d.norm1 * d.norm2))
    k = 2 * int(round(2.5 * sigma)) + 1
    return cv2.erode(m.astype(np.uint8), cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k))) > 0


def _morph(m: np.ndarray, op: int, size: float) -> np.ndarray:
    """Morphological ``op`` with a disc of ``size`` cells; beyond the grid the border cells repeat (OpenCV's
    default would count the outside as foreground in an erosion and bridge a strip of table at the border)."""
    k = max(3, int(round(size)) | 1)
    p = k
    big = cv2.copyMakeBorder(m, p, p, p, p, cv2.BORDER_REPLICATE)
    out = cv2.morphologyEx(big, op, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k)))
    return out[p:-p, p:-p]


def cloth_mask(d: Discontinuity, hm: HeightMap, contrast: float = 0.06, thickness: float = 0.0006,
               texture_correlation: float = 0.6, texture_floor: float = 0.01, min_solidity: float = 0.85,
               thin: float = THIN_CLOTH) -> np.ndarray:
    """Where the cloth is: it differs from the bare table under both lights alike, or it stands up.

    On the bare table both normalised images are 1 plus noise, and the two exposures' noise is independent;
    a cloth multiplies both by its albedo ratio. Evidence per cell, any of:

    - *albedo*: both normalised images (lightly smoothed) differ from 1 by more than ``contrast`` in the same
      direction. (Either one alone was the old rule: the noisy, dimly lit far side of the table and the
      table in a cast shadow, dark under one light only, both passed it.)
    - *texture*: the local detail of the two images is correlated (a printed, woven or striped albedo shows
      in both; noise does not): correlation above ``texture_correlation`` with a relative amplitude above
      ``texture_floor``. This finds a cloth whose mean albedo matches the table's.
    - *height*: the smoothed surface stands more than ``thickness`` above the table.

    The largest closed-and-opened region of evidence, holes filled, is the cloth if it is solid (area /
    convex hull area >= ``min_solidity``, a cloth lying flat is). If it is not, the *thin* height evidence is
    added and the region tried again: a cloth 0.3-0.5 mm thick of the table's albedo stands ``thickness`` up
    only on its bumps, and its print joined to them is no solid region (alt_render askew scene 407: the
    mask was the bumps, 46% of the cloth); the cells standing ``thin`` above the table on the map blurred by
    :data:`THIN_SIGMA`, connected to a raised cell, are the rest of it. If that is not solid either (the noisy, dim far side of
    the table passing the albedo test and joining the cloth), the height evidence alone is tried, which no
    light affects, if its region holds at least 60% of the albedo evidence. Otherwise — a cloth seen in none of these ways — the whole valid area is returned: no
    boundary to exclude is better than a wrong one.
    """
    n1 = cv2.GaussianBlur(d.norm1, (0, 0), 1.0)
    n2 = cv2.GaussianBlur(d.norm2, (0, 0), 1.0)
    albedo = (np.minimum(np.abs(n1 - 1.0), np.abs(n2 - 1.0)) > contrast) & ((n1 - 1.0) * (n2 - 1.0) > 0)
    # a strong step of albedo (the cloth's edge) has correlated detail for several cells either side of it
    near_step = _morph(albedo.astype(np.uint8), cv2.MORPH_GRADIENT, 15) > 0
    texture = _shared_detail(d, 1.5, texture_correlation, texture_floor) & ~near_step
    # the fused surface is smooth across the cloth's edge (4 mm voxels, then this blur): a few cells onto the table
    raised = _morph((cv2.GaussianBlur(hm.height, (0, 0), 3.0) > thickness).astype(np.uint8), cv2.MORPH_ERODE,
                    0.006 / hm.cell) > 0
    region = _solid_region((albedo | texture | raised) & d.valid, hm.cell, min_solidity)
    if region is not None:
        return region
    # a thin cloth (0.3-0.5 mm) matching the table stands above ``thickness`` only on its bumps, and its print
    # joined to them is no solid region: what stands ``thin`` above the table on the map blurred more,
    # connected to those cells, is the rest of it. (In the first test too, it brought the noise of the table
    # beside a 1 mm cloth into the mask: outline IoU down to 0.80 on alt_render mixed scenes.)
    raised = raised | _thin_raised(hm, raised, thin)
    region = _solid_region((albedo | texture | raised) & d.valid, hm.cell, min_solidity)
    if region is not None:
        return region
    region = _solid_region(raised & d.valid, hm.cell, min_solidity)
    # the height alone must hold most of the albedo evidence: a cloth too thin to stand up leaves only its
    # bumps raised, and a bump is not the cloth
    if region is not None and albedo.any() and (albedo & region).sum() >= 0.6 * albedo.sum():
        return region
    return d.valid.copy()


def _thin_raised(hm: HeightMap, raised: np.ndarray, thin: float) -> np.ndarray:
    """The cells standing ``thin`` above the table on the height map blurred by :data:`THIN_SIGMA` that are
    connected to a ``raised`` cell, shrunk by the blur's spread onto the table beyond the cloth's edge."""
    if not raised.any():
        return raised
    low = (cv2.GaussianBlur(hm.height, (0, 0), THIN_SIGMA / hm.cell) > thin).astype(np.uint8)
    n, lab = cv2.connectedComponents(low, connectivity=8)
    keep = np.unique(lab[raised & (low > 0)])
    grown = np.isin(lab, keep[keep > 0]).astype(np.uint8)
    return _morph(grown, cv2.MORPH_ERODE, THIN_ERODE / hm.cell) > 0


def _solid_region(evidence: np.ndarray, cell: float, min_solidity: float) -> np.ndarray | None:
    """The largest closed-and-opened region of ``evidence``, holes filled, if it is solid enough; else None."""
    m = _morph(evidence.astype(np.uint8), cv2.MORPH_CLOSE, 0.01 / cell)
    m = _morph(m, cv2.MORPH_OPEN, 0.01 / cell)
    # bridge the notches a print leaves where its patches match the table (a check's light squares)
    m = _morph(m, cv2.MORPH_CLOSE, 0.03 / cell)
    n, lab, stats, _ = cv2.connectedComponentsWithStats(m, connectivity=8)
    if n <= 1:
        return None
    big = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    if stats[big, cv2.CC_STAT_AREA] < 0.05 * m.size:
        return None
    m = (lab == big).astype(np.uint8)
    # fill holes: everything not reachable from the border through non-cloth
    inv = 1 - m
    n2, lab2 = cv2.connectedComponents(inv, connectivity=4)
    border = set(np.unique(np.concatenate([lab2[0], lab2[-1], lab2[:, 0], lab2[:, -1]]))) - {0} if n2 > 1 else set()
    filled = (m > 0) | ((inv > 0) & ~np.isin(lab2, list(border)))
    contours, _ = cv2.findContours(filled.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    hull = cv2.contourArea(cv2.convexHull(np.concatenate(contours))) if contours else 0.0
    if hull <= 0 or filled.sum() / hull < min_solidity:
        return None
    return filled
