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

COMPOSITES = ("sequence", "selector", "parallel", "switch")
# BehaviorTree.CPP's names and capitalised spellings of the control types (docs/trees.md has the table)
ALIASES = {"fallback": "selector", "Fallback": "selector", "Sequence": "sequence", "Selector": "selector",
           "Parallel": "parallel", "SubTree": "subtree", "Subtree": "subtree", "Condition": "condition",
           "Retry": "retry", "RetryUntilSuccessful": "retry", "Timeout": "timeout", "Inverter": "inverter",
           "Repeat": "repeat", "ForceSuccess": "force_success", "ForceFailure": "force_failure",
           "RunOnce": "run_once", "Delay": "delay", "KeepRunningUntilFailure": "keep_running_until_failure",
           "Switch": "switch", "ReactiveSequence": "sequence", "ReactiveFallback": "selector",
           "SequenceWithMemory": "sequence"}
# names that imply memory: (BehaviorTree.CPP's reactive composites re-tick earlier children every tick)
IMPLIED_MEMORY = {"ReactiveSequence": False, "ReactiveFallback": False, "SequenceWithMemory": True}
# decorator nodes (BehaviorTree.CPP's Retry, Timeout, Inverter, Repeat, ...): one child, at most one parameter
DECORATOR_NODES = {"retry": "attempts", "timeout": "seconds", "inverter": None, "repeat": "count",
                   "force_success": None, "force_failure": None, "run_once": None, "delay": "seconds",
                   "keep_running_until_failure": None}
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
    kind: str  # a composite, subtree, condition, action, or a decorator node (DECORATOR_NODES)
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
    variable: "KeyRef | None" = None  # switch: the key whose value picks the child
    cases: list = field(default_factory=list)  # switch: the value of each child but the last (the default)
    cls: type | None = None  # action: the Skill class


@dataclass
class PortDecl:
    """A port of a subtree definition."""

    name: str
    direction: str  # in | out | inout (read and written: remapped to a key)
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
