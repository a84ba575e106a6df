"""Substituting nodes by path, after BehaviorTree.CPP's substitution rules.

A test run (or a dry run on a desk) can replace nodes of a tree without
editing it: ``ironing run TREE --substitute "main/scan/capture=Succeed"`` or a
file given to ``--substitutions``::

    format: ironing-substitutions/1
    substitute:
      main/scan/capture: Succeed                           # a bare type
      "main/*/press": {type: Wait, ports: {seconds: 0.1}}  # any node, as in a tree file

A pattern is a node path with shell wildcards (``*`` also matches ``/``); the
first pattern that matches a path wins. The replacement takes the node's
place and name, runs in the node's blackboard scope and keeps the node's
decorators (retry, timeout, hooks, ...), inside which its own apply. A
pattern that matches no node is an error (a typo would otherwise test
nothing).
"""

from __future__ import annotations

import fnmatch
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from drivers.yamlsource import ConfigError, Locator, Problem, load

from .spec import NodeSpec

FORMAT = "ironing-substitutions/1"


@dataclass
class Substitution:
    pattern: str
    node: NodeSpec
    origin: str  # where it was written, for messages
    used: int = 0

    def matches(self, path: str) -> bool:
        return fnmatch.fnmatchcase(path, self.pattern)


def _parse(entries: dict, where: Locator, at: tuple, origin_of) -> list[Substitution]:
    from .loader import _FileLoader  # the node parser, with its checks and messages

    loader = _FileLoader()
    out = []
    for pattern, value in entries.items():
        pat = at + (pattern,)
        if not isinstance(pattern, str) or not pattern.strip():
            loader.problems.append(where.problem(pat, "a substitution pattern is a node path (wildcards allowed)"))
            continue
        node_data = {"type": value} if isinstance(value, str) else value
        node = loader.parse_node(node_data, pat, where, where.file, "substitute")
        if node is not None:
            out.append(Substitution(pattern.strip(), node, origin_of(pat)))
    if loader.problems:
        raise ConfigError(loader.problems)
    return out


def load_substitutions(source: Any) -> list[Substitution]:
    """Rules from a file path, a ``{pattern: type-or-node}`` mapping, ``PATTERN=TYPE`` strings (or rules); ConfigError."""
    if source is None:
        return []
    if isinstance(source, (list, tuple)) and all(isinstance(r, Substitution) for r in source):
        return list(source)
    if isinstance(source, (str, Path)) and not (isinstance(source, str) and "=" in source):
        data, where = load(source)
        if not isinstance(data, dict):
            raise ConfigError([where.problem((), f"a substitutions file is a mapping with format: {FORMAT}")])
        problems = [where.problem((k,), "unknown key; keys: format, substitute")
                    for k in data if k not in ("format", "substitute")]
        if data.get("format") != FORMAT:
            problems.append(where.problem(("format",) if "format" in data else (),
                                          f"expected format: {FORMAT}, got {data.get('format')!r}"))
        if not isinstance(data.get("substitute"), dict):
            problems.append(where.problem(("substitute",) if "substitute" in data else (),
                                          "substitute: a mapping of node path pattern -> node"))
        if problems:
            raise ConfigError(problems)
        return _parse(data["substitute"], where, ("substitute",),
                      lambda pat: "{}:{}".format(where.file, where.where(pat)[0]))
    if isinstance(source, str):
        source = [source]
    if isinstance(source, (list, tuple)):
        entries: dict = {}
        problems = []
        for text in source:
            pattern, sep, node_type = str(text).partition("=")
            if not sep or not pattern.strip() or not node_type.strip():
                problems.append(Problem("--substitute", 0, 0, "", f"expected PATTERN=TYPE, got {text!r}"))
                continue
            entries[pattern.strip()] = node_type.strip()
        if problems:
            raise ConfigError(problems)
        source = entries
    if isinstance(source, dict):
        return _parse(source, Locator("--substitute"), (), lambda pat: "--substitute")
    raise TypeError(f"substitutions: a file, a mapping or PATTERN=TYPE strings, not {type(source).__name__}")


def unused_problems(rules: list[Substitution], paths: list[str]) -> list[Problem]:
    import difflib

    problems = []
    for rule in rules:
        if rule.used:
            continue
        close = difflib.get_close_matches(rule.pattern, paths, n=3)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        file, _, line = rule.origin.partition(":")
        problems.append(Problem(file, int(line) if line.isdigit() else 0, 0, "",
                                f"substitution {rule.pattern!r} matches no node{hint}"))
    return problems
