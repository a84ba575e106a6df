"""The per-pixel wrinkle classifier: a SIFT descriptor per cell plus shading features, an SVM, a sigmoid.

Paper: ``S(I_uv) = sigmoid(sum_j a_j y_j k(x_j, x) + b)`` with a SIFT descriptor per pixel. Here, on the
rectified table grid of :mod:`perception.discontinuity`:

- features of a cell: the upright SIFT descriptor (OpenCV, fixed size ``sift_size`` cells) of the log of the
  combined image (``sift_source``: or of the albedo-free log ratio, or both), L2-normalised as SIFT is,
  plus ``N_SHADING`` scalar shading features (ridge strength at three scales and gradient of each
  log-normalised image and of their log ratio, local contrast). SIFT alone normalises the contrast away;
  the scalars keep it, and the ratio's are blind to printed albedo. Measured on 20 + 20 + 10 scenes
  (simulator / alt_render / simulator striped), on a first, smaller training set: SIFT of the combined
  image 0.98 / 0.89 / 0.94 F1, of the ratio 0.93 / 0.82 / 0.97, both 0.93 / 0.76 / 0.97. Trained on the
  widened conditions (49 scenes of both renderers), SIFT of both gains most where the combined image's
  descriptor sees stripes and checks instead of the wrinkles (alt_render subtle 0.58 -> 0.83, askew 0.75 ->
  1.00), and the mission clears 20 of 20 random layouts against 17: the shipped model reads both
  (docs/perception.md, "Training the classifier"). ``extra_sift``: more dense SIFT descriptors, (source, size)
  pairs read after the main one(s); the shipped model reads the log ratio's at size 6 too (0.9 cm histogram
  cells against 1.8 cm: the narrow ridge of a 1-1.5 mm wrinkle, not the stripes or print around it; alt_render
  subtle 0.68 -> 0.88, docs/perception.md "A finer descriptor of the ratio"). A model may also read
  ``N_HEIGHT`` features of the fused surface (``use_height``, :func:`height_ridges`: ridge strength of the
  height at three scales, local relief), blind to albedo and to the lights; they come between the SIFT
  descriptor and the shading scalars. Saved in the model file; off in models written before it.
- the kernel: an RBF kernel approximated by a Nystroem map (``n_components`` landmarks) followed by a linear
  SVM, so a decision costs one small matrix product instead of a sum over thousands of support vectors.
- the sigmoid: Platt's ``1 / (1 + exp(A f + B))`` fitted on held-out decision values, so ``S`` is a
  calibrated probability (the paper's bare sigmoid of the decision value is the case A = -1, B = 0).
- speed: only *candidate* cells are classified (:func:`candidate_strength` above ``candidate_threshold``,
  set at training time to keep 99% of the labelled wrinkle cells: about 15-30% of the cloth) and, with
  ``stride`` > 1, only every stride-th of them in each direction, the score spread to the skipped cells by a
  max filter. Measured on 10 + 10 scenes: stride 1 F1 1.00 / 0.97 at 1.1-1.8 s of classifier, stride 2
  0.97 / 0.99 at 0.25-0.33 s, stride 3 1.00 / 0.96 at 0.23-0.26 s; ``bench/perception.py`` compares the
  whole pipeline with the literal one (dense SIFT at every cell + exact RBF SVM).

The model is an ``.npz`` of plain arrays (no pickle: safe to load from anywhere, independent of the
scikit-learn version it was trained with).
"""

from __future__ import annotations

import json
from concurrent.futures import ThreadPoolExecutor
from functools import reduce

from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from .discontinuity import Discontinuity
from . import fusion
from .dsift import DenseSift
from .errors import ModelError
from .fusion import HeightMap

N_SHADING = 14
HEIGHT_SCALES = (1.5, 2.5, 4.0)  # cells
N_HEIGHT = len(HEIGHT_SCALES) + 1
DEFAULT_MODEL = Path(__file__).with_name("models") / "wrinkle_svm.npz"
FORMAT = "ironing-wrinkle-svm/1"

_SIFT = None


def _sift():
    global _SIFT
    if _SIFT is None:
        _SIFT = cv2.SIFT_create()
    return _SIFT


def _log_images(d: Discontinuity) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """log I'_1, log I'_2 and log of the combined image, each minus its median on the valid cells."""
    out = []
    for img in (d.norm1, d.norm2, d.combined):
        L = np.log(np.maximum(img, 1e-3))
        med = float(np.median(L[d.valid])) if d.valid.any() else 0.0
        out.append(np.where(d.valid, L - med, 0).astype(np.float32))
    return out[0], out[1], out[2]


def _hessian_strength(L: np.ndarray, sigma: float, g: np.ndarray | None = None) -> np.ndarray:
    """Largest |eigenvalue| of the scale-normalised Hessian of L at ``sigma`` cells (a ridge or valley);
    ``g``: L already blurred at ``sigma``."""
    g = cv2.GaussianBlur(L, (0, 0), sigma) if g is None else g
    lxx = cv2.Sobel(g, cv2.CV_32F, 2, 0, ksize=3)
    lyy = cv2.Sobel(g, cv2.CV_32F, 0, 2, ksize=3)
    lxy = cv2.Sobel(g, cv2.CV_32F, 1, 1, ksize=3)
    rad = np.sqrt(0.25 * (lxx - lyy) ** 2 + lxy * lxy)
    return (sigma * sigma) * (np.abs(0.5 * (lxx + lyy)) + rad)


def _gradient(L: np.ndarray, sigma: float, g: np.ndarray | None = None) -> np.ndarray:
    g = cv2.GaussianBlur(L, (0, 0), sigma) if g is None else g
    return sigma * np.hypot(cv2.Sobel(g, cv2.CV_32F, 1, 0, ksize=3), cv2.Sobel(g, cv2.CV_32F, 0, 1, ksize=3)) / 8


CANDIDATE_RIDGES = (0, 1, 2, 4, 5, 6)  # Hessian strengths of log I'_1 and log I'_2 at three scales
CANDIDATE_EDGES = (3, 7, 11)  # gradients of log I'_1, log I'_2 and of their log ratio
EDGE_WEIGHT = 2.0


def candidate_strength(shading: np.ndarray) -> np.ndarray:
    """The candidate criterion from the shading features (first axis = feature; maps or sample columns).

    A ridge or valley at any scale in either normalised image, or a shading edge: the apex of a sharp
    (triangular) fold is a step between a lit and an unlit flank, which a Hessian does not see at its centre.
    """
    return np.maximum(reduce(np.maximum, (shading[i] for i in CANDIDATE_RIDGES)),
                      EDGE_WEIGHT * reduce(np.maximum, (shading[i] for i in CANDIDATE_EDGES)))


def height_ridges(hm: HeightMap) -> np.ndarray:
    """(N_HEIGHT, H, W) features of the fused surface (mm), blind to albedo and to the lights' directions.

    At each scale of :data:`HEIGHT_SCALES`, ``-sigma^2`` x the most negative eigenvalue of the height's
    Hessian: positive along a ridge that stands up (a wrinkle), about 0 on flat cloth and on a printed
    line; then the height above its 1.2 cm blur (local relief).
    """
    H = np.where(hm.valid, hm.height, 0).astype(np.float32) * 1000
    maps = []
    for sigma in HEIGHT_SCALES:
        g = cv2.GaussianBlur(H, (0, 0), sigma)
        lxx = cv2.Sobel(g, cv2.CV_32F, 2, 0, ksize=3)
        lyy = cv2.Sobel(g, cv2.CV_32F, 0, 2, ksize=3)
        lxy = cv2.Sobel(g, cv2.CV_32F, 1, 1, ksize=3)
        rad = np.sqrt(0.25 * (lxx - lyy) ** 2 + lxy * lxy)
        maps.append(-(sigma * sigma) * (0.5 * (lxx + lyy) - rad))
    maps.append(H - cv2.GaussianBlur(H, (0, 0), 0.012 / hm.cell))
    return np.stack(maps).astype(np.float32)


@dataclass
class FeatureMaps:
    """Dense per-cell maps the features are cut from; ``ridge`` is the candidate criterion."""

    sift_image: np.ndarray  # uint8, log of the combined image (the paper's)
    shading: np.ndarray  # (N_SHADING, H, W) float32
    ridge: np.ndarray
    sift_ratio_image: np.ndarray | None = None  # uint8, log I'_1 - log I'_2 (albedo-free)
    height: np.ndarray | None = None  # (N_HEIGHT, H, W) float32, :func:`height_ridges` (None without a height map)
    _dense: dict = field(default_factory=dict, repr=False)

    def dense_sift(self, source: str, size: float) -> DenseSift:
        """The dense SIFT of ``source`` ("combined" or "ratio") at keypoint ``size``, computed once."""
        key = (source, size)
        if key not in self._dense:
            self._dense[key] = DenseSift(self.sift_image if source == "combined" else self.sift_ratio_image, size)
        return self._dense[key]


def feature_maps(d: Discontinuity, hm: HeightMap | None = None, dense: tuple = ((), 12.0),
                 extra: tuple = ()) -> FeatureMaps:
    """The maps of the light images (and, with ``hm``, of the fused surface: :func:`height_ridges`).

    ``dense`` = (sources, size): the dense SIFT of these images ("combined", "ratio") is computed too, on
    other threads while this one computes the shading maps (``fusion.THREADS``; OpenCV and numpy release the
    GIL), and kept for :meth:`FeatureMaps.dense_sift`; ``extra``: more (source, size) pairs computed alike.
    """
    L1, L2, LC = _log_images(d)
    LR = L1 - L2
    sift_image = np.clip(128 + 400 * LC, 0, 255).astype(np.uint8)
    sift_ratio = np.clip(128 + 200 * LR, 0, 255).astype(np.uint8)
    sources, size = dense
    pairs = list(dict.fromkeys([(src, float(size)) for src in sources] + [(src, float(sz)) for src, sz in extra]))
    images = {"combined": sift_image, "ratio": sift_ratio}
    pool = ThreadPoolExecutor(min(fusion.THREADS, len(pairs))) if fusion.THREADS > 1 and pairs else None
    try:
        jobs = {(src, sz): pool.submit(DenseSift, images[src], sz) for src, sz in pairs} if pool else {}
        maps = []
        for L in (L1, L2, LR):
            g1 = cv2.GaussianBlur(L, (0, 0), 1.0)  # the Hessian's and the gradient's at one cell
            maps += [_hessian_strength(L, 1.0, g1), _hessian_strength(L, 2.0), _hessian_strength(L, 3.5),
                     _gradient(L, 1.0, g1)]
        ridge = candidate_strength(maps[:12])
        local = cv2.GaussianBlur(LC, (0, 0), 3.0)
        maps.append(np.abs(LC - local))
        maps.append(np.sqrt(np.maximum(cv2.GaussianBlur(LR * LR, (0, 0), 3.0) - cv2.GaussianBlur(LR, (0, 0), 3.0) ** 2, 0)))
        shading = np.stack(maps).astype(np.float32, copy=False)
        dense_sift = {k: job.result() for k, job in jobs.items()}
    finally:
        if pool:
            pool.shutdown()
    for src, sz in pairs:
        if (src, sz) not in dense_sift:
            dense_sift[(src, sz)] = DenseSift(images[src], sz)
    return FeatureMaps(sift_image, shading, ridge.astype(np.float32, copy=False), sift_ratio,
                       height_ridges(hm) if hm is not None else None, dense_sift)


def sift_at(img: np.ndarray, rows: np.ndarray, cols: np.ndarray, size: float, octave: int = 0) -> np.ndarray:
    """Upright SIFT descriptors (N, 128), L2-normalised, at the given cells.

    ``octave`` is the pyramid octave OpenCV reads the descriptor from (0 = full resolution). OpenCV takes a
    hand-made keypoint's octave as given; left at 0, a size-12 descriptor is computed from a 64-pixel-wide
    full-resolution window, 9x slower than from octave 1 or 2 where its scale belongs.
    """
    if len(rows) == 0:
        return np.zeros((0, 128), np.float32)
    kps = [cv2.KeyPoint(float(c), float(r), size, 0.0, 0.0, octave) for r, c in zip(rows.tolist(), cols.tolist())]
    kps2, desc = _sift().compute(img, kps)
    if desc is None or len(kps2) != len(kps):
        # OpenCV drops keypoints too close to the border: pad the image so none is dropped
        pad = int(size * 2) + 2
        big = cv2.copyMakeBorder(img, pad, pad, pad, pad, cv2.BORDER_REFLECT)
        kps = [cv2.KeyPoint(float(c + pad), float(r + pad), size, 0.0, 0.0, octave)
               for r, c in zip(rows.tolist(), cols.tolist())]
        kps2, desc = _sift().compute(big, kps)
        if desc is None or len(kps2) != len(kps):
            raise RuntimeError("SIFT dropped keypoints")
    desc = desc.astype(np.float32)
    desc /= np.maximum(np.linalg.norm(desc, axis=1, keepdims=True), 1e-6)
    return desc


SIFT_SOURCES = ("combined", "ratio", "both")


def features_at(fm: FeatureMaps, rows: np.ndarray, cols: np.ndarray, sift_size: float,
                use_sift: bool = True, use_shading: bool = True, sift_octave: int = 0,
                sift_source: str = "combined", use_height: bool = False,
                extra_sift: tuple = ()) -> np.ndarray:
    """Feature rows at the cells: SIFT of ``sift_source`` ("combined", "ratio" or "both"), then the extra
    dense SIFT descriptors ``extra_sift`` (``(source, size)`` pairs: "combined" or "ratio" at another keypoint
    size), the surface's :func:`height_ridges` (``use_height``), then the shading scalars (last: the candidate
    criterion is read back from them)."""
    parts = []
    for source in (("combined", "ratio") if sift_source == "both" else (sift_source,)) if use_sift else ():
        if sift_octave == 0:
            parts.append(fm.dense_sift(source, sift_size).at(rows, cols))
        else:  # a model read from a coarser octave: OpenCV's own descriptor
            img = fm.sift_image if source == "combined" else fm.sift_ratio_image
            parts.append(sift_at(img, rows, cols, sift_size, sift_octave))
    for source, size in extra_sift:
        parts.append(fm.dense_sift(source, float(size)).at(rows, cols))
    if use_height:
        parts.append(_need_height(fm)[:, rows, cols].T)
    if use_shading:
        parts.append(fm.shading[:, rows, cols].T)
    return np.concatenate(parts, axis=1).astype(np.float32, copy=False)


def _need_height(fm: FeatureMaps) -> np.ndarray:
    if fm.height is None:
        raise ValueError("the model reads the height map's features: feature_maps() needs the height map")
    return fm.height


@dataclass
class PixelClassifier:
    """A trained model: standardisation, Nystroem map, linear SVM, Platt sigmoid and speed settings."""

    mean: np.ndarray
    scale: np.ndarray
    landmarks: np.ndarray  # (m, F) standardised feature vectors
    normalization: np.ndarray  # (m, m) Nystroem K^-1/2
    gamma: float
    coef: np.ndarray  # (m,)
    intercept: float
    platt_a: float
    platt_b: float
    candidate_threshold: float
    sift_size: float = 12.0
    use_sift: bool = True
    use_shading: bool = True
    stride: int = 1
    sift_octave: int = 0
    sift_source: str = "combined"
    use_height: bool = False
    info: dict = field(default_factory=dict)
    extra_sift: tuple = ()  # ((source, size), ...): dense SIFT descriptors read after the main one

    # -------------------------------------------------------------------------- inference
    def decision(self, X: np.ndarray) -> np.ndarray:
        """The SVM decision value of feature rows X (N, F).

        ``(K @ normalization.T) @ coef`` is ``K @ (normalization.T @ coef)``: the Nystroem map and the linear
        SVM fold into one weight per landmark, computed once (in float64), which saves an (N, m) x (m, m)
        product per call (the decision was 0.59 of the classifier's 1.0 s on a loaded core). S differs from
        the unfolded product by float32 rounding only (below 4e-5; the same segments on the scenes measured,
        docs/perception.md).
        """
        Z = np.subtract(X, self.mean, dtype=np.result_type(X, self.mean))
        Z /= self.scale
        # |z|^2 - 2 z.l + |l|^2, then exp(-gamma max(d2, 0)), in one (N, m) array written in place (the same
        # operations, in the same order, as the expression with temporaries; 2 L is exact)
        two_l, l2 = self._landmark_terms()
        G = Z @ two_l
        np.subtract((Z * Z).sum(1)[:, None], G, out=G)
        G += l2
        np.maximum(G, 0, out=G)
        G *= -self.gamma
        np.exp(G, out=G)
        return G @ self._landmark_weights() + self.intercept

    def _landmark_terms(self) -> tuple[np.ndarray, np.ndarray]:
        """``(2 * landmarks).T`` and ``(landmarks ** 2).sum(1)[None, :]``, cached with the landmarks."""
        cached = getattr(self, "_terms", None)
        if cached is None or cached[0] is not self.landmarks:
            L = self.landmarks
            cached = self._terms = (L, (2 * L).T, (L ** 2).sum(1)[None, :])  # the layout of L.T
        return cached[1], cached[2]

    def _landmark_weights(self) -> np.ndarray:
        """``normalization.T @ coef`` (m,), float32, cached with the very arrays it was computed from."""
        cached = getattr(self, "_folded", None)
        if cached is None or cached[0] is not self.normalization or cached[1] is not self.coef:
            w = self.normalization.T.astype(np.float64) @ self.coef.astype(np.float64)
            cached = self._folded = (self.normalization, self.coef, w.astype(np.float32))
        return cached[2]

    def probability(self, X: np.ndarray) -> np.ndarray:
        """S = Platt sigmoid of the decision value, in (0, 1)."""
        f = self.decision(X)
        return 1.0 / (1.0 + np.exp(np.clip(self.platt_a * f + self.platt_b, -50, 50)))

    def candidates(self, fm: FeatureMaps, mask: np.ndarray, stride: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        s = self.stride if stride is None else stride
        c = (fm.ridge >= self.candidate_threshold) & mask
        if s > 1:
            lattice = np.zeros_like(c)
            lattice[::s, ::s] = True
            c &= lattice
        return np.nonzero(c)

    def score_map(self, d: Discontinuity, mask: np.ndarray | None = None, stride: int | None = None,
                  fm: FeatureMaps | None = None, hm: HeightMap | None = None) -> np.ndarray:
        """S for every cell (0 where not a candidate or outside ``mask``); a model with ``use_height`` needs
        ``hm`` (or ``fm`` made with it)."""
        sources = (("combined", "ratio") if self.sift_source == "both" else (self.sift_source,)) \
            if self.use_sift and self.sift_octave == 0 else ()
        fm = fm or feature_maps(d, hm if self.use_height else None, (sources, self.sift_size), self.extra_sift)
        if self.use_height:
            _need_height(fm)
        mask = d.valid if mask is None else (mask & d.valid)
        rows, cols = self.candidates(fm, mask, stride)
        S = np.zeros(d.valid.shape, np.float32)
        if len(rows):
            S[rows, cols] = self.probability(features_at(fm, rows, cols, self.sift_size, self.use_sift,
                                                         self.use_shading, self.sift_octave, self.sift_source,
                                                         self.use_height, self.extra_sift))
        s = self.stride if stride is None else stride
        if s > 1:
            S = cv2.dilate(S, np.ones((s, s), np.uint8)) * mask
        return S

    # -------------------------------------------------------------------------- files
    def save(self, path: str | Path) -> None:
        """Write the model to ``path`` exactly (numpy would append ``.npz`` to a name without it)."""
        with open(path, "wb") as f:
            self._write(f)

    def _write(self, f) -> None:
        np.savez_compressed(f, format=np.array(FORMAT), mean=self.mean, scale=self.scale,
                            landmarks=self.landmarks, normalization=self.normalization,
                            coef=self.coef, scalars=np.array([self.gamma, self.intercept, self.platt_a, self.platt_b,
                                                              self.candidate_threshold, self.sift_size,
                                                              float(self.use_sift), float(self.use_shading),
                                                              float(self.stride), float(self.sift_octave),
                                                              float(SIFT_SOURCES.index(self.sift_source)),
                                                              float(self.use_height)]),
                            info=np.array(json.dumps(jsonable_info(self.info))),
                            **({"extra_sift": np.array([[SIFT_SOURCES.index(src), float(sz)]
                                                        for src, sz in self.extra_sift], np.float64)}
                               if self.extra_sift else {}))

    @classmethod
    def load(cls, path: str | Path | None = None) -> "PixelClassifier":
        """Read a model file (default: the shipped one); raises ModelError naming the file."""
        p = Path(path) if path else DEFAULT_MODEL
        try:
            z = np.load(p, allow_pickle=False)
            if str(z["format"]) != FORMAT:
                raise ModelError(p, f"not a wrinkle classifier model (format {z['format']!s})")
            sc = z["scalars"]
            return cls(z["mean"], z["scale"], z["landmarks"], z["normalization"], float(sc[0]), z["coef"],
                       float(sc[1]), float(sc[2]), float(sc[3]), float(sc[4]), float(sc[5]), bool(sc[6]),
                       bool(sc[7]), int(sc[8]), int(sc[9]) if len(sc) > 9 else 0,
                       SIFT_SOURCES[int(sc[10])] if len(sc) > 10 else "combined",
                       bool(sc[11]) if len(sc) > 11 else False, {**_saved_info(z), "source": str(p)},
                       tuple((SIFT_SOURCES[int(a)], float(b)) for a, b in z["extra_sift"])
                       if "extra_sift" in z else ())
        except FileNotFoundError:
            raise ModelError(p, "classifier model file missing") from None
        except ModelError:
            raise
        except Exception as e:  # a corrupt or foreign file: numpy raises many kinds
            raise ModelError(p, f"unreadable classifier model ({type(e).__name__}: {e})") from None


def jsonable_info(info: dict) -> dict:
    """The model's ``info`` as JSON data (numbers, strings, lists, mappings; numpy values as their Python ones)."""
    return json.loads(json.dumps(info, default=lambda v: v.tolist() if hasattr(v, "tolist") else str(v)))


def _saved_info(z) -> dict:
    """The ``info`` a model file keeps (JSON; older files kept a repr, which is not read back)."""
    if "info" not in z:
        return {}
    try:
        data = json.loads(str(z["info"]))
    except ValueError:
        return {}
    return data if isinstance(data, dict) else {}


def fit_platt(f: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Platt's sigmoid ``1/(1+exp(A f + B))`` fitted to decision values f and labels y in {0, 1}."""
    from sklearn.linear_model import LogisticRegression

    lr = LogisticRegression(C=1e4, max_iter=1000)
    lr.fit(f.reshape(-1, 1), y)
    return -float(lr.coef_[0, 0]), -float(lr.intercept_[0])


def train_classifier(X: np.ndarray, y: np.ndarray, candidate_threshold: float, sift_size: float = 12.0,
                     use_sift: bool = True, use_shading: bool = True, n_components: int = 300, C: float = 1.0,
                     stride: int = 1, seed: int = 0, sift_octave: int = 0,
                     sift_source: str = "combined", use_height: bool = False,
                     extra_sift: tuple = ()) -> PixelClassifier:
    """Fit scaler, Nystroem RBF map, linear SVM on 80% of (X, y) and Platt's sigmoid on the other 20%."""
    from sklearn.kernel_approximation import Nystroem
    from sklearn.svm import LinearSVC

    rng = np.random.default_rng(seed)
    idx = rng.permutation(len(y))
    cut = int(0.8 * len(y))
    tr, va = idx[:cut], idx[cut:]
    mean = X[tr].mean(0)
    scale = X[tr].std(0) + 1e-6
    Z = (X - mean) / scale
    gamma = 1.0 / Z.shape[1]
    ny = Nystroem(gamma=gamma, n_components=min(n_components, len(tr)), random_state=seed)
    Ftr = ny.fit_transform(Z[tr])
    svm = LinearSVC(C=C, class_weight="balanced", max_iter=5000, random_state=seed)
    svm.fit(Ftr, y[tr])
    model = PixelClassifier(mean.astype(np.float32), scale.astype(np.float32),
                            ny.components_.astype(np.float32), ny.normalization_.astype(np.float32), gamma,
                            svm.coef_[0].astype(np.float32), float(svm.intercept_[0]), -1.0, 0.0,
                            candidate_threshold, sift_size, use_sift, use_shading, stride, sift_octave,
                            sift_source, use_height, extra_sift=tuple((s, float(z)) for s, z in extra_sift))
    a, b = fit_platt(model.decision(X[va]), y[va])
    model.platt_a, model.platt_b = a, b
    return model
