"""What the wrinkle classifier sees of a cell: SIFT descriptors of chosen images, plus shading and relief scalars.

On the rectified table grid of :mod:`perception.discontinuity`, a Lambertian cloth gives ``I'_k = a * s_k``
(albedo ratio a, shading s_k of lamp k). The images a descriptor can be taken from (``SIFT_IMAGES``):

- ``combined``: log of the paper's ``sqrt(I'_1^2 + I'_2^2)``: shading *and* albedo (stripes, print);
- ``ratio``: ``log I'_1 - log I'_2``: the albedo cancels exactly; so does the shading of a fold whose flanks
  tilt equally towards both lamps (a fold along one diagonal between the two lamps' sides);
- ``light1``, ``light2``: ``log I'_k`` of each lamp alone (each keeps the albedo);
- ``relief``: the fused height map minus its 5 mm blur (no albedo, no lamp, any direction; the depth
  noise of a few tenths of a millimetre is the limit).

A *source* (:data:`SOURCES`) names one image or several joined by ``+``; ``both`` is ``combined+ratio`` and
``lights`` is ``light1+light2``. Each image's descriptor is the upright dense SIFT of :mod:`perception.dsift`
(``sift_size`` cells).

The scalars (:data:`N_SCALARS`) keep what SIFT normalises away: ridge strength at three scales and gradient
of each log-normalised image and of their log ratio (12), the local contrast of the combined image and of
the ratio (2), and the relief: its value, its ridge strength at two scales (3, in mm). The candidate
criterion (:func:`candidate_strength`) is read from the first 12.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from .discontinuity import Discontinuity
from .dsift import DenseSift
from .fusion import HeightMap

SIFT_IMAGES = ("combined", "ratio", "light1", "light2", "relief")
ALIASES = {"both": "combined+ratio", "lights": "light1+light2"}
SOURCES = ("combined", "ratio", "both", "lights", "ratio+relief", "combined+relief", "lights+relief")
N_SCALARS = 17
RELIEF_SIGMA = 0.005  # m: the height map's blur that the relief is taken against (bumps go, wrinkles stay)

CANDIDATE_RIDGES = (0, 1, 2, 4, 5, 6)  # Hessian strengths of log I'_1 and log I'_2 at three scales
CANDIDATE_EDGES = (3, 7, 11)  # gradients of log I'_1, log I'_2 and of their log ratio
EDGE_WEIGHT = 2.0


def source_images(source: str) -> tuple[str, ...]:
    """The images of a source (``"both"``, ``"ratio+relief"``, ...); ValueError for an unknown name."""
    names = tuple(n for part in source.split("+") for n in ALIASES.get(part, part).split("+")) if source else ()
    bad = [n for n in names if n not in SIFT_IMAGES]
    if bad or len(set(names)) != len(names):
        raise ValueError(f"unknown SIFT source {source!r} (images: {', '.join(SIFT_IMAGES)}, joined by '+'; "
                         f"or {', '.join(ALIASES)})")
    return names


def _log_images(d: Discontinuity) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """log I'_1, log I'_2 and log of the combined image, each minus its median on the valid cells."""
    out = []
    for img in (d.norm1, d.norm2, d.combined):
        L = np.log(np.maximum(img, 1e-3))
        med = float(np.median(L[d.valid])) if d.valid.any() else 0.0
        out.append(np.where(d.valid, L - med, 0).astype(np.float32))
    return out[0], out[1], out[2]


def _hessian_strength(L: np.ndarray, sigma: float) -> np.ndarray:
    """Largest |eigenvalue| of the scale-normalised Hessian of L at ``sigma`` cells (a ridge or valley)."""
    g = cv2.GaussianBlur(L, (0, 0), sigma)
    lxx = cv2.Sobel(g, cv2.CV_32F, 2, 0, ksize=3)
    lyy = cv2.Sobel(g, cv2.CV_32F, 0, 2, ksize=3)
    lxy = cv2.Sobel(g, cv2.CV_32F, 1, 1, ksize=3)
    rad = np.sqrt(0.25 * (lxx - lyy) ** 2 + lxy * lxy)
    return (sigma * sigma) * (np.abs(0.5 * (lxx + lyy)) + rad)


def _gradient(L: np.ndarray, sigma: float) -> np.ndarray:
    g = cv2.GaussianBlur(L, (0, 0), sigma)
    return sigma * np.hypot(cv2.Sobel(g, cv2.CV_32F, 1, 0, ksize=3), cv2.Sobel(g, cv2.CV_32F, 0, 1, ksize=3)) / 8


def candidate_strength(scalars: np.ndarray) -> np.ndarray:
    """The candidate criterion from the scalar features (first axis = feature; maps or sample columns).

    A ridge or valley at any scale in either normalised image, or a shading edge: the apex of a sharp
    (triangular) fold is a step between a lit and an unlit flank, which a Hessian does not see at its centre.
    """
    return np.maximum(np.max(scalars[list(CANDIDATE_RIDGES)], axis=0),
                      EDGE_WEIGHT * np.max(scalars[list(CANDIDATE_EDGES)], axis=0))


@dataclass
class FeatureMaps:
    """Dense per-cell maps the features are cut from; ``ridge`` is the candidate criterion."""

    images: dict  # name -> uint8 image (SIFT_IMAGES)
    scalars: np.ndarray  # (N_SCALARS, H, W) float32
    ridge: np.ndarray
    _dense: dict = field(default_factory=dict, repr=False)

    def dense_sift(self, image: str, size: float) -> DenseSift:
        """The dense SIFT of one image at keypoint ``size``, computed on first use."""
        if (image, size) not in self._dense:
            self._dense[(image, size)] = DenseSift(self.images[image], size)
        return self._dense[(image, size)]


def relief(hm: HeightMap | None, shape) -> np.ndarray:
    """The height map minus its ``RELIEF_SIGMA`` blur (m); zeros without a height map."""
    if hm is None:
        return np.zeros(shape, np.float32)
    h = hm.height.astype(np.float32)
    return h - cv2.GaussianBlur(h, (0, 0), RELIEF_SIGMA / hm.cell)


def feature_maps(d: Discontinuity, hm: HeightMap | None = None) -> FeatureMaps:
    L1, L2, LC = _log_images(d)
    LR = L1 - L2
    maps = []
    for L in (L1, L2, LR):
        maps += [_hessian_strength(L, 1.0), _hessian_strength(L, 2.0), _hessian_strength(L, 3.5), _gradient(L, 1.0)]
    ridge = candidate_strength(np.stack(maps))
    maps.append(np.abs(LC - cv2.GaussianBlur(LC, (0, 0), 3.0)))
    maps.append(np.sqrt(np.maximum(cv2.GaussianBlur(LR * LR, (0, 0), 3.0) - cv2.GaussianBlur(LR, (0, 0), 3.0) ** 2, 0)))
    R = relief(hm, d.valid.shape)
    Rmm = R * 1000.0
    maps += [Rmm, _hessian_strength(Rmm, 1.5), _hessian_strength(Rmm, 3.0)]
    images = {"combined": np.clip(128 + 400 * LC, 0, 255).astype(np.uint8),
              "ratio": np.clip(128 + 200 * LR, 0, 255).astype(np.uint8),
              "light1": np.clip(128 + 300 * L1, 0, 255).astype(np.uint8),
              "light2": np.clip(128 + 300 * L2, 0, 255).astype(np.uint8),
              "relief": np.clip(128 + 40 * Rmm, 0, 255).astype(np.uint8)}  # 40 levels a millimetre
    return FeatureMaps(images, np.stack(maps).astype(np.float32), ridge.astype(np.float32))


def features_at(fm: FeatureMaps, rows: np.ndarray, cols: np.ndarray, source: str, sift_size: float) -> np.ndarray:
    """Feature rows at the cells: the SIFT descriptor of each image of ``source``, then the scalars."""
    parts = [fm.dense_sift(name, sift_size).at(rows, cols) for name in source_images(source)]
    parts.append(fm.scalars[:, rows, cols].T)
    return np.concatenate(parts, axis=1).astype(np.float32)


def n_features(source: str) -> int:
    return 128 * len(source_images(source)) + N_SCALARS


def scalars_of(X: np.ndarray) -> np.ndarray:
    """The scalar block of feature rows (the last ``N_SCALARS`` columns), one row per feature."""
    return X[:, -N_SCALARS:].T
