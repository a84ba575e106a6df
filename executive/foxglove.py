"""Foxglove's well-known message types as JSON: their JSON Schemas and small builders for their parts.

Foxglove reads JSON-encoded MCAP channels whose schema encoding is
``jsonschema``; a schema titled ``foxglove.<Type>`` is drawn by its panels as
that type. The field names, types, enums and ``required`` lists below follow
Foxglove's own schemas (foxglove-sdk, ``schemas/jsonschema``); ``bytes``
fields are base64 strings marked ``contentEncoding: base64`` (Foxglove
decodes them by that mark). Only the types the recorder writes are here.
"""

from __future__ import annotations

import base64
import math
from typing import Any

import numpy as np

# ------------------------------------------------------------ schema parts
NUM = {"type": "number"}
INT = {"type": "integer"}
UINT = {"type": "integer", "minimum": 0}
STR = {"type": "string"}
BOOL = {"type": "boolean"}
BYTES = {"type": "string", "contentEncoding": "base64"}


def _obj(title: str, properties: dict, optional: tuple = ()) -> dict:
    return {"title": title, "type": "object", "properties": properties,
            "required": [k for k in properties if k not in optional]}


def _arr(items: dict) -> dict:
    return {"type": "array", "items": items}


def _enum(title: str, *names: str) -> dict:
    return {"title": title, "oneOf": [{"title": n, "const": i} for i, n in enumerate(names)]}


TIME = {"type": "object", "title": "time",
        "properties": {"sec": UINT, "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}}}
DURATION = {"type": "object", "title": "duration",
            "properties": {"sec": INT, "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}}}
COLOR = _obj("foxglove.Color", {"r": NUM, "g": NUM, "b": NUM, "a": NUM})
POINT2 = _obj("foxglove.Point2", {"x": NUM, "y": NUM})
POINT3 = _obj("foxglove.Point3", {"x": NUM, "y": NUM, "z": NUM})
VECTOR2 = _obj("foxglove.Vector2", {"x": NUM, "y": NUM})
VECTOR3 = _obj("foxglove.Vector3", {"x": NUM, "y": NUM, "z": NUM})
QUATERNION = _obj("foxglove.Quaternion", {"x": NUM, "y": NUM, "z": NUM, "w": NUM})
POSE = _obj("foxglove.Pose", {"position": VECTOR3, "orientation": QUATERNION})
KEY_VALUE = _obj("foxglove.KeyValuePair", {"key": STR, "value": STR})

CIRCLE = _obj("foxglove.CircleAnnotation", {"timestamp": TIME, "position": POINT2, "diameter": NUM, "thickness": NUM,
                                            "fill_color": COLOR, "outline_color": COLOR,
                                            "metadata": _arr(KEY_VALUE)}, optional=("metadata",))
POINTS_TYPE = _enum("foxglove.PointsAnnotationType", "UNKNOWN", "POINTS", "LINE_LOOP", "LINE_STRIP", "LINE_LIST")
POINTS = _obj("foxglove.PointsAnnotation", {"timestamp": TIME, "type": POINTS_TYPE, "points": _arr(POINT2),
                                            "outline_color": COLOR, "outline_colors": _arr(COLOR),
                                            "fill_color": COLOR, "thickness": NUM, "metadata": _arr(KEY_VALUE)},
              optional=("metadata",))
TEXT = _obj("foxglove.TextAnnotation", {"timestamp": TIME, "position": POINT2, "text": STR, "font_size": NUM,
                                        "text_color": COLOR, "background_color": COLOR,
                                        "metadata": _arr(KEY_VALUE)}, optional=("metadata",))

ARROW = _obj("foxglove.ArrowPrimitive", {"pose": POSE, "shaft_length": NUM, "shaft_diameter": NUM,
                                         "head_length": NUM, "head_diameter": NUM, "color": COLOR})
CUBE = _obj("foxglove.CubePrimitive", {"pose": POSE, "size": VECTOR3, "color": COLOR})
SPHERE = _obj("foxglove.SpherePrimitive", {"pose": POSE, "size": VECTOR3, "color": COLOR})
CYLINDER = _obj("foxglove.CylinderPrimitive", {"pose": POSE, "size": VECTOR3, "bottom_scale": NUM, "top_scale": NUM,
                                               "color": COLOR})
LINE_TYPE = _enum("foxglove.LineType", "LINE_STRIP", "LINE_LOOP", "LINE_LIST")
LINE = _obj("foxglove.LinePrimitive", {"type": LINE_TYPE, "pose": POSE, "thickness": NUM, "scale_invariant": BOOL,
                                       "points": _arr(POINT3), "color": COLOR, "colors": _arr(COLOR),
                                       "indices": _arr(UINT)})
TRIANGLES = _obj("foxglove.TriangleListPrimitive", {"pose": POSE, "points": _arr(POINT3), "color": COLOR,
                                                    "colors": _arr(COLOR), "indices": _arr(UINT)})
TEXT3 = _obj("foxglove.TextPrimitive", {"pose": POSE, "billboard": BOOL, "font_size": NUM, "scale_invariant": BOOL,
                                        "color": COLOR, "text": STR})
MODEL = _obj("foxglove.ModelPrimitive", {"pose": POSE, "scale": VECTOR3, "color": COLOR, "override_color": BOOL,
                                         "url": STR, "media_type": STR, "data": BYTES})
ENTITY = _obj("foxglove.SceneEntity", {
    "timestamp": TIME, "frame_id": STR, "id": STR, "lifetime": DURATION, "frame_locked": BOOL,
    "metadata": _arr(KEY_VALUE), "arrows": _arr(ARROW), "cubes": _arr(CUBE), "spheres": _arr(SPHERE),
    "cylinders": _arr(CYLINDER), "lines": _arr(LINE), "triangles": _arr(TRIANGLES), "texts": _arr(TEXT3),
    "models": _arr(MODEL)})
DELETION = _obj("foxglove.SceneEntityDeletion", {"timestamp": TIME, "type": _enum(
    "foxglove.SceneEntityDeletionType", "MATCHING_ID", "ALL"), "id": STR})
TRANSFORM = _obj("foxglove.FrameTransform", {"timestamp": TIME, "parent_frame_id": STR, "child_frame_id": STR,
                                             "translation": VECTOR3, "rotation": QUATERNION})
FIELD = _obj("foxglove.PackedElementField", {"name": STR, "offset": UINT, "type": _enum(
    "foxglove.NumericType", "UNKNOWN", "UINT8", "INT8", "UINT16", "INT16", "UINT32", "INT32", "FLOAT32", "FLOAT64")})
JOINT = _obj("foxglove.JointState", {"name": STR, "position": NUM, "velocity": NUM, "acceleration": NUM,
                                     "effort": NUM}, optional=("position", "velocity", "acceleration", "effort"))
LOG_LEVEL = _enum("foxglove.LogLevel", "UNKNOWN", "DEBUG", "INFO", "WARNING", "ERROR", "FATAL")

SCHEMAS: dict[str, dict] = {s["title"]: s for s in [
    _obj("foxglove.CompressedImage", {"timestamp": TIME, "frame_id": STR, "data": BYTES, "format": STR}),
    _obj("foxglove.ImageAnnotations", {"circles": _arr(CIRCLE), "points": _arr(POINTS), "texts": _arr(TEXT),
                                       "metadata": _arr(KEY_VALUE)}, optional=("metadata",)),
    _obj("foxglove.SceneUpdate", {"deletions": _arr(DELETION), "entities": _arr(ENTITY)}),
    _obj("foxglove.FrameTransforms", {"transforms": _arr(TRANSFORM)}),
    _obj("foxglove.Grid", {"timestamp": TIME, "frame_id": STR, "pose": POSE, "column_count": UINT,
                           "cell_size": VECTOR2, "row_stride": UINT, "cell_stride": UINT, "fields": _arr(FIELD),
                           "data": BYTES}),
    _obj("foxglove.JointStates", {"timestamp": TIME, "joints": _arr(JOINT)}),
    _obj("foxglove.Log", {"timestamp": TIME, "level": LOG_LEVEL, "message": STR, "name": STR, "file": STR,
                          "line": UINT}),
]}
LOG_LEVELS = {n["title"]: n["const"] for n in LOG_LEVEL["oneOf"]}
NUMERIC = {"UINT8": 1, "FLOAT32": 7}
POINTS_LINE_LIST, POINTS_LINE_STRIP = 4, 3
LINE_STRIP, LINE_LOOP, LINE_LIST = 0, 1, 2


# ------------------------------------------------------------ message parts
def time(ns: int) -> dict:
    return {"sec": int(ns // 1_000_000_000), "nsec": int(ns % 1_000_000_000)}


def color(r: float, g: float, b: float, a: float = 1.0) -> dict:
    return {"r": float(r), "g": float(g), "b": float(b), "a": float(a)}


def b64(data: bytes) -> str:
    return base64.b64encode(data).decode("ascii")


def quaternion(R) -> dict:
    """The unit quaternion (w >= 0) of a 3x3 rotation matrix, by Shepperd's method (stable for every rotation).

    Plain floats: a call per tick and frame, where numpy's per-call cost would dominate.
    """
    m = [[float(v) for v in row[:3]] for row in (R.tolist() if hasattr(R, "tolist") else R)[:3]]
    t = m[0][0] + m[1][1] + m[2][2]
    if t > 0:
        s = 2.0 * math.sqrt(t + 1.0)
        w, x, y, z = 0.25 * s, (m[2][1] - m[1][2]) / s, (m[0][2] - m[2][0]) / s, (m[1][0] - m[0][1]) / s
    else:
        i = max(range(3), key=lambda k: m[k][k])
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(max(1.0 + m[i][i] - m[j][j] - m[k][k], 1e-12))
        q = [0.0, 0.0, 0.0]
        q[i] = 0.25 * s
        q[j] = (m[j][i] + m[i][j]) / s
        q[k] = (m[k][i] + m[i][k]) / s
        w = (m[k][j] - m[j][k]) / s
        x, y, z = q
    n = math.sqrt(w * w + x * x + y * y + z * z) or 1.0
    if w < 0:
        n = -n
    return {"x": x / n, "y": y / n, "z": z / n, "w": w / n}


def yaw_quaternion(yaw: float) -> dict:
    return {"x": 0.0, "y": 0.0, "z": math.sin(yaw / 2), "w": math.cos(yaw / 2)}


def pose(x: float, y: float, z: float, q: dict | None = None) -> dict:
    return {"position": {"x": float(x), "y": float(y), "z": float(z)},
            "orientation": q or {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}


def transform(ns: int, parent: str, child: str, T) -> dict:
    rows = T.tolist() if hasattr(T, "tolist") else T
    return {"timestamp": time(ns), "parent_frame_id": parent, "child_frame_id": child,
            "translation": {"x": float(rows[0][3]), "y": float(rows[1][3]), "z": float(rows[2][3])},
            "rotation": quaternion(rows)}


def entity(ns: int, frame: str, id: str, **primitives: list) -> dict:
    """A SceneEntity with every primitive list present (Foxglove's schema requires them all)."""
    out: dict[str, Any] = {"timestamp": time(ns), "frame_id": frame, "id": id, "lifetime": {"sec": 0, "nsec": 0},
                           "frame_locked": False, "metadata": []}
    for kind in ("arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models"):
        out[kind] = primitives.get(kind, [])
    return out


def line(points: list, rgba: dict, thickness: float, kind: int = LINE_LIST) -> dict:
    return {"type": kind, "pose": pose(0, 0, 0), "thickness": thickness, "scale_invariant": False,
            "points": [{"x": float(p[0]), "y": float(p[1]), "z": float(p[2])} for p in points],
            "color": rgba, "colors": [], "indices": []}


def text3(x: float, y: float, z: float, text: str, rgba: dict, size: float = 0.015) -> dict:
    return {"pose": pose(x, y, z), "billboard": True, "font_size": size, "scale_invariant": False,
            "color": rgba, "text": text}


def points2(ns: int, points: list, rgba: dict, thickness: float, kind: int = POINTS_LINE_LIST) -> dict:
    return {"timestamp": time(ns), "type": kind, "points": [{"x": float(u), "y": float(v)} for u, v in points],
            "outline_color": rgba, "outline_colors": [], "fill_color": color(0, 0, 0, 0), "thickness": thickness}


def circle2(ns: int, u: float, v: float, diameter: float, rgba: dict, thickness: float = 2.0) -> dict:
    return {"timestamp": time(ns), "position": {"x": float(u), "y": float(v)}, "diameter": float(diameter),
            "thickness": thickness, "fill_color": color(0, 0, 0, 0), "outline_color": rgba}


def text2(ns: int, u: float, v: float, text: str, rgba: dict, size: float = 14.0) -> dict:
    return {"timestamp": time(ns), "position": {"x": float(u), "y": float(v)}, "text": text, "font_size": size,
            "text_color": rgba, "background_color": color(0, 0, 0, 0.5)}
