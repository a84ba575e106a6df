"""The tick log: JSON Lines, one record per tick, flushed as it is written.

::

    {"type": "header", "format": "ironing-ticklog/1", "tree": "trees/demo.yaml", "main": "main",
     "nodes": [{"path": "main", "name": "main", "class": "sequence", "parent": null, "node": "main",
                "type": "sequence"}, ...], "meta": {...}}
    {"type": "tick", "tick": 1, "time": 0.0, "status": "RUNNING", "visited": ["main/init", ...],
     "changes": [{"path": "main/init", "from": "INVALID", "to": "SUCCESS", "msg": ""}, ...],
     "writes": [{"key": "/n", "by": "main/init", "old": null, "new": 2}],
     "errors": [{"path": "main/scan/capture", "phase": "update", "error": "DeviceTimeout: camera: ..."}]}
    {"type": "halt", ...same fields..., "tick": 0}
    {"type": "end", "outcome": "SUCCESS", "exit_code": 0, "ticks": 34, "time": 3.3}

``nodes`` lists every py_trees behaviour in tree order (parents first), so the
tree can be redrawn without the YAML; ``node`` is the YAML node path a
behaviour stands for to its parent (null for wrapped inner parts and
wrappers). Values that are not JSON (arrays, dataclasses) are summarised.
Because each line is flushed, a crash leaves every finished tick readable;
:func:`read_log` skips a torn last line.
"""

from __future__ import annotations

import dataclasses
import enum
import json
import math
from pathlib import Path
from typing import Any, IO

import numpy as np

from drivers.yamlsource import ConfigError, Problem

from .builder import BuiltTree
from .ticker import TickRecord

FORMAT = "ironing-ticklog/1"


def jsonable(value: Any, depth: int = 0) -> Any:
    """A JSON-safe rendering of ``value`` (large or foreign objects summarised)."""
    if value is None or isinstance(value, (bool, int, str)):
        return value if not isinstance(value, str) or len(value) <= 2000 else value[:2000] + "..."
    if isinstance(value, float):
        return value if math.isfinite(value) else str(value)
    if isinstance(value, enum.Enum):
        return value.name
    if isinstance(value, np.generic):
        return jsonable(value.item(), depth)
    if isinstance(value, np.ndarray):
        if value.size <= 16 and depth < 4:
            return jsonable(value.tolist(), depth + 1)
        summary: dict[str, Any] = {"ndarray": list(value.shape), "dtype": str(value.dtype)}
        if value.size and np.issubdtype(value.dtype, np.number):
            summary.update(min=float(np.nanmin(value)), max=float(np.nanmax(value)))
        return summary
    if depth >= 4:
        return {"repr": _short_repr(value)}
    if isinstance(value, (list, tuple, set, frozenset)):
        items = list(value)
        out = [jsonable(v, depth + 1) for v in items[:50]]
        if len(items) > 50:
            out.append(f"... {len(items) - 50} more")
        return out
    if isinstance(value, dict):
        return {str(k): jsonable(v, depth + 1) for k, v in list(value.items())[:100]}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        out = {"type": type(value).__name__}
        for f in dataclasses.fields(value)[:30]:
            out[f.name] = jsonable(getattr(value, f.name, None), depth + 1)
        return out
    return {"repr": _short_repr(value)}


def _short_repr(value: Any, limit: int = 200) -> str:
    try:
        text = repr(value)
    except Exception as e:  # a broken __repr__ must not break the log
        text = f"<{type(value).__name__}: repr failed: {e}>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _class_kind(b: Any) -> str:
    import py_trees
    if isinstance(b, py_trees.composites.Sequence):
        return "sequence"
    if isinstance(b, py_trees.composites.Selector):
        return "selector"
    if isinstance(b, py_trees.composites.Parallel):
        return "parallel"
    if isinstance(b, py_trees.decorators.Decorator):
        return "decorator"
    return "behaviour"


def tree_nodes(built: BuiltTree) -> list[dict]:
    """The header's node list: every behaviour, parents first."""
    display = {id(n.outer): n for n in built.nodes}
    out = []

    def walk(b: Any) -> None:
        info = display.get(id(b))
        out.append({"path": built.path_of(b), "name": b.name, "class": _class_kind(b),
                    "parent": built.path_of(b.parent) if b.parent is not None and b is not built.root else None,
                    "node": info.path if info is not None else None,
                    "type": info.type if info is not None else type(b).__name__,
                    "trivial": info.trivial if info is not None else True})
        for child in b.children:
            walk(child)

    walk(built.root)
    return out


def yaml_nodes(built: BuiltTree) -> list[dict]:
    """The header's YAML node list: path, type, YAML parent, the behaviour its parent ticks and its parts."""
    return [{"path": n.path, "type": n.type, "parent": n.parent, "outer": built.path_of(n.outer),
             "parts": [built.path_of(n.inner)] + [built.path_of(w) for w in n.wrappers], "trivial": n.trivial}
            for n in built.nodes]


def record_json(record: TickRecord, built: BuiltTree) -> dict:
    return {
        "type": record.event, "tick": record.tick, "time": round(record.time, 9), "status": record.status.name,
        "visited": [built.path_of(b) for b in record.visited_nodes],
        "changes": [{"path": c.path, "from": c.old.name, "to": c.new.name, "msg": c.message} for c in record.changes],
        "writes": [{"key": w["key"], "by": w["by"], "op": w["op"], "old": jsonable(w["old"]),
                    "new": jsonable(w["new"])} for w in record.writes],
        "errors": record.errors,
    }


class TickLog:
    """Writes a tick log; every line is flushed at once."""

    def __init__(self, path: str | Path, built: BuiltTree, meta: dict | None = None):
        self.path = Path(path)
        if self.path.parent and not self.path.parent.exists():
            self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file: IO[str] | None = self.path.open("w", encoding="utf-8")
        self.built = built
        self._write({"type": "header", "format": FORMAT, "tree": built.document.path, "main": built.document.main,
                     "nodes": tree_nodes(built), "yaml": yaml_nodes(built), "meta": jsonable(meta or {})})

    def _write(self, data: dict) -> None:
        if self._file is None:
            return
        self._file.write(json.dumps(data, separators=(",", ":"), default=lambda v: jsonable(v)) + "\n")
        self._file.flush()

    def write(self, record: TickRecord) -> None:
        self._write(record_json(record, self.built))

    def close(self, end: dict | None = None) -> None:
        if self._file is None:
            return
        if end is not None:
            self._write({"type": "end", **jsonable(end)})
        self._file.close()
        self._file = None


def _tree_problem(entries, fields: dict[str, type], what: str) -> str | None:
    """Entries with ``fields``, unique paths, parents listed before their children, one root first."""
    if not isinstance(entries, list) or not entries:
        return f"{what} must be a non-empty list"
    seen: set = set()
    for n, entry in enumerate(entries):
        if not isinstance(entry, dict) or not all(isinstance(entry.get(k), t) for k, t in fields.items()):
            return f"{what} must be objects with {', '.join(fields)} and parent"
        parent = entry.get("parent")
        if parent is not None and not isinstance(parent, str):
            return f"{what}: a parent is a path or null"
        if (n == 0) != (parent is None) or (parent is not None and parent not in seen):
            return f"{what}: the root comes first, and every parent before its children"
        if entry["path"] in seen:
            return f"{what}: path {entry['path']!r} twice"
        seen.add(entry["path"])
    return None


def _header_problem(data: dict) -> str | None:
    problem = _tree_problem(data.get("nodes"), {"path": str, "name": str, "class": str}, "nodes")
    if problem or "yaml" not in data:
        return problem
    problem = _tree_problem(data["yaml"], {"path": str, "type": str, "outer": str, "parts": list}, "yaml")
    if problem:
        return problem
    if not all(isinstance(p, str) for e in data["yaml"] for p in e["parts"]):
        return "yaml: parts must be lists of paths"
    return None


def _record_problem(data: dict) -> str | None:
    """What is wrong with a tick/halt record, or None."""
    if not isinstance(data.get("tick"), int) or not isinstance(data.get("time"), (int, float)):
        return "tick and time must be numbers"
    if data.get("status") not in ("INVALID", "RUNNING", "SUCCESS", "FAILURE"):
        return f"unknown status {data.get('status')!r}"
    statuses = ("INVALID", "RUNNING", "SUCCESS", "FAILURE")
    for c in data.get("changes", None) if isinstance(data.get("changes"), list) else [None]:
        if not isinstance(c, dict) or not isinstance(c.get("path"), str) or c.get("to") not in statuses \
                or c.get("from") not in statuses or not isinstance(c.get("msg", ""), str):
            return "changes must be {path, from, to, msg} objects"
    for w in data.get("writes", None) if isinstance(data.get("writes"), list) else [None]:
        if not isinstance(w, dict) or not isinstance(w.get("key"), str) or "new" not in w \
                or not isinstance(w.get("by", ""), str):
            return "writes must be {key, by, old, new} objects"
    if not isinstance(data.get("errors", []), list) or not isinstance(data.get("visited", []), list):
        return "errors and visited must be lists"
    if not all(isinstance(e, dict) and isinstance(e.get("path"), str) and isinstance(e.get("error"), str)
               for e in data.get("errors", [])):
        return "errors must be {path, error} objects"
    return None


@dataclasses.dataclass
class LogData:
    header: dict
    records: list[dict]  # tick and halt records, in order
    end: dict | None  # None if the run did not finish (a crash)
    torn: bool = False  # the last line was cut off


def read_log(path: str | Path) -> LogData:
    """Read a tick log; ConfigError (``file:line: message``) if it is not one."""
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except FileNotFoundError:
        raise ConfigError([Problem(str(path), 0, 0, "", "no such file")]) from None
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError([Problem(str(path), 0, 0, "", f"cannot read: {e}")]) from None
    header = None
    records: list[dict] = []
    end = None
    torn = False
    for i, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            data = json.loads(line)
        except json.JSONDecodeError as e:
            if i == len(lines):
                torn = True  # a crash while writing the last line
                break
            raise ConfigError([Problem(str(path), i, e.colno, "", f"not a tick log line: {e.msg}")]) from None
        if not isinstance(data, dict):
            raise ConfigError([Problem(str(path), i, 1, "", "not a tick log line: expected a JSON object")])
        kind = data.get("type")
        if header is None:
            if kind != "header" or data.get("format") != FORMAT:
                raise ConfigError([Problem(str(path), i, 1, "", f"not a tick log: the first line is not a "
                                                                f"{FORMAT} header")])
            problem = _header_problem(data)
            if problem:
                raise ConfigError([Problem(str(path), i, 1, "", f"malformed header: {problem}")])
            header = data
        elif kind in ("tick", "halt"):
            problem = _record_problem(data)
            if problem:
                raise ConfigError([Problem(str(path), i, 1, "", f"malformed {kind} record: {problem}")])
            records.append(data)
        elif kind == "end":
            if not isinstance(data.get("outcome"), str) or not isinstance(data.get("ticks"), int):
                raise ConfigError([Problem(str(path), i, 1, "", "malformed end record: needs outcome and ticks")])
            end = data
        else:
            raise ConfigError([Problem(str(path), i, 1, "", f"unknown record type {kind!r}")])
    if header is None:
        raise ConfigError([Problem(str(path), 0, 0, "", "empty tick log")])
    return LogData(header, records, end, torn)
