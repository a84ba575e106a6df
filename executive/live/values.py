"""Blackboard values as the page shows them: a one-line preview (the whole value is :func:`executive.jsondata.jsonable`).

Arrays are summarised by dtype, shape and range, lists of one kind of object
by their count, objects by their scalar fields; the rest is its JSON on one
line. Nothing here raises: a value that cannot be looked at says so.
"""

from __future__ import annotations

import dataclasses
import json
from typing import Any

import numpy as np

from ..jsondata import jsonable

PREVIEW = 140  # characters of a value's one-line preview


def preview(value: Any) -> str:
    """One line saying what the value is, at most :data:`PREVIEW` characters."""
    try:
        text = _preview(value)
    except Exception as e:  # a value that cannot be looked at must not stop the view
        text = f"<{type(value).__name__}: {type(e).__name__}>"
    return text if len(text) <= PREVIEW else text[: PREVIEW - 3] + "..."


def _preview(value: Any) -> str:
    if value is None or isinstance(value, (bool, int, float, str)):
        return json.dumps(value)
    if isinstance(value, np.ndarray):
        return _array(value)
    if isinstance(value, np.generic):
        return json.dumps(value.item())
    if isinstance(value, (list, tuple)):
        if not value:
            return "[]"
        kinds = {type(v).__name__ for v in value}
        if len(kinds) == 1 and not isinstance(value[0], (bool, int, float, str, type(None))):
            return f"{len(value)} x {kinds.pop()}"
        return _json_line(value)
    if isinstance(value, dict):
        return _json_line(value)
    name = type(value).__name__
    fields = _fields(value)
    return f"{name}({fields})" if fields else name


def _array(a: np.ndarray) -> str:
    text = f"array {a.dtype} {tuple(a.shape)}"
    if a.size and np.issubdtype(a.dtype, np.number):
        with np.errstate(all="ignore"):
            text += f" {float(np.nanmin(a)):.4g}..{float(np.nanmax(a)):.4g}"
    return text


def _json_line(value: Any) -> str:
    return json.dumps(jsonable(value), separators=(", ", ": "), default=str)


def _fields(value: Any) -> str:
    """``name=short`` for the scalar fields and the sizes of the list fields of a dataclass-like object."""
    if dataclasses.is_dataclass(value):
        items = [(f.name, getattr(value, f.name, None)) for f in dataclasses.fields(value)]
    else:
        items = [(k, v) for k, v in vars(value).items() if not k.startswith("_")] if hasattr(value, "__dict__") else []
    parts = []
    for name, v in items[:12]:
        if isinstance(v, (bool, int, str)) or v is None:
            parts.append(f"{name}={json.dumps(v)}")
        elif isinstance(v, float):
            parts.append(f"{name}={v:.4g}")
        elif isinstance(v, (list, tuple)):
            parts.append(f"{name}=[{len(v)}]")
    return ", ".join(parts)
