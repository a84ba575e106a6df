"""A scan (what the sensors saw) in memory, and the strict reader of a recorded scan directory (``ironing-scan/1``).

In memory (mission skills build one without files)::

    Scan(depth_frames=[DepthView(depth_m, K, T_table_camera), ...],
         color_K=K, T_table_color=T,
         lights=[LightView(image, reference, position=None), LightView(...)],
         work_area=((xmin, ymin), (xmax, ymax)))

``depth_m`` is a float (H, W) array of z-depths in metres, 0 = no reading. Light images and references are
(H, W) gray arrays, any numeric dtype, or (H, W, 3) BGR: :func:`to_gray` turns them into float32 in [0, 1]
(integers are divided by their dtype's full scale). Poses map camera-frame points to the table frame.

:func:`load_scan` reads a directory and raises :class:`~perception.errors.ScanError` whose ``str()`` is one
line naming the offending file (and, for ``scan.yaml``, the line and key): missing files, unreadable or
wrong-size images, an all-zero depth frame, a saturated or black light image, a pose that is not rigid.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import cv2
import numpy as np

from .errors import ScanError
from .yamldoc import YamlDoc

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
PNG_END = b"IEND\xaeB`\x82"  # the IEND chunk's type and CRC: the last 8 bytes of a complete PNG
SATURATED_FRACTION = 0.05  # a light image with more pixels than this at full scale is rejected


@dataclass
class DepthView:
    """One depth frame: ``depth_m`` (H, W) metres along the optical axis (0 = hole), pinhole ``K``, pose."""

    depth_m: np.ndarray
    K: np.ndarray
    T_table_camera: np.ndarray
    source: str = "<memory>"


@dataclass
class LightView:
    """The cloth under one light and the bare table under the same light, seen by the colour camera."""

    image: np.ndarray
    reference: np.ndarray
    position: Sequence[float] | None = None
    source: str = "<memory>"
    reference_source: str = "<memory>"


@dataclass
class Scan:
    """Everything one surface analysis needs. ``__post_init__`` validates shapes and raises ScanError."""

    depth_frames: list
    color_K: np.ndarray
    T_table_color: np.ndarray
    lights: list
    work_area: tuple
    source: str = "<memory>"
    extras: dict = field(default_factory=dict)

    def __post_init__(self):
        self.color_K = _as_matrix(self.color_K, (3, 3), self.source, "color_K")
        self.T_table_color = _as_rigid(self.T_table_color, self.source, "T_table_color")
        if not self.depth_frames:
            raise ScanError(self.source, "no depth frame")
        for i, f in enumerate(self.depth_frames):
            f.K = _as_matrix(f.K, (3, 3), f.source, f"depth_frames[{i}].K")
            f.T_table_camera = _as_rigid(f.T_table_camera, f.source, f"depth_frames[{i}].T_table_camera")
            d = np.asarray(f.depth_m, dtype=np.float32)
            if d.ndim != 2:
                raise ScanError(f.source, f"depth frame must be a 2-D array, got shape {d.shape}")
            d = np.where(np.isfinite(d) & (d > 0), d, 0).astype(np.float32)
            if not np.any(d > 0):
                raise ScanError(f.source, "depth frame is all zero (no reading)")
            f.depth_m = d
        if len(self.lights) != 2:
            raise ScanError(self.source, f"exactly two lights are needed, got {len(self.lights)}")
        shape = None
        for lv in self.lights:
            lv.image = to_gray(lv.image, lv.source)
            lv.reference = to_gray(lv.reference, lv.reference_source)
            for arr, src in ((lv.image, lv.source), (lv.reference, lv.reference_source)):
                if shape is None:
                    shape = arr.shape
                elif arr.shape != shape:
                    raise ScanError(src, f"image size {arr.shape[1]}x{arr.shape[0]} differs from "
                                         f"{shape[1]}x{shape[0]}")
        (x0, y0), (x1, y1) = self.work_area
        if not (x1 > x0 and y1 > y0):
            raise ScanError(self.source, f"work_area min {[x0, y0]} must be below max {[x1, y1]}")
        self.work_area = ((float(x0), float(y0)), (float(x1), float(y1)))

    @property
    def image_shape(self) -> tuple:
        return self.lights[0].image.shape


def to_gray(img: np.ndarray, source: str = "<memory>") -> np.ndarray:
    """Float32 gray in [0, 1] from gray or BGR, 8/16-bit or float; raises ScanError if saturated or black."""
    a = np.asarray(img)
    if a.ndim == 3 and a.shape[2] in (3, 4):
        full = _full_scale(a.dtype)
        sat = np.mean(np.any(a[..., :3] >= full, axis=-1)) if full else 0.0
        a = cv2.cvtColor(a[..., :3].astype(np.float32), cv2.COLOR_BGR2GRAY)
    elif a.ndim == 2:
        full = _full_scale(a.dtype)
        sat = np.mean(a >= full) if full else 0.0
        a = a.astype(np.float32)
    else:
        raise ScanError(source, f"image must be gray (H, W) or BGR (H, W, 3), got shape {a.shape}")
    if full:
        a = a / full
    if not np.all(np.isfinite(a)):
        raise ScanError(source, "image has non-finite values")
    if sat > SATURATED_FRACTION or (not full and np.mean(a >= 1.0) > SATURATED_FRACTION):
        raise ScanError(source, f"saturated light image ({100 * max(sat, np.mean(a >= 1.0)):.0f}% of pixels at "
                                "full scale)")
    if float(np.percentile(a, 99)) <= 1e-4:
        raise ScanError(source, "image is black (light off?)")
    return a.astype(np.float32)


def _full_scale(dtype) -> float:
    if np.issubdtype(dtype, np.integer):
        return float(np.iinfo(dtype).max)
    return 0.0


def _as_matrix(m, shape, source, name) -> np.ndarray:
    try:
        a = np.asarray(m, dtype=np.float64)
    except (TypeError, ValueError):
        raise ScanError(source, f"{name}: not a numeric matrix") from None
    if a.shape != shape or not np.all(np.isfinite(a)):
        raise ScanError(source, f"{name}: expected a finite {shape[0]}x{shape[1]} matrix, got shape {a.shape}")
    return a


def _as_rigid(m, source, name) -> np.ndarray:
    a = _as_matrix(m, (4, 4), source, name)
    R = a[:3, :3]
    if not np.allclose(a[3], [0, 0, 0, 1], atol=1e-6) or not np.allclose(R @ R.T, np.eye(3), atol=2e-3) \
            or np.linalg.det(R) < 0:
        raise ScanError(source, f"{name}: not a rigid transform (rotation must be orthonormal, last row 0 0 0 1)")
    return a


# ----------------------------------------------------------------------------------------- reading files
def _number(doc: YamlDoc, path: tuple, positive=False) -> float:
    v = doc.get(path, (int, float))
    v = float(v)
    if not np.isfinite(v) or (positive and v <= 0):
        raise doc.error(path, f"must be a {'positive' if positive else 'finite'} number, got {v}")
    return v


def _intrinsics(doc: YamlDoc, base: tuple) -> tuple[np.ndarray, int, int]:
    p = base + ("intrinsics",)
    doc.get(p, dict)
    w = doc.get(p + ("width",), int)
    h = doc.get(p + ("height",), int)
    if w <= 0 or h <= 0:
        raise doc.error(p, f"width and height must be positive, got {w}x{h}")
    fx, fy = _number(doc, p + ("fx",), True), _number(doc, p + ("fy",), True)
    cx, cy = _number(doc, p + ("cx",)), _number(doc, p + ("cy",))
    return np.array([[fx, 0, cx], [0, fy, cy], [0, 0, 1]]), w, h


def _pose(doc: YamlDoc, path: tuple) -> np.ndarray:
    m = doc.get(path, list)
    try:
        a = np.asarray(m, dtype=np.float64)
    except (TypeError, ValueError):
        raise doc.error(path, "expected 4 rows of 4 numbers") from None
    if a.shape != (4, 4) or not np.all(np.isfinite(a)):
        raise doc.error(path, f"expected 4 rows of 4 numbers, got shape {a.shape}")
    try:
        return _as_rigid(a, "", "")
    except ScanError:
        raise doc.error(path, "not a rigid transform (rotation must be orthonormal, last row 0 0 0 1)") from None


def _read_image(doc: YamlDoc, path: tuple, scan_dir: Path, size: tuple[int, int], what: str) -> tuple[np.ndarray, str]:
    name = doc.get(path, str)
    f = (scan_dir / name)
    if not f.is_file():
        raise ScanError(f, f"missing {what} (listed at {doc.path.name} line {doc.marks.get(path, (0,))[0]})")
    try:
        data = f.read_bytes()
    except OSError as e:
        raise ScanError(f, f"cannot read {what}: {e.strerror or e}") from None
    if data.startswith(PNG_SIGNATURE) and not data.rstrip(b"\0").endswith(PNG_END):
        # checked before decoding: libpng would print its own lines about a cut-off file
        raise ScanError(f, f"truncated {what} (the PNG has no end chunk)")
    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    if img is None:
        raise ScanError(f, f"unreadable {what} (not a PNG image?)")
    if img.shape[1] != size[0] or img.shape[0] != size[1]:
        raise ScanError(f, f"{what} is {img.shape[1]}x{img.shape[0]}, intrinsics say {size[0]}x{size[1]}")
    return img, str(f)


def load_scan(scan_dir: str | Path) -> Scan:
    """Read a scan directory strictly; returns a validated :class:`Scan`, raises :class:`ScanError`."""
    d = Path(scan_dir)
    if not d.is_dir():
        raise ScanError(d, "not a directory")
    doc = YamlDoc(d / "scan.yaml", ScanError, "missing (not a scan directory?)")
    if not isinstance(doc.data, dict):
        raise doc.error((), "expected a mapping at the top level")
    fmt = doc.get(("format",), str)
    if fmt != "ironing-scan/1":
        raise doc.error(("format",), f"unsupported format '{fmt}' (expected ironing-scan/1)")
    Kd, wd, hd = _intrinsics(doc, ("depth_camera",))
    depth_scale = _number(doc, ("depth_camera", "depth_scale"), True)
    frames_doc = doc.get(("depth_camera", "frames"), list)
    if not frames_doc:
        raise doc.error(("depth_camera", "frames"), "no depth frame listed")
    frames = []
    for i in range(len(frames_doc)):
        base = ("depth_camera", "frames", i)
        doc.get(base, dict)
        img, src = _read_image(doc, base + ("image",), d, (wd, hd), "depth image")
        if img.ndim != 2 or img.dtype not in (np.uint16, np.uint8, np.float32):
            raise ScanError(src, f"depth image must be single-channel 16-bit, got {img.dtype} x "
                                 f"{1 if img.ndim == 2 else img.shape[2]} channels")
        if not np.any(img):
            raise ScanError(src, "depth image is all zero (no reading)")
        T = _pose(doc, base + ("T_table_camera",))
        frames.append(DepthView(img.astype(np.float32) / depth_scale, Kd, T, source=src))
    Kc, wc, hc = _intrinsics(doc, ("color_camera",))
    Tc = _pose(doc, ("color_camera", "T_table_camera"))
    lights_doc = doc.get(("color_camera", "lights"), list)
    if len(lights_doc) != 2:
        raise doc.error(("color_camera", "lights"), f"exactly two lights are needed, got {len(lights_doc)}")
    lights = []
    for i in range(2):
        base = ("color_camera", "lights", i)
        doc.get(base, dict)
        img, src = _read_image(doc, base + ("image",), d, (wc, hc), "light image")
        ref, rsrc = _read_image(doc, base + ("reference",), d, (wc, hc), "reference image")
        pos = doc.get(base + ("position",), list, required=False)
        if pos is not None:
            try:
                pos = [float(v) for v in pos]
                if len(pos) != 3:
                    raise ValueError
            except (TypeError, ValueError):
                raise doc.error(base + ("position",), "expected [x, y, z]") from None
        lights.append(LightView(_gray_or_error(img, src), _gray_or_error(ref, rsrc), pos, src, rsrc))
    wa_min = doc.get(("work_area", "min"), list)
    wa_max = doc.get(("work_area", "max"), list)
    try:
        (x0, y0), (x1, y1) = [float(v) for v in wa_min], [float(v) for v in wa_max]
    except (TypeError, ValueError):
        raise doc.error(("work_area",), "min and max must be [x, y] numbers") from None
    if not (x1 > x0 and y1 > y0):
        raise doc.error(("work_area",), f"min {wa_min} must be below max {wa_max}")
    return Scan(frames, Kc, Tc, lights, ((x0, y0), (x1, y1)), source=str(d))


def _gray_or_error(img: np.ndarray, src: str) -> np.ndarray:
    return to_gray(img, src)
