"""The recorded-scan directory (``format: ironing-scan/1``, ../shared/spec/scan-format.md), at the drivers level.

:func:`write_scan` is what every camera (simulated or real) uses to record a
scan; :func:`read_scan` reads one back for the recorded camera and for tests.
Perception has its own strict reader (it may not import drivers); both follow
the spec, so a scan written here reads the same there.

Choices where the spec leaves them open:

- depth PNGs are 16-bit with ``depth_scale`` 1000 (1 mm per count) by
  default; a depth that does not fit (> 65.5 m at that scale) is stored as 0;
- float light images (0..1) are written as 16-bit PNG (x 65535) so that the
  dim far side of a low light keeps its precision; 8/16-bit arrays are
  written unchanged. :func:`read_scan` returns every light image as float32
  gray in [0, 1] (BGR converted with OpenCV's weights).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import cv2
import numpy as np
import yaml

from .base import DepthFrame, Intrinsics
from .yamlsource import ConfigError, Locator, Problem, load

FORMAT = "ironing-scan/1"


@dataclass(frozen=True)
class LightImage:
    image: np.ndarray  # (H, W) float32 gray in [0, 1]
    reference: np.ndarray  # (H, W) float32 gray in [0, 1]: the bare table under the same light
    position: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class RecordedScan:
    path: Path
    depth_frames: list[DepthFrame]  # depth in metres (float32), 0 = no reading
    depth_scale: float
    color_intrinsics: Intrinsics
    T_table_color: np.ndarray
    lights: list[LightImage]  # exactly two
    work_area: tuple[tuple[float, float], tuple[float, float]]  # (min xy, max xy)


# ------------------------------------------------------------------ write
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
PNG_END = b"IEND\xaeB`\x82"  # the IEND chunk's type and CRC: the last 8 bytes of every complete PNG

def _image_u16(img: np.ndarray, what: str) -> np.ndarray:
    img = np.asarray(img)
    if img.dtype in (np.uint8, np.uint16):
        return img
    if img.dtype.kind != "f":
        raise ValueError(f"{what}: images are float (0..1), uint8 or uint16, not {img.dtype}")
    return np.rint(np.clip(np.nan_to_num(img), 0.0, 1.0) * 65535.0).astype(np.uint16)


def _work_area(work_area: Any) -> tuple[list[float], list[float]]:
    if isinstance(work_area, dict):
        lo, hi = work_area["min"], work_area["max"]
    else:
        lo, hi = work_area
    return [float(lo[0]), float(lo[1])], [float(hi[0]), float(hi[1])]


def _imwrite(path: Path, img: np.ndarray) -> None:
    if not cv2.imwrite(str(path), img):
        raise OSError(f"{path}: cannot write image")


def write_scan(out_dir: str | Path, *, depth_frames: Sequence[DepthFrame], color_intrinsics: Intrinsics,
               T_table_color: np.ndarray, lights: Sequence[tuple[np.ndarray, np.ndarray, Sequence[float] | None]],
               work_area: Any, depth_scale: float = 1000.0) -> Path:
    """Write a scan directory; returns the path of its ``scan.yaml``.

    ``lights`` holds exactly two ``(light_image, reference_image, position or None)``;
    ``work_area`` is ``((xmin, ymin), (xmax, ymax))`` or ``{"min": .., "max": ..}``.
    Raises ValueError on inconsistent input (no frames, wrong image sizes, not two lights).
    """
    out = Path(out_dir)
    if not depth_frames:
        raise ValueError("write_scan: no depth frames")
    if len(lights) != 2:
        raise ValueError(f"write_scan: exactly two lights, got {len(lights)}")
    (out / "depth").mkdir(parents=True, exist_ok=True)
    K0 = depth_frames[0].intrinsics
    frames = []
    for i, f in enumerate(depth_frames):
        if f.intrinsics != K0:
            raise ValueError(f"write_scan: depth frame {i} has other intrinsics than frame 0")
        if f.depth.shape != (K0.height, K0.width):
            raise ValueError(f"write_scan: depth frame {i} is {f.depth.shape}, intrinsics say {(K0.height, K0.width)}")
        counts = np.rint(np.nan_to_num(f.depth.astype(np.float64)) * depth_scale)
        counts[(counts < 0) | (counts > 65535)] = 0
        name = f"depth/{i:03d}.png"
        _imwrite(out / name, counts.astype(np.uint16))
        entry = {"image": name, "T_table_camera": np.asarray(f.T_table_camera, float).tolist()}
        if f.mount is not None:
            entry["mount"] = {"pan": float(f.mount[0]), "tilt": float(f.mount[1])}
        frames.append(entry)
    light_entries = []
    for i, (img, ref, pos) in enumerate(lights, start=1):
        for what, a in (("light", img), ("reference", ref)):
            if np.asarray(a).shape[:2] != (color_intrinsics.height, color_intrinsics.width):
                raise ValueError(f"write_scan: {what} image {i} is {np.asarray(a).shape}, "
                                 f"colour intrinsics say {(color_intrinsics.height, color_intrinsics.width)}")
        _imwrite(out / f"light{i}.png", _image_u16(img, f"light{i}"))
        _imwrite(out / f"ref{i}.png", _image_u16(ref, f"ref{i}"))
        e = {"image": f"light{i}.png", "reference": f"ref{i}.png"}
        if pos is not None:
            e["position"] = [float(c) for c in pos]
        light_entries.append(e)
    lo, hi = _work_area(work_area)
    doc = {
        "format": FORMAT,
        "depth_camera": {"intrinsics": K0.as_dict(), "depth_scale": float(depth_scale), "frames": frames},
        "color_camera": {"intrinsics": color_intrinsics.as_dict(),
                         "T_table_camera": np.asarray(T_table_color, float).tolist(), "lights": light_entries},
        "work_area": {"min": lo, "max": hi},
    }
    path = out / "scan.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False, default_flow_style=None), encoding="utf-8")
    return path


# ------------------------------------------------------------------ read
class _Reader:
    def __init__(self, root: Path, where: Locator):
        self.root = root
        self.where = where
        self.problems: list[Problem] = []

    def fail(self, path: tuple, message: str) -> None:
        self.problems.append(self.where.problem(path, message))

    def get(self, data: Any, path: tuple, kind: type | tuple, key: str) -> Any:
        if not isinstance(data, dict) or key not in data:
            self.fail(path, f"missing {key}")
            return None
        value = data[key]
        if kind is float and isinstance(value, bool):
            value = None
        if not isinstance(value, kind if kind is not float else (int, float)):
            self.fail(path + (key,), f"expected {getattr(kind, '__name__', kind)}, got {type(value).__name__}")
            return None
        return value

    def intrinsics(self, d: Any, path: tuple) -> Intrinsics | None:
        if not isinstance(d, dict):
            self.fail(path, "intrinsics: a mapping {width, height, fx, fy, cx, cy}")
            return None
        vals = {}
        for k in ("width", "height", "fx", "fy", "cx", "cy"):
            v = self.get(d, path, float, k)
            if v is None:
                return None
            if v <= 0 and k in ("width", "height", "fx", "fy"):
                self.fail(path + (k,), f"must be > 0, got {v}")
                return None
            vals[k] = v
        if vals["width"] != int(vals["width"]) or vals["height"] != int(vals["height"]):
            self.fail(path, "width and height are whole pixels")
            return None
        return Intrinsics(int(vals["width"]), int(vals["height"]), float(vals["fx"]), float(vals["fy"]),
                          float(vals["cx"]), float(vals["cy"]))

    def pose(self, d: Any, path: tuple) -> np.ndarray | None:
        try:
            T = np.array(d, dtype=float)
        except (TypeError, ValueError):
            T = None
        if T is None or T.shape != (4, 4) or not np.all(np.isfinite(T)):
            self.fail(path, "T_table_camera: a 4x4 matrix (4 rows of 4 numbers)")
            return None
        if not np.allclose(T[3], [0, 0, 0, 1], atol=1e-6) or abs(np.linalg.det(T[:3, :3]) - 1) > 1e-3:
            self.fail(path, "T_table_camera: not a rigid transform (last row 0 0 0 1, rotation with det 1)")
            return None
        return T

    def image(self, name: Any, path: tuple, shape: tuple[int, int] | None) -> np.ndarray | None:
        if not isinstance(name, str):
            self.fail(path, "image: a file name relative to the scan directory")
            return None
        file = (self.root / name)
        if not file.is_file():
            self.fail(path, f"{name}: no such file")
            return None
        try:
            data = file.read_bytes()
        except OSError as e:
            self.fail(path, f"{name}: cannot read: {e.strerror or e}")
            return None
        if data.startswith(PNG_SIGNATURE) and not data.rstrip(b"\0").endswith(PNG_END):
            # a cut-off PNG: said here, before libpng prints its own "Read Error" lines on stderr
            self.fail(path, f"{name}: truncated PNG (no end chunk)")
            return None
        img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED) if data else None
        if img is None:
            self.fail(path, f"{name}: not a readable image")
            return None
        if shape is not None and img.shape[:2] != shape:
            self.fail(path, f"{name}: image is {img.shape[1]}x{img.shape[0]}, intrinsics say {shape[1]}x{shape[0]}")
            return None
        return img


def _gray01(img: np.ndarray) -> np.ndarray:
    if img.ndim == 3:
        img = cv2.cvtColor(img[..., :3], cv2.COLOR_BGR2GRAY)
    scale = 65535.0 if img.dtype == np.uint16 else 255.0 if img.dtype == np.uint8 else 1.0
    return (img.astype(np.float32) / scale).astype(np.float32)


def read_scan(scan_dir: str | Path) -> RecordedScan:
    """Read a scan directory (or its scan.yaml); ConfigError naming the file and line of every problem."""
    p = Path(scan_dir)
    yaml_path = p if p.suffix in (".yaml", ".yml") else p / "scan.yaml"
    root = yaml_path.parent
    if not yaml_path.is_file():
        raise ConfigError([Problem(str(yaml_path), 0, 0, "", "no such file (a scan directory holds scan.yaml)")])
    data, where = load(yaml_path)
    r = _Reader(root, where)
    if not isinstance(data, dict):
        raise ConfigError([where.problem((), "scan.yaml is a mapping")])
    if data.get("format") != FORMAT:
        r.fail(("format",), f"expected format: {FORMAT}, got {data.get('format')!r}")
    dc = r.get(data, (), dict, "depth_camera") or {}
    cc = r.get(data, (), dict, "color_camera") or {}
    K_d = r.intrinsics(dc.get("intrinsics"), ("depth_camera", "intrinsics")) if dc else None
    scale = r.get(dc, ("depth_camera",), float, "depth_scale") if dc else None
    if scale is not None and scale <= 0:
        r.fail(("depth_camera", "depth_scale"), f"must be > 0, got {scale}")
        scale = None
    frames: list[DepthFrame] = []
    raw_frames = r.get(dc, ("depth_camera",), list, "frames") if dc else None
    if raw_frames is not None and not raw_frames:
        r.fail(("depth_camera", "frames"), "no depth frames")
    for i, fr in enumerate(raw_frames or []):
        at = ("depth_camera", "frames", i)
        if not isinstance(fr, dict):
            r.fail(at, "a frame is {image, T_table_camera, mount?}")
            continue
        T = r.pose(fr.get("T_table_camera"), at + ("T_table_camera",))
        img = r.image(fr.get("image"), at + ("image",), (K_d.height, K_d.width) if K_d else None)
        mount = None
        if "mount" in fr:
            m = fr["mount"]
            if isinstance(m, dict) and all(isinstance(m.get(k), (int, float)) for k in ("pan", "tilt")):
                mount = (float(m["pan"]), float(m["tilt"]))
            else:
                r.fail(at + ("mount",), "mount: {pan: rad, tilt: rad}")
        if img is not None and img.ndim != 2:
            r.fail(at + ("image",), f"{fr.get('image')}: a depth image has one channel")
            continue
        if T is not None and img is not None and K_d is not None and scale is not None:
            frames.append(DepthFrame((img.astype(np.float32) / np.float32(scale)), K_d, T, float(i), mount))
    K_c = r.intrinsics(cc.get("intrinsics"), ("color_camera", "intrinsics")) if cc else None
    T_c = r.pose(cc.get("T_table_camera"), ("color_camera", "T_table_camera")) if cc else None
    lights: list[LightImage] = []
    raw_lights = r.get(cc, ("color_camera",), list, "lights") if cc else None
    if raw_lights is not None and len(raw_lights) != 2:
        r.fail(("color_camera", "lights"), f"exactly two lights, got {len(raw_lights)}")
    for i, li in enumerate(raw_lights or []):
        at = ("color_camera", "lights", i)
        if not isinstance(li, dict):
            r.fail(at, "a light is {image, reference, position?}")
            continue
        shape = (K_c.height, K_c.width) if K_c else None
        img = r.image(li.get("image"), at + ("image",), shape)
        ref = r.image(li.get("reference"), at + ("reference",), shape)
        pos = li.get("position")
        if pos is not None and not (isinstance(pos, list) and len(pos) == 3
                                    and all(isinstance(c, (int, float)) for c in pos)):
            r.fail(at + ("position",), "position: [x, y, z] in the table frame")
            pos = None
        if img is not None and ref is not None:
            lights.append(LightImage(_gray01(img), _gray01(ref), tuple(float(c) for c in pos) if pos else None))
    wa = r.get(data, (), dict, "work_area")
    area = None
    if wa is not None:
        try:
            lo, hi = _work_area(wa)
            if not (lo[0] < hi[0] and lo[1] < hi[1]):
                r.fail(("work_area",), "work_area: min must be below max")
            area = (tuple(lo), tuple(hi))
        except (KeyError, TypeError, IndexError, ValueError):
            r.fail(("work_area",), "work_area: {min: [x, y], max: [x, y]}")
    if r.problems:
        raise ConfigError(r.problems)
    return RecordedScan(root, frames, float(scale), K_c, T_c, lights, area)
