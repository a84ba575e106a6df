"""YAML files whose errors point at a line.

:func:`load` returns plain Python data and a :class:`Locator` that maps a key
path (``("devices", "mount", "params", "node_ids", 0)``) to the (line, column)
where it stands, so that every validator can report
``file:line:col: path: message``. Duplicate mapping keys, which PyYAML
accepts silently, are reported as problems. The executive's tree loader, the
hardware profile and the scenario loader all read YAML through here.

Bounds, so that no file can make a reader spin or run out of memory: YAML
aliases (``*name``, which other writers such as PyYAML's dump use for shared
values) are expanded only up to :data:`MAX_NODES` values in all (a few lines
of anchors can expand to billions of nodes: such a file is refused at the
alias that crosses the bound), nesting deeper than :data:`MAX_DEPTH` is
refused at the line where it goes too deep, and a file larger than
:data:`MAX_BYTES` is not read.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

import yaml

PathKey = tuple  # tuple of str | int
MAX_DEPTH = 64  # nested mappings and sequences; the deepest file here has 12
MAX_NODES = 200_000  # values once aliases are expanded; the largest file here has a few thousand
MAX_BYTES = 4 * 1024 * 1024  # the largest file here is a few kB


@dataclass(frozen=True)
class Problem:
    file: str
    line: int  # 1-based; 0 when unknown
    col: int  # 1-based; 0 when unknown
    path: str  # "devices.mount.params" or "" for the whole file
    message: str

    def __str__(self) -> str:
        where = f"{self.file}:{self.line}:{self.col}" if self.line else self.file
        return f"{where}: {self.path}: {self.message}" if self.path else f"{where}: {self.message}"


class ConfigError(Exception):
    """One or more problems in a configuration file; ``str()`` lists them one per line."""

    def __init__(self, problems: Iterable[Problem]):
        self.problems = list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))


def format_path(path: PathKey) -> str:
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


@dataclass
class Locator:
    file: str
    marks: dict = field(default_factory=dict)  # path tuple -> (line, col), 1-based

    def where(self, path: PathKey) -> tuple[int, int]:
        """Line and column of ``path``, or of its nearest ancestor that has one."""
        path = tuple(path)
        while path not in self.marks and path:
            path = path[:-1]
        return self.marks.get(path, (0, 0))

    def problem(self, path: PathKey, message: str) -> Problem:
        line, col = self.where(path)
        return Problem(self.file, line, col, format_path(path), message)


def _build(node: yaml.Node, path: tuple, marks: dict, problems: list, file: str) -> Any:
    marks[path] = (node.start_mark.line + 1, node.start_mark.column + 1)
    if isinstance(node, yaml.MappingNode):
        out: dict = {}
        for key_node, value_node in node.value:
            # a non-scalar key (legal YAML, never meaningful here) is kept as its text
            key = _scalar(key_node) if isinstance(key_node, yaml.ScalarNode) else str(key_node.value)
            if key in out:
                problems.append(Problem(file, key_node.start_mark.line + 1, key_node.start_mark.column + 1,
                                        format_path(path + (key,)), "duplicate key"))
            out[key] = _build(value_node, path + (key,), marks, problems, file)
            # a key's own position is more useful than its value's for "unknown key" messages
            marks[path + (key,)] = (key_node.start_mark.line + 1, key_node.start_mark.column + 1)
        return out
    if isinstance(node, yaml.SequenceNode):
        return [_build(v, path + (i,), marks, problems, file) for i, v in enumerate(node.value)]
    return _scalar(node)


# YAML 1.2 reads 1e-3 as a number; PyYAML (YAML 1.1) wants a dot (1.0e-3) and gives the string '1e-3'
_EXPONENT_FLOAT = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+$")


def _scalar(node: yaml.ScalarNode) -> Any:
    if node.tag == "tag:yaml.org,2002:str" and node.style is None and _EXPONENT_FLOAT.match(node.value):
        return float(node.value)  # a plain (unquoted) 1e-3 is the number a user means
    loader = yaml.SafeLoader("")
    try:
        return loader.construct_object(node, deep=True)
    finally:
        loader.dispose()


def _code(character: int | str) -> int:
    return character if isinstance(character, int) else ord(character)


def _bounds_problem(text: str, file: str) -> Problem | None:
    """The first place where the file would grow past :data:`MAX_NODES` once its aliases are expanded, or nest
    deeper than :data:`MAX_DEPTH`, from the parser's events (iterative: no recursion, no expansion)."""
    depth = 0
    total = 0
    sizes: dict[str, int] = {}  # anchor -> the number of nodes its value expands to
    open_: list[list] = []  # per open collection: [expanded nodes so far, its anchor]
    for event in yaml.parse(text, Loader=yaml.SafeLoader):
        mark = event.start_mark
        grown = 0
        if isinstance(event, yaml.AliasEvent):
            grown = sizes.get(event.anchor, 1)
        elif isinstance(event, yaml.ScalarEvent):
            grown = 1
            if event.anchor:
                sizes[event.anchor] = 1
        elif isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
            depth += 1
            if depth > MAX_DEPTH:
                return Problem(file, mark.line + 1, mark.column + 1, "",
                               f"nested more than {MAX_DEPTH} levels deep")
            open_.append([1, event.anchor])
            total += 1
            continue
        elif isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
            depth -= 1
            size, anchor = open_.pop()
            if anchor:
                sizes[anchor] = size
            if open_:
                open_[-1][0] += size
            continue
        if not grown:
            continue
        total += grown
        if open_:
            open_[-1][0] += grown
        if total > MAX_NODES:
            what = f"YAML alias *{event.anchor}" if isinstance(event, yaml.AliasEvent) else "this value"
            return Problem(file, mark.line + 1, mark.column + 1, "",
                           f"{what} makes the file expand to more than {MAX_NODES} values "
                           "(aliases that multiply: write the values out)")
    return None


def loads(text: str, file: str = "<string>") -> tuple[Any, Locator]:
    """Parse YAML text; raise ConfigError (with the parser's line) on malformed YAML, duplicate keys,
    aliases that expand without bound or too deep a nesting."""
    try:
        bounds = _bounds_problem(text, file)
        if bounds is not None:
            raise ConfigError([bounds])
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (0, 0)
        raise ConfigError([Problem(file, line, col, "", f"malformed YAML: {e.problem or e}")]) from None
    except yaml.reader.ReaderError as e:  # a control character: its message has no mark, only a position
        before = text[: e.position]
        line, col = before.count("\n") + 1, e.position - (before.rfind("\n") + 1) + 1
        raise ConfigError([Problem(file, line, col, "", f"malformed YAML: control character "
                                                        f"U+{_code(e.character):04X} (a binary file?)")]) from None
    except yaml.YAMLError as e:
        one_line = " ".join(str(e).split())
        raise ConfigError([Problem(file, 0, 0, "", f"malformed YAML: {one_line}")]) from None
    locator = Locator(file)
    if node is None:
        return None, locator
    problems: list[Problem] = []
    data = _build(node, (), locator.marks, problems, file)
    if problems:
        raise ConfigError(problems)
    return data, locator


def load(path: str | Path) -> tuple[Any, Locator]:
    """Read and parse a YAML file; a missing or unreadable file is a ConfigError naming it."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_BYTES:
            raise ConfigError([Problem(str(path), 0, 0, "", f"{size} bytes: larger than the {MAX_BYTES} bytes a "
                                                            "configuration file may have")])
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError([Problem(str(path), 0, 0, "", "no such file")]) from None
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError([Problem(str(path), 0, 0, "", f"cannot read: {e}")]) from None
    return loads(text, str(path))
