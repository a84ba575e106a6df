"""Dense SIFT reads the same upright descriptors as OpenCV's SIFT at the same cells."""

import cv2
import numpy as np

from perception.classifier import sift_at
from perception.dsift import DenseSift


def test_dense_descriptors_match_opencv_sift():
    rng = np.random.default_rng(0)
    img = cv2.GaussianBlur((rng.random((160, 200)) * 255).astype(np.uint8), (0, 0), 2.0)
    cv2.line(img, (20, 30), (180, 120), 255, 2)
    cv2.circle(img, (60, 110), 25, 30, 3)
    rows, cols = rng.integers(0, 160, 300), rng.integers(0, 200, 300)  # border cells included
    ours = DenseSift(img, 12.0).at(rows, cols)
    theirs = sift_at(img, rows, cols, 12.0)
    cos = np.sum(ours * theirs, axis=1)
    assert ours.shape == (300, 128) and np.allclose(np.linalg.norm(ours, axis=1), 1.0, atol=1e-5)
    assert np.median(cos) > 0.99 and np.percentile(cos, 5) > 0.95
