"""Reading a YAML file of perception's own (scan.yaml, analysis configs) with the line of every key."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml


class YamlDoc:
    """A parsed YAML file with the line of every key path, for messages like ``scan.yaml:12:5: key: msg``.

    Errors are raised as ``error_class(where, message)`` (a :class:`~perception.errors.PerceptionError`);
    ``missing`` is the message for a file that does not exist. Perception may not import
    ``drivers.yamlsource``, hence this small reader of its own.
    """

    def __init__(self, path: Path, error_class: type, missing: str = "missing"):
        self.path = path
        self.error_class = error_class
        try:
            text = path.read_text()
        except FileNotFoundError:
            raise error_class(path, missing) from None
        except (OSError, UnicodeDecodeError) as e:
            raise error_class(path, f"cannot read: {e}") from None
        try:
            node = yaml.compose(text, Loader=yaml.SafeLoader)
        except yaml.YAMLError as e:
            mark = getattr(e, "problem_mark", None)
            where = f"{path}:{mark.line + 1}:{mark.column + 1}" if mark else str(path)
            raise error_class(where, f"invalid YAML: {getattr(e, 'problem', e)}") from None
        self.marks: dict = {}
        self.data = self._build(node, ()) if node is not None else None

    def _build(self, node, path):
        self.marks[path] = (node.start_mark.line + 1, node.start_mark.column + 1)
        if isinstance(node, yaml.MappingNode):
            out = {}
            for k, v in node.value:
                out[str(k.value)] = self._build(v, path + (str(k.value),))
                # a key's own position says more than its value's ("unknown setting" points at the key)
                self.marks[path + (str(k.value),)] = (k.start_mark.line + 1, k.start_mark.column + 1)
            return out
        if isinstance(node, yaml.SequenceNode):
            return [self._build(v, path + (i,)) for i, v in enumerate(node.value)]
        return scalar_value(node)

    def error(self, path: tuple, message: str) -> Exception:
        p = tuple(path)
        while p and p not in self.marks:
            p = p[:-1]
        line, col = self.marks.get(p, (0, 0))
        key = ""
        for part in path:
            key += f"[{part}]" if isinstance(part, int) else ("." if key else "") + str(part)
        where = f"{self.path}:{line}:{col}" if line else str(self.path)
        return self.error_class(where, f"{key}: {message}" if key else message)

    def get(self, path: tuple, kind=None, required=True) -> Any:
        """The value at ``path``; the error class (with the line) when missing or not of ``kind``.

        With ``required=False`` a missing value is None instead of an error.
        """
        cur = self.data
        for i, part in enumerate(path):
            container_ok = isinstance(cur, list) if isinstance(part, int) else isinstance(cur, dict)
            if not container_ok:
                raise self.error(path[:i], "expected a list" if isinstance(part, int) else "expected a mapping")
            present = part < len(cur) if isinstance(part, int) else part in cur
            if not present:
                if not required:
                    return None
                raise self.error(path[:i], "missing entry" if isinstance(part, int) else f"missing key '{part}'")
            cur = cur[part]
        if kind is not None:
            numeric = kind in (float, (int, float))
            if not isinstance(cur, kind) or (numeric and isinstance(cur, bool)):
                raise self.error(path, f"expected {kind_name(kind)}, got {type(cur).__name__}")
        return cur


def kind_name(kind) -> str:
    names = {dict: "a mapping", list: "a list", str: "a string", float: "a number", (int, float): "a number"}
    return names.get(kind, str(kind))


def scalar_value(node):
    """The value PyYAML's safe loader gives a scalar node (int, float, bool, str, None)."""
    loader = yaml.SafeLoader("")
    try:
        return loader.construct_object(node, deep=True)
    except yaml.YAMLError:
        return node.value
    finally:
        loader.dispose()
