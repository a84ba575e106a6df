"""Structured conditions on the blackboard: ``{key, op, value}``, combined with ``all`` / ``any`` / ``not``.

Never ``eval``: a condition is data, checked when the tree is loaded and
evaluated by a fixed table of operators.

- ``key``: a blackboard key in the node's scope (``wrinkles``), in the root
  scope (``@estop``), optionally followed by attributes or mapping items
  (``analysis.count``).
- ``op``: ``==`` ``!=`` ``<`` ``<=`` ``>`` ``>=`` ``in`` ``not_in`` (with a
  ``value``), or ``exists`` ``missing`` ``truthy`` ``falsy`` (without one).
- ``{all: [...]}``, ``{any: [...]}``, ``{not: {...}}`` combine conditions.

A key that is not set makes every comparison false (``missing`` true); so
does a comparison between values that cannot be compared (``"a" < 1``): the
reason shows in the node's feedback message instead of an exception.
"""

from __future__ import annotations

import operator
import re
from dataclasses import dataclass
from typing import Any, Callable

from drivers.yamlsource import Locator, Problem

KEY_RE = re.compile(r"^(@)?([A-Za-z_][A-Za-z0-9_]*)((?:\.[A-Za-z_][A-Za-z0-9_]*)*)$")

BINARY: dict[str, Callable[[Any, Any], bool]] = {
    "==": operator.eq, "!=": operator.ne, "<": operator.lt, "<=": operator.le, ">": operator.gt, ">=": operator.ge,
    "in": lambda a, b: a in b, "not_in": lambda a, b: a not in b,
}
UNARY = ("exists", "missing", "truthy", "falsy")
OPS = tuple(BINARY) + UNARY

_MISSING = object()


@dataclass(frozen=True)
class Compare:
    key: str  # the key name, without '@' and attributes
    root: bool  # '@key': the root scope
    attrs: tuple[str, ...]
    op: str
    value: Any = None

    def text(self) -> str:
        key = ("@" if self.root else "") + ".".join((self.key,) + self.attrs)
        return f"{key} {self.op}" if self.op in UNARY else f"{key} {self.op} {self.value!r}"


@dataclass(frozen=True)
class Combine:
    kind: str  # all | any | not
    items: tuple


Condition = Compare | Combine


def parse(data: Any, path: tuple, where: Locator, problems: list[Problem]) -> Condition | None:
    """The condition at ``path``, or None after adding its problems to ``problems``."""
    if not isinstance(data, dict):
        problems.append(where.problem(path, "a condition is a mapping {key, op, value} (or all/any/not)"))
        return None
    combiners = [k for k in ("all", "any", "not") if k in data]
    if combiners:
        kind = combiners[0]
        if len(data) != 1:
            problems.append(where.problem(path, f"'{kind}' stands alone in its mapping"))
            return None
        if kind == "not":
            inner = parse(data["not"], path + ("not",), where, problems)
            return None if inner is None else Combine("not", (inner,))
        items = data[kind]
        if not isinstance(items, list) or not items:
            problems.append(where.problem(path + (kind,), f"'{kind}' takes a non-empty list of conditions"))
            return None
        parsed = [parse(item, path + (kind, i), where, problems) for i, item in enumerate(items)]
        return None if any(p is None for p in parsed) else Combine(kind, tuple(parsed))
    ok = True
    for k in data:
        if k not in ("key", "op", "value"):
            problems.append(where.problem(path + (k,), "unknown key in a condition (key, op, value, all, any, not)"))
            ok = False
    key = data.get("key")
    match = KEY_RE.match(key) if isinstance(key, str) else None
    if "key" not in data:
        problems.append(where.problem(path, "a condition needs a key"))
        ok = False
    elif match is None:
        problems.append(where.problem(path + ("key",), f"malformed key {key!r}: expected name, @name or name.attr"))
        ok = False
    op = data.get("op")
    if op not in OPS:
        problems.append(where.problem(path + ("op",) if "op" in data else path,
                                      f"op is one of {' '.join(OPS)}" + (f", not {op!r}" if "op" in data else "")))
        ok = False
    elif op in UNARY and "value" in data:
        problems.append(where.problem(path + ("value",), f"op {op!r} takes no value"))
        ok = False
    elif op in BINARY and "value" not in data:
        problems.append(where.problem(path, f"op {op!r} needs a value"))
        ok = False
    elif op in ("in", "not_in") and not isinstance(data.get("value"), list):
        problems.append(where.problem(path + ("value",), f"op {op!r} needs a list value"))
        ok = False
    if not ok:
        return None
    root, name, attrs = match.group(1), match.group(2), match.group(3)
    return Compare(name, bool(root), tuple(a for a in attrs.split(".") if a), op, data.get("value"))


def keys(cond: Condition) -> list[Compare]:
    """Every comparison in ``cond``."""
    if isinstance(cond, Compare):
        return [cond]
    return [c for item in cond.items for c in keys(item)]


def _lookup(value: Any, attrs: tuple[str, ...]) -> Any:
    for attr in attrs:
        if isinstance(value, dict):
            value = value.get(attr, _MISSING)
        else:
            value = getattr(value, attr, _MISSING)
        if value is _MISSING:
            return _MISSING
    return value


def evaluate(cond: Condition, get: Callable[[Compare], Any]) -> tuple[bool, str]:
    """Evaluate ``cond``; ``get(compare)`` returns the value of its key or raises KeyError.

    Returns (result, a short reason for feedback messages).
    """
    if isinstance(cond, Combine):
        if cond.kind == "not":
            result, why = evaluate(cond.items[0], get)
            return (not result), f"not ({why})"
        results = [evaluate(item, get) for item in cond.items]
        combine = all if cond.kind == "all" else any
        result = combine(r for r, _ in results)
        return result, f" {cond.kind} ".join(why for _, why in results)
    try:
        value = _lookup(get(cond), cond.attrs)
    except KeyError:
        value = _MISSING
    if cond.op in UNARY:
        present = value is not _MISSING
        result = {"exists": present, "missing": not present,
                  "truthy": present and bool(value), "falsy": not present or not bool(value)}[cond.op]
        return result, f"{cond.text()}: {str(result).lower()}"
    if value is _MISSING:
        return False, f"{cond.text()}: key not set"
    try:
        result = bool(BINARY[cond.op](value, cond.value))
    except TypeError as e:
        return False, f"{cond.text()}: cannot compare {value!r} ({e})"
    return result, f"{cond.text()} (is {_short(value)}): {str(result).lower()}"


def _short(value: Any, limit: int = 40) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
