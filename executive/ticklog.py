"""The tick log: JSON Lines, one record per tick, flushed as it is written.

::

    {"type": "header", "format": "ironing-ticklog/1", "tree": "trees/demo.yaml", "main": "main",
     "nodes": [{"path": "main", "name": "main", "class": "sequence", "parent": null, "node": "main",
                "type": "sequence"}, ...], "meta": {...}}
    {"type": "tick", "tick": 1, "time": 0.0, "status": "RUNNING", "visited": ["main/init", ...],
     "changes": [{"path": "main/init", "from": "INVALID", "to": "SUCCESS", "msg": ""}, ...],
     "writes": [{"key": "/n", "by": "main/init", "op": "INITIALISED", "new": 2},
                {"key": "/passes", "by": "main/count", "op": "WRITE", "append": [{"pass": 3}]}],
     "errors": [{"path": "main/scan/capture", "phase": "update", "error": "DeviceTimeout: camera: ..."}]}
    {"type": "halt", ...same fields..., "tick": 0}
    {"type": "end", "outcome": "SUCCESS", "exit_code": 0, "ticks": 34, "time": 3.3}

``nodes`` lists every py_trees behaviour in tree order (parents first), so the
tree can be redrawn without the YAML; ``node`` is the YAML node path a
behaviour stands for to its parent (null for wrapped inner parts and
wrappers). Values are structured JSON (:mod:`executive.jsondata`: large arrays
summarised, never a repr). A write logs what changed (:class:`WriteEncoder`), so
the log grows linearly with the run. Every line follows the JSON Schema shipped
as ``executive/ironing-ticklog-1.schema.json``, which :func:`read_log` checks.
Because each line is flushed, a crash leaves every finished tick readable;
:func:`read_log` skips a torn last line.
"""

from __future__ import annotations

import dataclasses
import json
from functools import lru_cache
from pathlib import Path
from typing import Any, IO

from drivers.yamlsource import ConfigError, Problem

from .builder import BuiltTree
from .jsondata import jsonable
from .ticker import TickRecord
from py_trees.common import Status

FORMAT = "ironing-ticklog/1"
SCHEMA_PATH = Path(__file__).resolve().parent / "ironing-ticklog-1.schema.json"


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


class WriteEncoder:
    """Blackboard writes as changes: a key's value is logged whole only when it is not an extension of the last.

    Per write: ``new`` (the whole value), or ``append`` (items added to the end of
    a list whose earlier items are unchanged), or ``same: true`` (written again
    with the same value), or nothing for an ``UNSET``. A list that grows by one
    record per iteration (``@iterations``) so costs its new record, not the whole
    list again: the log grows linearly with the run. :func:`apply_write` undoes it.
    """

    def __init__(self) -> None:
        self.last: dict[str, Any] = {}

    def encode(self, w: dict) -> dict:
        entry = {"key": w["key"], "by": w["by"], "op": w["op"]}
        if w["op"] == "UNSET":
            self.last.pop(w["key"], None)
            return entry
        new = jsonable(w["new"])
        old = self.last.get(w["key"], _MISSING)
        self.last[w["key"]] = new
        if old is not _MISSING and new == old:
            entry["same"] = True
        elif isinstance(old, list) and isinstance(new, list) and len(new) > len(old) and new[:len(old)] == old:
            entry["append"] = new[len(old):]
        else:
            entry["new"] = new
        return entry


_MISSING = object()


def apply_write(storage: dict, w: dict) -> tuple[Any, Any]:
    """Apply one logged write to ``storage`` (key -> JSON value); the (old, new) values."""
    key = w["key"]
    old = storage.get(key)
    if w.get("op") == "UNSET":
        storage.pop(key, None)
        return old, None
    if "append" in w:
        new = list(old if isinstance(old, list) else []) + list(w["append"])
    elif w.get("same"):
        new = old
    else:
        new = w.get("new")
    storage[key] = new
    return old, new


class FeedbackEncoder:
    """The feedback of RUNNING behaviours that changed without a status change ("pull bump 0: grasp" ->
    "... lift"), so that a replay shows what the live run showed, not the message of the last status change."""

    def __init__(self, built: BuiltTree) -> None:
        self.built = built
        self.last: dict[str, str] = {}

    def encode(self, record: TickRecord) -> list[dict]:
        for c in record.changes:
            self.last[c.path] = c.message
        out = []
        for b in self.built.behaviours:
            if b.status is not Status.RUNNING:
                continue
            path = self.built.path_of(b)
            msg = b.feedback_message or ""
            if self.last.get(path, "") != msg:
                self.last[path] = msg
                out.append({"path": path, "msg": msg})
        return out


def record_json(record: TickRecord, built: BuiltTree, writes: WriteEncoder,
                feedback: FeedbackEncoder | None = None) -> dict:
    data = {
        "type": record.event, "tick": record.tick, "time": round(record.time, 9), "status": record.status.name,
        "visited": [built.path_of(b) for b in record.visited_nodes],
        "changes": [{"path": c.path, "from": c.old.name, "to": c.new.name, "msg": c.message} for c in record.changes],
        "writes": [writes.encode(w) for w in record.writes],
        "errors": jsonable(record.errors),
    }
    if feedback is not None:
        data["feedback"] = feedback.encode(record)
    return data


class TickLog:
    """Writes a tick log; every line is flushed at once."""

    def __init__(self, path: str | Path, built: BuiltTree, meta: dict | None = None):
        self.path = Path(path)
        if self.path.parent and not self.path.parent.exists():
            self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file: IO[str] | None = self.path.open("w", encoding="utf-8")
        self.built = built
        self.writes = WriteEncoder()
        self.feedback = FeedbackEncoder(built)
        self._write({"type": "header", "format": FORMAT, "tree": built.document.path, "main": built.document.main,
                     "nodes": tree_nodes(built), "yaml": yaml_nodes(built), "meta": jsonable(meta or {})})

    def _write(self, data: dict) -> None:
        if self._file is None:
            return
        self._file.write(json.dumps(data, separators=(",", ":"), allow_nan=False) + "\n")
        self._file.flush()

    def write(self, record: TickRecord) -> None:
        self._write(record_json(record, self.built, self.writes, self.feedback))

    def close(self, end: dict | None = None) -> None:
        if self._file is None:
            return
        if end is not None:
            self._write({"type": "end", **jsonable(end)})
        self._file.close()
        self._file = None


@lru_cache(maxsize=1)
def schema() -> dict:
    """The JSON Schema of one tick-log line (shipped as ``executive/ironing-ticklog-1.schema.json``)."""
    return json.loads(SCHEMA_PATH.read_text(encoding="utf-8"))


@lru_cache(maxsize=1)
def _validator():
    import jsonschema

    return jsonschema.Draft202012Validator(schema())


def line_problem(data: Any) -> str | None:
    """What makes ``data`` not a tick-log line (per the schema), or None."""
    validator = _validator()
    if validator.is_valid(data):
        return None
    error = max(validator.iter_errors(data), key=lambda e: len(e.absolute_path))  # the most specific
    where = "/".join(str(p) for p in error.absolute_path)
    return f"{where}: {error.message}" if where else error.message


_STATUSES = ("INVALID", "RUNNING", "SUCCESS", "FAILURE")
_OPS = ("WRITE", "INITIALISED", "UNSET")


def _record_problem(data: dict) -> str | None:
    """What the schema would refuse in a tick/halt record (checked by hand: jsonschema takes 1 ms a record)."""
    if not isinstance(data.get("tick"), int) or isinstance(data.get("tick"), bool) or data["tick"] < 0 \
            or not isinstance(data.get("time"), (int, float)):
        return "tick and time must be numbers"
    if data.get("status") not in _STATUSES:
        return f"status: {data.get('status')!r} is not one of {list(_STATUSES)}"
    changes, writes = data.get("changes"), data.get("writes")
    if not isinstance(changes, list) or not isinstance(writes, list):
        return "changes and writes must be lists"
    for n, c in enumerate(changes):
        if not isinstance(c, dict) or not isinstance(c.get("path"), str) or c.get("to") not in _STATUSES \
                or c.get("from") not in _STATUSES or not isinstance(c.get("msg", ""), str):
            return f"changes/{n}: not a {{path, from, to, msg}} object"
    for n, w in enumerate(writes):
        if not isinstance(w, dict) or not isinstance(w.get("key"), str) or w.get("op") not in _OPS \
                or not isinstance(w.get("by", ""), str) or sum(k in w for k in ("new", "append", "same")) > 1 \
                or not isinstance(w.get("append", []), list):
            return f"writes/{n}: not a {{key, by, op, new | append | same}} object"
    if not isinstance(data.get("errors", []), list) or not isinstance(data.get("visited", []), list):
        return "errors and visited must be lists"
    feedback = data.get("feedback", [])
    if not isinstance(feedback, list) or not all(isinstance(f, dict) and isinstance(f.get("path"), str)
                                                 and isinstance(f.get("msg"), str) for f in feedback):
        return "feedback must be {path, msg} objects"
    if not all(isinstance(e, dict) and isinstance(e.get("path"), str) and isinstance(e.get("error"), str)
               for e in data.get("errors", [])):
        return "errors must be {path, error} objects"
    return None


def _tree_problem(entries: list[dict], what: str) -> str | None:
    """Unique paths, parents listed before their children, one root first (what the schema cannot say)."""
    seen: set = set()
    for n, entry in enumerate(entries):
        parent = entry.get("parent")
        if (n == 0) != (parent is None) or (parent is not None and parent not in seen):
            return f"{what}: the root comes first, and every parent before its children"
        if entry["path"] in seen:
            return f"{what}: path {entry['path']!r} twice"
        seen.add(entry["path"])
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
        if header is None and (kind != "header" or data.get("format") != FORMAT):
            raise ConfigError([Problem(str(path), i, 1, "", f"not a tick log: the first line is not a "
                                                            f"{FORMAT} header")])
        # the schema for the header and the end; the records, thousands of them, by the quick check
        problem = _record_problem(data) if kind in ("tick", "halt") else line_problem(data)
        if problem is None and kind == "header":
            problem = _tree_problem(data["nodes"], "nodes") or \
                (_tree_problem(data["yaml"], "yaml") if data.get("yaml") else None)
        if problem:
            label = {"header": "header", "tick": "tick record", "halt": "halt record", "end": "end record"}
            raise ConfigError([Problem(str(path), i, 1, "", f"malformed {label.get(kind, 'line')}: {problem}")])
        if kind == "header":
            if header is not None:
                raise ConfigError([Problem(str(path), i, 1, "", "a second header")])
            header = data
        elif kind in ("tick", "halt"):
            records.append(data)
        else:
            end = data
    if header is None:
        raise ConfigError([Problem(str(path), 0, 0, "", "empty tick log")])
    return LogData(header, records, end, torn)
