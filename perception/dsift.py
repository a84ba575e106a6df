"""Dense SIFT: upright SIFT descriptors at many cells of one image for the cost of a few filters.

OpenCV's SIFT computes each descriptor from its own window (for a size-12 keypoint at octave 0, 90 x 90
pixels): about 0.25 ms a keypoint, 0.65 s of the analysis for ~3000 candidate cells. Upright descriptors
of one size share everything but their position, so, as in VLFeat's ``dsift`` (Vedaldi & Fulkerson 2008):

1. the image is smoothed as OpenCV smooths its base octave (sigma 1.6 over an assumed 0.5: 1.52 pixels);
2. gradients by central differences, y up, as OpenCV takes them; each gradient's magnitude goes to the two
   nearest of 8 orientation bins (linear interpolation), giving 8 orientation maps;
3. each map is filtered once with the bilinear spatial kernel of one histogram cell (a triangle of half-width
   ``3 * size / 2`` pixels in each direction: SIFT's trilinear interpolation, spatial part);
4. a descriptor is 4 x 4 cells x 8 orientations read from these maps at the cells' centres around the
   keypoint, each cell weighted by SIFT's Gaussian window (sigma = 2 cells) at its centre (the "flat window"
   approximation: inside a cell the Gaussian is taken as constant), then normalised, clipped at 0.2 and
   renormalised as SIFT is.

The layout (row bin, column bin, orientation) and conventions are OpenCV's; against ``cv2.SIFT.compute`` on
the same upright keypoints the descriptors agree to a cosine similarity of 0.998 (median; 0.997 at the 10th
percentile) on 2000 random cells of a rendered scan's log combined image, at 0.03 s for all of them against
0.20 s (tests/perception/test_dsift.py checks > 0.99). The difference is the flat window.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

N_CELLS = 4
N_BINS = 8
BASE_SIGMA = math.sqrt(1.6 ** 2 - 0.5 ** 2)


class DenseSift:
    """The pooled orientation maps of one image, from which descriptors of keypoint size ``size`` are read."""

    def __init__(self, image: np.ndarray, size: float = 12.0):
        self.cell = 3.0 * size / 2.0  # OpenCV: histogram width = 3 * (size / 2)
        self.pad = int(math.ceil(self.cell * (N_CELLS / 2 + 1))) + 1
        L = cv2.GaussianBlur(image.astype(np.float32), (0, 0), BASE_SIGMA)
        dx = np.zeros_like(L)
        dy = np.zeros_like(L)
        dx[1:-1, 1:-1] = L[1:-1, 2:] - L[1:-1, :-2]
        dy[1:-1, 1:-1] = L[:-2, 1:-1] - L[2:, 1:-1]
        mag = np.hypot(dx, dy)
        obin = (np.arctan2(dy, dx) % (2 * math.pi)) * (N_BINS / (2 * math.pi))
        o0 = np.floor(obin).astype(np.int32) % N_BINS
        frac = (obin - np.floor(obin)).astype(np.float32)
        half = int(math.floor(self.cell))
        t = np.arange(-half, half + 1, dtype=np.float32)
        tri = np.maximum(0.0, 1.0 - np.abs(t) / self.cell).astype(np.float32)
        # each pixel's magnitude split between its two nearest orientation bins, written straight into the
        # zero-padded maps (one scatter per bin side instead of a masked copy and a padded copy per bin)
        H, W = L.shape
        maps = np.zeros((N_BINS, H + 2 * self.pad, W + 2 * self.pad), np.float32)
        inner = maps[:, self.pad:self.pad + H, self.pad:self.pad + W]
        ii, jj = np.indices((H, W), sparse=True)
        inner[o0, ii, jj] = mag * (1 - frac)
        inner[(o0 + 1) % N_BINS, ii, jj] = mag * frac
        pooled = np.empty_like(maps)
        for o in range(N_BINS):
            cv2.sepFilter2D(maps[o], cv2.CV_32F, tri, tri, dst=pooled[o], borderType=cv2.BORDER_CONSTANT)
        # (row, column, orientation): a descriptor cell's 8 bins are one contiguous read
        self.maps = np.ascontiguousarray(pooled.transpose(1, 2, 0))
        centers = (np.arange(N_CELLS) - (N_CELLS - 1) / 2.0)  # -1.5 .. 1.5 cells
        self.offsets = np.round(centers * self.cell).astype(int)
        self.weights = np.exp(-(centers[:, None] ** 2 + centers[None, :] ** 2) / (2 * (N_CELLS / 2) ** 2))

    def at(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """(N, 128) descriptors at the cells, L2-normalised, in OpenCV's order (row bin, column bin, orientation)."""
        r = np.asarray(rows, int) + self.pad
        c = np.asarray(cols, int) + self.pad
        out = np.empty((len(r), N_CELLS, N_CELLS, N_BINS), np.float32)
        for i, di in enumerate(self.offsets):
            for j, dj in enumerate(self.offsets):
                out[:, i, j, :] = self.maps[r + di, c + dj] * self.weights[i, j]
        d = out.reshape(len(r), -1)
        d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
        np.minimum(d, 0.2, out=d)
        d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
        return d
