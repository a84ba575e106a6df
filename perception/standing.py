"""Height evidence for wrinkles: how far the fused surface stands above its surroundings, as a score.

The classifier reads shading, and shading can fail where the fused height map does not: a 5.5 mm fold 1 cm
inside the cloth's edge, far from the lamp that lights across it, on dark plaid, scored S 0.1-0.2 while the
fused surface stood 2.3 mm above its surroundings (``ironing sweep --random 100 --seed 1000``, seed 1008).
The depth scan sees every wrinkle standing more than about a millimetre after fusion, whatever the cloth's
albedo, print or lamps; so the wrinkle score is the larger of the two (:func:`height_score`), and the
height map can only add wrinkles where it stands up.

What stands up (:func:`relief`): the fused height, gaps filled from their surroundings and smoothed
over ``smooth`` (the Kinect's per-cell noise), minus its grey opening by a disc of diameter ``reach``: the
height of every structure narrower than ``reach``. A wrinkle (a ridge 4-12 mm wide) reads up to its fused
height; the cloth's edge (a step) reads 0, as the disc fits the cloth's side of it; a bump (a smooth dome
several centimetres across) reads a fraction of its height at its cap, a blob that Q holds off like any
fold on a bump.

Noise: the opening takes a minimum, so flat noisy cloth reads a few tenths of a millimetre. The score starts
above the noise this scan shows (:func:`noise_floor`: median + ``k`` robust sigmas over the cloth), never
below ``floor_min``, and reaches 1 ``span`` above that.
"""

from __future__ import annotations

import cv2
import numpy as np

from .config import AnalysisConfig
from .fusion import HeightMap

NOISE_SIGMAS = AnalysisConfig.standing_sigmas  # the default k: AnalysisConfig.standing_sigmas, one place


def relief(hm: HeightMap, smooth: float = 0.003, reach: float = 0.02) -> np.ndarray:
    """Height (m) of what stands above a disc of diameter ``reach`` rolled under the smoothed surface."""
    valid = hm.valid.astype(np.float32)
    h = np.where(hm.valid, hm.height, 0.0).astype(np.float32)
    sigma = max(smooth / hm.cell, 0.5)
    # normalised convolution: cells without a reading take their neighbours' height, not zero
    num = cv2.GaussianBlur(h, (0, 0), sigma)
    den = cv2.GaussianBlur(valid, (0, 0), sigma)
    hs = np.divide(num, den, out=np.zeros_like(num), where=den > 1e-3)
    k = int(round(reach / hm.cell)) | 1
    disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k))
    return hs - cv2.morphologyEx(hs, cv2.MORPH_OPEN, disc)


def noise_floor(standing: np.ndarray, where: np.ndarray, k: float = NOISE_SIGMAS, floor_min: float = 0.0005) -> float:
    """Standing height (m) that noise on this scan's cloth hardly reaches: median + ``k`` robust sigmas.

    Wrinkles cover a few percent of the cloth, so the median and the median absolute deviation are the flat
    cloth's; ``floor_min`` keeps a scan of a perfectly quiet sensor from scoring its texture."""
    v = standing[where]
    if v.size < 100:
        return floor_min
    med = float(np.median(v))
    sigma = 1.4826 * float(np.median(np.abs(v - med)))
    return max(floor_min, med + k * sigma)


def height_score(hm: HeightMap, where: np.ndarray, span: float = 0.0005, smooth: float = 0.003,
                 reach: float = 0.02, k: float = NOISE_SIGMAS, floor_min: float = 0.0005) -> np.ndarray:
    """A score in [0, 1] per cell: 0 up to the noise floor over ``where``, 1 from ``span`` above it."""
    return relief_score(relief(hm, smooth, reach), where & hm.valid, span, k, floor_min)


def relief_score(standing: np.ndarray, where: np.ndarray, span: float = 0.0005, k: float = NOISE_SIGMAS,
                 floor_min: float = 0.0005) -> np.ndarray:
    """:func:`height_score` of a :func:`relief` map already computed (``where``: the cloth's valid cells), so
    that the relief, which needs only the height map, can be computed before the cloth mask is known."""
    lo = noise_floor(standing, where, k, floor_min)
    return np.clip((standing - lo) / span, 0.0, 1.0).astype(np.float32)


def with_height(S: np.ndarray, H: np.ndarray | None) -> np.ndarray:
    """The wrinkle score read along segments: the larger of the classifier's ``S`` and the height evidence."""
    return S if H is None else np.maximum(S, H)
