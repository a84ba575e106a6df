"""The per-pixel wrinkle classifier: features of a cell (:mod:`perception.features`), an SVM, a sigmoid.

Paper: ``S(I_uv) = sigmoid(sum_j a_j y_j k(x_j, x) + b)`` with a SIFT descriptor per pixel. Here:

- the features: the dense SIFT descriptors of the model's ``sift_source`` images plus the shading and relief
  scalars (:mod:`perception.features`; the source chosen by measurement is in docs/perception.md);
- the kernel: an RBF kernel approximated by a Nystroem map (``n_components`` landmarks) followed by a linear
  SVM, so a decision costs one small matrix product instead of a sum over thousands of support vectors;
- the sigmoid: Platt's ``1 / (1 + exp(A f + B))`` fitted on held-out decision values, so ``S`` is a
  calibrated probability (the paper's bare sigmoid of the decision value is the case A = -1, B = 0);
- speed: only *candidate* cells are classified (:func:`perception.features.candidate_strength` above
  ``candidate_threshold``, set at training time to keep 99% of the labelled wrinkle cells) and, with a
  stride > 1, only every stride-th of them in each direction, the score spread to the skipped cells by a
  max filter. The descriptors of all cells come from a few filters over the whole image (dense SIFT), so a
  candidate costs its row of the kernel matrix.

The model is an ``.npz`` of plain arrays and one JSON string of settings (no pickle: safe to load from
anywhere, independent of the scikit-learn version it was trained with). Format ``ironing-wrinkle-svm/2``;
a model of the earlier format (other features) is refused with a message to retrain it.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from .discontinuity import Discontinuity
from .errors import ModelError
from .features import FeatureMaps, feature_maps, features_at, n_features, source_images
from .fusion import HeightMap

DEFAULT_MODEL = Path(__file__).with_name("models") / "wrinkle_svm.npz"
FORMAT = "ironing-wrinkle-svm/2"

_SIFT = None


def sift_at(img: np.ndarray, rows: np.ndarray, cols: np.ndarray, size: float) -> np.ndarray:
    """OpenCV's upright SIFT descriptors (N, 128), L2-normalised, one keypoint at a time (the literal pipeline
    of ``bench/perception.py``, and the reference for :mod:`perception.dsift`)."""
    global _SIFT
    if _SIFT is None:
        _SIFT = cv2.SIFT_create()
    if len(rows) == 0:
        return np.zeros((0, 128), np.float32)
    kps = [cv2.KeyPoint(float(c), float(r), size, 0.0, 0.0, 0) for r, c in zip(rows.tolist(), cols.tolist())]
    kps2, desc = _SIFT.compute(img, kps)
    if desc is None or len(kps2) != len(kps):
        # OpenCV drops keypoints too close to the border: pad the image so none is dropped
        pad = int(size * 2) + 2
        big = cv2.copyMakeBorder(img, pad, pad, pad, pad, cv2.BORDER_REFLECT)
        kps = [cv2.KeyPoint(float(c + pad), float(r + pad), size, 0.0, 0.0, 0)
               for r, c in zip(rows.tolist(), cols.tolist())]
        kps2, desc = _SIFT.compute(big, kps)
        if desc is None or len(kps2) != len(kps):
            raise RuntimeError("SIFT dropped keypoints")
    desc = desc.astype(np.float32)
    desc /= np.maximum(np.linalg.norm(desc, axis=1, keepdims=True), 1e-6)
    return desc


@dataclass
class PixelClassifier:
    """A trained model: standardisation, Nystroem map, linear SVM, Platt sigmoid and its feature settings."""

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
    sift_source: str = "combined"
    sift_size: float = 12.0
    info: dict = field(default_factory=dict)

    # -------------------------------------------------------------------------- inference
    def decision(self, X: np.ndarray) -> np.ndarray:
        """The SVM decision value of feature rows X (N, F)."""
        Z = (X - self.mean) / self.scale
        d2 = (Z * Z).sum(1)[:, None] - 2 * Z @ self.landmarks.T + (self.landmarks ** 2).sum(1)[None, :]
        K = np.exp(-self.gamma * np.maximum(d2, 0))
        return (K @ self.normalization.T) @ self.coef + self.intercept

    def probability(self, X: np.ndarray) -> np.ndarray:
        """S = Platt sigmoid of the decision value, in (0, 1)."""
        f = self.decision(X)
        return 1.0 / (1.0 + np.exp(np.clip(self.platt_a * f + self.platt_b, -50, 50)))

    def candidates(self, fm: FeatureMaps, mask: np.ndarray, stride: int = 1) -> tuple[np.ndarray, np.ndarray]:
        c = (fm.ridge >= self.candidate_threshold) & mask
        if stride > 1:
            lattice = np.zeros_like(c)
            lattice[::stride, ::stride] = True
            c &= lattice
        return np.nonzero(c)

    def score_map(self, d: Discontinuity, mask: np.ndarray | None = None, stride: int = 1,
                  fm: FeatureMaps | None = None, hm: HeightMap | None = None) -> np.ndarray:
        """S for every cell (0 where not a candidate or outside ``mask``); ``hm`` gives the relief features."""
        fm = fm or feature_maps(d, hm)
        mask = d.valid if mask is None else (mask & d.valid)
        rows, cols = self.candidates(fm, mask, stride)
        S = np.zeros(d.valid.shape, np.float32)
        if len(rows):
            S[rows, cols] = self.probability(features_at(fm, rows, cols, self.sift_source, self.sift_size))
        if stride > 1:
            S = cv2.dilate(S, np.ones((stride, stride), np.uint8)) * mask
        return S

    # -------------------------------------------------------------------------- files
    def save(self, path: str | Path) -> None:
        """Write the model to ``path`` exactly (numpy would append ``.npz`` to a name without it)."""
        settings = {"gamma": self.gamma, "intercept": self.intercept, "platt_a": self.platt_a,
                    "platt_b": self.platt_b, "candidate_threshold": self.candidate_threshold,
                    "sift_source": self.sift_source, "sift_size": self.sift_size,
                    "info": jsonable_info({k: v for k, v in self.info.items() if k != "source"})}
        with open(path, "wb") as f:
            np.savez_compressed(f, format=np.array(FORMAT), mean=self.mean, scale=self.scale,
                                landmarks=self.landmarks, normalization=self.normalization, coef=self.coef,
                                settings=np.array(json.dumps(settings)))

    @classmethod
    def load(cls, path: str | Path | None = None) -> "PixelClassifier":
        """Read a model file (default: the shipped one); raises ModelError naming the file."""
        p = Path(path) if path else DEFAULT_MODEL
        try:
            z = np.load(p, allow_pickle=False)
            fmt = str(z["format"]) if "format" in z else "?"
            if fmt == "ironing-wrinkle-svm/1":
                raise ModelError(p, "a model of an earlier version (other features): retrain it with "
                                    "ironing train-classifier")
            if fmt != FORMAT:
                raise ModelError(p, f"not a wrinkle classifier model (format {fmt})")
            s = json.loads(str(z["settings"]))
            model = cls(z["mean"], z["scale"], z["landmarks"], z["normalization"], float(s["gamma"]), z["coef"],
                        float(s["intercept"]), float(s["platt_a"]), float(s["platt_b"]),
                        float(s["candidate_threshold"]), str(s["sift_source"]), float(s["sift_size"]),
                        dict(s.get("info", {}), source=str(p)))
            source_images(model.sift_source)
            if model.mean.shape != (n_features(model.sift_source),) or model.landmarks.shape[1] != len(model.mean):
                raise ModelError(p, f"feature size {model.mean.shape} does not match source {model.sift_source!r}")
            return model
        except FileNotFoundError:
            raise ModelError(p, "classifier model file missing") from None
        except ModelError:
            raise
        except Exception as e:  # a corrupt or foreign file: numpy raises many kinds
            raise ModelError(p, f"unreadable classifier model ({type(e).__name__}: {e})") from None


def jsonable_info(info: dict) -> dict:
    """The model's ``info`` as JSON data (numbers, strings, lists, mappings; numpy values as their Python ones)."""
    return json.loads(json.dumps(info, default=lambda v: v.tolist() if hasattr(v, "tolist") else str(v)))


def fit_platt(f: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Platt's sigmoid ``1/(1+exp(A f + B))`` fitted to decision values f and labels y in {0, 1}."""
    from sklearn.linear_model import LogisticRegression

    lr = LogisticRegression(C=1e4, max_iter=1000)
    lr.fit(f.reshape(-1, 1), y)
    return -float(lr.coef_[0, 0]), -float(lr.intercept_[0])


def train_classifier(X: np.ndarray, y: np.ndarray, candidate_threshold: float, sift_source: str,
                     sift_size: float = 12.0, n_components: int = 300, C: float = 1.0,
                     seed: int = 0) -> PixelClassifier:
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
                            candidate_threshold, sift_source, sift_size)
    a, b = fit_platt(model.decision(X[va]), y[va])
    model.platt_a, model.platt_b = a, b
    return model
