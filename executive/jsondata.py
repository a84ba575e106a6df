"""Any value a behaviour writes, as structured JSON: what the tick log, the report and the live view store.

:func:`jsonable` never falls back to a Python repr. The rules, in order:

- ``None``, booleans, integers and strings are themselves; a float is itself,
  or ``"nan"`` / ``"inf"`` / ``"-inf"`` when it is not finite;
- an enum is its name, a numpy scalar its Python value, a path its text;
- a numpy array of at most :data:`ARRAY_LIMIT` elements is a nested list (a
  4x4 pose stays a matrix); a larger one is summarised as
  ``{"ndarray": shape, "dtype": ..., "min": ..., "max": ...}``;
- an object with a ``to_json()`` or ``as_dict()`` method is what that method
  returns (an analysis is its ``ironing-analysis/1`` document, a plan its
  report form), with ``"type": ClassName`` added when the mapping says
  neither ``type`` nor ``format``;
- a dataclass is ``{"type": ClassName, field: value, ...}``;
- lists, tuples and sets are lists; mappings are objects with string keys;
- any other object is ``{"type": "module.Class"}`` plus those of its public
  attributes that are numbers, strings, booleans or None (a driver written to
  the blackboard must not drag the whole rig into a log line).

Values are rendered whole (no depth limit, no cut strings); a reference
cycle is rendered as ``{"cycle": "ClassName"}``.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from pathlib import PurePath
from typing import Any

import numpy as np

ARRAY_LIMIT = 64  # elements: a 4x4 pose, a few points; larger arrays are summarised


def jsonable(value: Any) -> Any:
    """The JSON rendering of ``value`` (see the module doc)."""
    return _render(value, set())


def _render(value: Any, active: set[int]) -> Any:
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else str(value)
    if isinstance(value, enum.Enum):
        return value.name
    if isinstance(value, np.generic):
        return _render(value.item(), active)
    if isinstance(value, PurePath):
        return str(value)
    if isinstance(value, np.ndarray):
        return _array(value, active)
    if isinstance(value, type):
        return {"type": "class", "name": f"{value.__module__}.{value.__qualname__}"}
    key = id(value)
    if key in active:
        return {"cycle": type(value).__name__}
    active.add(key)
    try:
        return _container(value, active)
    finally:
        active.discard(key)


def _array(value: np.ndarray, active: set[int]) -> Any:
    if value.size <= ARRAY_LIMIT and value.dtype.kind in "biufcUS?":
        return _render(value.tolist(), active)
    summary: dict[str, Any] = {"ndarray": list(value.shape), "dtype": str(value.dtype)}
    if value.size and value.dtype.kind in "biuf":
        finite = value[np.isfinite(value)] if value.dtype.kind == "f" else value
        if finite.size:
            summary.update(min=_render(finite.min(), active), max=_render(finite.max(), active))
    return summary


def _container(value: Any, active: set[int]) -> Any:
    if isinstance(value, (list, tuple, set, frozenset)):
        items = sorted(value, key=repr) if isinstance(value, (set, frozenset)) else value
        return [_render(v, active) for v in items]
    if isinstance(value, dict):
        return {str(k) if not isinstance(k, enum.Enum) else k.name: _render(v, active) for k, v in value.items()}
    for method in ("to_json", "as_dict"):
        fn = getattr(value, method, None)
        if callable(fn):
            try:
                data = fn()
            except TypeError:  # a method of that name that wants arguments: not this protocol
                continue
            out = _render(data, active)
            if isinstance(out, dict) and "type" not in out and "format" not in out:
                out = {"type": type(value).__name__, **out}
            return out
    if dataclasses.is_dataclass(value):
        out = {"type": type(value).__name__}
        for f in dataclasses.fields(value):
            out[f.name] = _render(getattr(value, f.name, None), active)
        return out
    out = {"type": f"{type(value).__module__}.{type(value).__qualname__}"}
    attrs = getattr(value, "__dict__", None)
    if isinstance(attrs, dict):
        for k, v in attrs.items():
            if not k.startswith("_") and (v is None or isinstance(v, (bool, int, float, str, enum.Enum))):
                out[k] = _render(v, active)
    return out
