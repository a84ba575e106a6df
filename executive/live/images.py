"""Pictures of the scan for the page and the recording: the height map in colour, the light images.

The height map is drawn with +y up (image row 0 is the grid's last row, as
the report's figures draw it with ``origin="lower"``), coloured with
OpenCV's viridis map between robust limits (the 1st and 99.5th percentile of
the valid cells); cells without a reading are transparent.
"""

from __future__ import annotations

import cv2
import numpy as np

LIGHT_MAX_WIDTH = 640  # px: a light image is scaled down to this for the page


def height_range(height: np.ndarray, valid: np.ndarray) -> tuple[float, float]:
    """Robust (low, high) limits of the valid heights, m."""
    vals = height[valid & np.isfinite(height)]
    if not vals.size:
        return 0.0, 1e-3
    lo, hi = (float(v) for v in np.percentile(vals, [1.0, 99.5]))
    return lo, max(hi, lo + 1e-4)


def height_bgra(height: np.ndarray, valid: np.ndarray, limits: tuple[float, float]) -> np.ndarray:
    """The height map as a BGRA image, +y up, invalid cells transparent."""
    lo, hi = limits
    with np.errstate(all="ignore"):
        scaled = np.clip((np.nan_to_num(height, nan=lo) - lo) / (hi - lo), 0.0, 1.0)
    gray = np.rint(scaled * 255).astype(np.uint8)
    bgr = cv2.applyColorMap(gray, cv2.COLORMAP_VIRIDIS)
    alpha = np.where(valid, 255, 0).astype(np.uint8)
    return np.flipud(np.dstack([bgr, alpha]))


def colorbar_png(width: int = 256, height: int = 12) -> bytes:
    """The colour map, low on the left."""
    row = np.linspace(0, 255, width).astype(np.uint8)[None, :].repeat(height, axis=0)
    return png(cv2.applyColorMap(row, cv2.COLORMAP_VIRIDIS))


def display_8bit(image: np.ndarray) -> np.ndarray:
    """A camera image as 8 bits (16-bit and float images scaled by their 99.9th percentile)."""
    if image.dtype == np.uint8:
        return image
    img = image.astype(np.float32)
    top = float(np.percentile(img, 99.9)) if img.size else 1.0
    return np.rint(np.clip(img / (top if top > 0 else 1.0), 0, 1) * 255).astype(np.uint8)


def light_preview(image: np.ndarray) -> tuple[np.ndarray, float]:
    """The light image for the page (8 bits, at most :data:`LIGHT_MAX_WIDTH` wide) and its scale."""
    img = display_8bit(image)
    scale = min(1.0, LIGHT_MAX_WIDTH / img.shape[1])
    if scale < 1.0:
        img = cv2.resize(img, (round(img.shape[1] * scale), round(img.shape[0] * scale)),
                         interpolation=cv2.INTER_AREA)
    return img, scale


def png(image: np.ndarray) -> bytes:
    """PNG at zlib level 1: a third faster than OpenCV's default for a few per cent more bytes."""
    ok, data = cv2.imencode(".png", image, [cv2.IMWRITE_PNG_COMPRESSION, 1])
    if not ok:
        raise ValueError("PNG encoding failed")
    return data.tobytes()


def jpeg(image: np.ndarray, quality: int = 85) -> bytes:
    ok, data = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise ValueError("JPEG encoding failed")
    return data.tobytes()
