"""The parsed form of an ``ironing-tree/1`` document: tree definitions and node specs.

The loader (:mod:`executive.loader`) produces these after validating every
field; the builder (:mod:`executive.builder`) turns them into py_trees
behaviours. Nothing here touches py_trees or the blackboard.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

from .conditions import Condition

FORMAT = "ironing-tree/1"
NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_-]*$")
KEY_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
REMAP_RE = re.compile(r"^\{(@)?([A-Za-z_][A-Za-z0-9_]*)\}$")

COMPOSITES = ("sequence", "selector", "parallel")
# BehaviorTree.CPP's names and capitalised spellings of the control types
ALIASES = {"fallback": "selector", "Fallback": "selector", "Sequence": "sequence", "Selector": "selector",
           "Parallel": "parallel", "SubTree": "subtree", "Subtree": "subtree", "Condition": "condition",
           "Retry": "retry", "RetryUntilSuccessful": "retry", "Timeout": "timeout", "Inverter": "inverter",
           "Repeat": "repeat"}
# decorator nodes (BehaviorTree.CPP's Retry, Timeout, Inverter, Repeat): one child, one parameter
DECORATOR_NODES = {"retry": "attempts", "timeout": "seconds", "inverter": None, "repeat": "count"}
CONTROL_TYPES = COMPOSITES + ("subtree", "condition") + tuple(DECORATOR_NODES)
DECORATOR_KEYS = ("inverter", "timeout", "retry", "repeat", "until", "while", "guard", "skip_if")  # guard = while
HOOK_KEYS = ("on_success", "on_failure", "on_halted")
PARALLEL_POLICIES = ("all", "one", "selected")


@dataclass(frozen=True)
class KeyRef:
    """A ``{key}`` (this scope) or ``{@key}`` (root scope) remapping."""

    name: str
    root: bool = False

    def text(self) -> str:
        return "{" + ("@" if self.root else "") + self.name + "}"


@dataclass
class Hook:
    """What to do when a node ends a certain way: set keys, unset keys, show a message."""

    set: dict[KeyRef, Any] = field(default_factory=dict)
    unset: list[KeyRef] = field(default_factory=list)
    log: str | None = None


@dataclass
class Decorations:
    """Decorators written as attributes of a node, applied from the inside out in this order."""

    inverter: bool = False
    timeout: float | None = None
    retry: int | None = None
    repeat: int | None = None
    until: Condition | None = None
    while_: Condition | None = None
    skip_if: Condition | None = None
    hooks: dict[str, Hook] = field(default_factory=dict)  # on_success / on_failure / on_halted


@dataclass
class NodeSpec:
    kind: str  # sequence | selector | parallel | subtree | condition | action | retry | timeout | inverter | repeat
    type: str  # as written (after aliases): "sequence", "Wait", "pkg.mod:Class", "subtree"
    name: str
    file: str
    line: int
    col: int
    doc: str = ""
    deco: Decorations = field(default_factory=Decorations)
    children: list["NodeSpec"] = field(default_factory=list)
    memory: bool = True
    policy: str = "all"
    synchronise: bool = False
    selected: list[str] = field(default_factory=list)
    tree: str = ""  # subtree: the tree definition's name
    ports: dict[str, Any] = field(default_factory=dict)  # port -> literal or KeyRef
    port_marks: dict[str, tuple] = field(default_factory=dict)  # port -> YAML path (for later problems)
    port_lines: dict[str, tuple[int, int]] = field(default_factory=dict)  # port -> (line, col) in file
    yaml_path: tuple = ()
    check: Condition | None = None
    value: Any = None  # decorator nodes: attempts / seconds / count
    cls: type | None = None  # action: the Skill class


@dataclass
class PortDecl:
    """A port of a subtree definition."""

    name: str
    direction: str  # in | out
    type: Any
    default: Any
    doc: str = ""


@dataclass
class TreeDef:
    name: str
    file: str
    line: int
    root: NodeSpec
    ports: dict[str, PortDecl] = field(default_factory=dict)
    doc: str = ""


@dataclass
class Document:
    path: str
    main: str | None  # None: a library of subtrees (validated, not runnable)
    trees: dict[str, TreeDef]
    files: list[str] = field(default_factory=list)
    hardware: str | None = None  # the profile to use when none is given (a name, or a path made absolute)
