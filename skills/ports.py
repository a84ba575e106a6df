"""Port declarations of skills (after BehaviorTree.CPP's ports).

A skill lists its ports in ``PORTS``; the tree loader validates a tree's
``ports:`` against them and passes each value to the skill's constructor:

- ``param``: a static value written in the YAML (type-checked, never a key);
- ``in``: a blackboard key the skill reads (``"{key}"`` remapping, ``"{@key}"``
  for the root scope), or a constant written in the YAML;
- ``out``: a blackboard key the skill writes (``"{key}"`` / ``"{@key}"`` only).

An ``in``/``out`` port the tree does not mention reads/writes the key of the
same name in the node's scope. An ``in`` port with a default reads the default
while its key is not set.
"""

from __future__ import annotations

import typing
from dataclasses import dataclass
from typing import Any

DIRECTIONS = ("in", "out", "param")


class _Required:
    """Marker: the port has no default and must be given (``param``) or set (``in``)."""

    _instance = None

    def __new__(cls):
        if cls._instance is None:
            cls._instance = super().__new__(cls)
        return cls._instance

    def __repr__(self) -> str:
        return "REQUIRED"

    def __reduce__(self):
        return "REQUIRED"


REQUIRED: Any = _Required()


@dataclass(frozen=True)
class Port:
    """One port of a skill.

    ``type`` is a Python type (``float``, ``int``, ``str``, ``bool``, ``list``,
    ``dict``, any class) or ``typing.Any``; YAML literals are checked against
    it (an ``int`` is accepted for a ``float``, a ``bool`` is never an ``int``).
    """

    name: str
    direction: str
    type: Any = typing.Any
    default: Any = REQUIRED
    doc: str = ""

    def __post_init__(self) -> None:
        if self.direction not in DIRECTIONS:
            raise ValueError(f"port {self.name!r}: direction is one of {DIRECTIONS}, not {self.direction!r}")

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    def type_name(self) -> str:
        return type_name(self.type)


@dataclass(frozen=True)
class Binding:
    """Where an ``in``/``out`` port points: an absolute blackboard key, or a constant (``in`` only)."""

    key: str | None = None
    constant: Any = REQUIRED

    @classmethod
    def const(cls, value: Any) -> "Binding":
        return cls(key=None, constant=value)

    @classmethod
    def to_key(cls, key: str) -> "Binding":
        """A binding to ``key``; a relative key is taken from the root scope (``x`` -> ``/x``)."""
        key = key.strip()
        if key.startswith("{") and key.endswith("}"):
            key = key[1:-1].lstrip("@")
        return cls(key=key if key.startswith("/") else "/" + key)

    @property
    def is_constant(self) -> bool:
        return self.key is None


# ------------------------------------------------------------- type checks
TYPE_NAMES: dict[str, Any] = {
    "any": typing.Any, "int": int, "float": float, "bool": bool, "str": str, "list": list, "dict": dict,
}


def type_name(tp: Any) -> str:
    if tp is typing.Any:
        return "any"
    if isinstance(tp, tuple):
        return " | ".join(type_name(t) for t in tp)
    return getattr(tp, "__name__", str(tp))


def literal_matches(tp: Any, value: Any) -> bool:
    """True if the YAML literal ``value`` fits a port of type ``tp``."""
    if tp is typing.Any or tp is object:
        return True
    if isinstance(tp, tuple):
        return any(literal_matches(t, value) for t in tp)
    if tp is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if tp is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if tp in (list, tuple):
        return isinstance(value, (list, tuple))
    if isinstance(tp, type):
        return isinstance(value, tp)
    return True  # a typing construct we do not check


def coerce_literal(tp: Any, value: Any) -> Any:
    """The literal as the port's type (``1`` -> ``1.0`` for a float port, lists to tuples for tuple ports)."""
    if tp is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if tp is tuple and isinstance(value, list):
        return tuple(value)
    return value
