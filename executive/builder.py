"""Turn a validated :class:`~executive.spec.Document` into a py_trees tree.

Paths: the main tree's root is named after the tree (``main``); every other
node's path is its parent's path, ``/`` and its name; a subtree instance is
represented by its tree's root node under the instance's path, so
``main/scan/capture`` is the node ``capture`` inside the instance ``scan``.
Decorator attributes become wrapper behaviours named ``<path>@<kind>``
(inverter, timeout, retry, loop, while, skip_if, hooks, from the inside out).

Blackboard scopes: the main tree's keys live at the root (``{x}`` -> ``/x``);
a subtree instance at path ``P`` keeps its keys under ``/P`` (``/main/scan/x``),
except its declared ports, which are remapped to the keys the instance names
(``frames: "{frames}"``); ``{@x}`` is always ``/x``. An ``in`` port given a
constant (or left at its declared default) is written into the instance's
scope before the first tick (:attr:`BuiltTree.initial_values`).
"""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field
from typing import Any

import py_trees
from py_trees.behaviour import Behaviour
from py_trees.common import ParallelPolicy, Status

from drivers.yamlsource import ConfigError, Problem, format_path
from skills.base import Skill
from skills.ports import REQUIRED, Binding, coerce_literal, type_name

from . import conditions
from .decorators import (BlackboardCondition, ClockTimeout, ConditionNode, Delay, ForceStatus, Guard, Hooks,
                         KeepRunningUntilFailure, Loop, Retry, RunOnce, SkipIf, Switch)
from .spec import DECORATOR_NODES, Document, KeyRef, NodeSpec
from .substitution import unused_problems


@dataclass
class NodeInfo:
    """One node of the YAML tree: its path, the behaviour its parent ticks (``outer``) and the node itself."""

    path: str
    kind: str
    type: str  # "sequence", "Wait", "subtree Scan -> sequence"
    outer: Behaviour
    inner: Behaviour
    file: str
    line: int
    parent: str | None
    trivial: bool  # conditions: not printed on every change
    wrappers: list[Behaviour] = field(default_factory=list)


@dataclass
class BuiltTree:
    root: Behaviour
    document: Document
    nodes: list[NodeInfo]  # YAML nodes, parents before children
    by_path: dict[str, NodeInfo]
    behaviours: list[Behaviour]  # every py_trees node (YAML nodes and wrappers), root.iterate() order
    paths: dict[int, str]  # id(behaviour) -> path ("main/scan", "main/scan@retry")
    initial_values: list[tuple[str, Any]]  # (absolute key, value) to write before the first tick
    errors: list[dict] = field(default_factory=list)  # errors skills record while ticking

    def path_of(self, behaviour: Behaviour) -> str:
        return self.paths.get(id(behaviour), behaviour.name)

    def skills(self) -> list[Skill]:
        return [b for b in self.behaviours if isinstance(b, Skill)]


@dataclass
class _Scope:
    ns: str  # "" for the root scope, "/main/scan" for an instance
    aliases: dict[str, str]  # port name -> absolute key
    constants: dict[str, Any] = field(default_factory=dict)  # port name -> the instance's constant (or default)
    instance: str = ""  # the instance's path (for messages)

    def resolve(self, name: str, root: bool = False) -> str:
        if root or not self.ns:
            return "/" + name
        return self.aliases.get(name) or f"{self.ns}/{name}"


class _Builder:
    def __init__(self, document: Document, substitutions: list | None = None):
        self.doc = document
        self.substitutions = list(substitutions or [])
        self.nodes: list[NodeInfo] = []
        self.initial: list[tuple[str, Any]] = []
        self.errors: list[dict] = []
        self.paths: dict[int, str] = {}
        self.used: set[str] = set()
        self.key_uses: dict[str, list[tuple[Any, str, NodeSpec, str]]] = {}  # key -> (type, label, node, port)
        self.skill_specs: list[tuple[Skill, NodeSpec]] = []

    def build(self) -> BuiltTree:
        main = self.doc.trees[self.doc.main]
        root = self.node(main.root, main.name, _Scope("", {}), None)
        problems = unused_problems(self.substitutions, [n.path for n in self.nodes]) + self.type_conflicts() + \
            self.tree_problems()
        if problems:
            raise ConfigError(problems)
        behaviours = list(root.iterate())
        self.nodes.sort(key=lambda n: n.path.count("/"))
        return BuiltTree(root, self.doc, self.nodes, {n.path: n for n in self.nodes}, behaviours,
                         self.paths, self.initial, self.errors)

    # ------------------------------------------------------------ nodes
    def node(self, spec: NodeSpec, path: str, scope: _Scope, parent: str | None,
             instance: NodeSpec | None = None, instance_scope: _Scope | None = None,
             substituted: bool = False) -> Behaviour:
        name = path.rsplit("/", 1)[-1]
        if not substituted and instance is None:
            rule = next((r for r in self.substitutions if r.matches(path)), None)
            if rule is not None:
                return self.substitute(rule, spec, path, scope, parent)
        if spec.kind == "subtree":
            return self.subtree(spec, path, scope, parent)
        if spec.kind in ("sequence", "selector", "parallel", "switch"):
            children = [self.node(c, f"{path}/{c.name}", scope, path) for c in spec.children]
            if spec.kind == "switch":
                inner: Behaviour = Switch(name, children, spec.cases,
                                          scope.resolve(spec.variable.name, spec.variable.root))
            elif spec.kind == "sequence":
                inner: Behaviour = py_trees.composites.Sequence(name, memory=spec.memory, children=children)
            elif spec.kind == "selector":
                inner = py_trees.composites.Selector(name, memory=spec.memory, children=children)
            else:
                inner = py_trees.composites.Parallel(name, policy=self.policy(spec, children), children=children)
        elif spec.kind in DECORATOR_NODES:
            child = self.node(spec.children[0], f"{path}/{spec.children[0].name}", scope, path)
            if spec.kind == "retry":
                inner = Retry(name, child, spec.value)
            elif spec.kind == "timeout":
                inner = ClockTimeout(name, child, spec.value)
            elif spec.kind == "inverter":
                inner = py_trees.decorators.Inverter(name, child)
            elif spec.kind in ("force_success", "force_failure"):
                inner = ForceStatus(name, child, Status.SUCCESS if spec.kind == "force_success" else Status.FAILURE)
            elif spec.kind == "run_once":
                inner = RunOnce(name, child)
            elif spec.kind == "delay":
                inner = Delay(name, child, spec.value)
            elif spec.kind == "keep_running_until_failure":
                inner = KeepRunningUntilFailure(name, child)
            else:
                inner = Loop(name, child, spec.value, None)
        elif spec.kind == "condition":
            inner = ConditionNode(name, self.condition(spec.check, path, scope))
        else:
            inner = self.action(spec, name, path, scope)
        self.paths[id(inner)] = path
        outer, wrappers = self.decorate(inner, spec, path, scope)
        type_label = spec.type
        if instance is not None:
            type_label = f"subtree {instance.tree}: {spec.type}"
            outer, more = self.decorate(outer, instance, path, instance_scope)
            wrappers += more
        self.nodes.append(NodeInfo(path, spec.kind if instance is None else "subtree", type_label, outer, inner,
                                   (instance or spec).file, (instance or spec).line, parent,
                                   trivial=spec.kind == "condition", wrappers=wrappers))
        return outer

    def substitute(self, rule, spec: NodeSpec, path: str, scope: _Scope, parent: str | None) -> Behaviour:
        """Build ``rule``'s node in ``spec``'s place (its path and scope), inside ``spec``'s decorators."""
        rule.used += 1
        replacement = dataclasses.replace(rule.node, name=spec.name)
        if replacement.kind == "subtree" and replacement.tree not in self.doc.trees:
            raise ConfigError([Problem(replacement.file, replacement.line, replacement.col, "",
                                       f"substitution {rule.pattern!r}: unknown subtree {replacement.tree!r}")])
        outer = self.node(replacement, path, scope, parent, substituted=True)
        info = next(n for n in reversed(self.nodes) if n.path == path)
        outer, more = self.decorate(outer, spec, path, scope)
        info.outer, info.wrappers = outer, info.wrappers + more
        info.type = f"{info.type} (substituted for {spec.type if spec.kind != 'subtree' else 'subtree ' + spec.tree})"
        return outer

    def subtree(self, spec: NodeSpec, path: str, scope: _Scope, parent: str | None) -> Behaviour:
        tree = self.doc.trees[spec.tree]
        ns = "/" + path
        aliases: dict[str, str] = {}
        inner_scope = _Scope(ns, aliases, {}, path)
        for decl in tree.ports.values():
            value = spec.ports.get(decl.name, REQUIRED)
            if isinstance(value, KeyRef):
                aliases[decl.name] = scope.resolve(value.name, value.root)
                self.key_uses.setdefault(aliases[decl.name], []).append(
                    (decl.type, f"{path} (subtree {spec.tree}.{decl.name})", spec, decl.name))
            elif value is not REQUIRED:
                self.initial.append((f"{ns}/{decl.name}", value))
                inner_scope.constants[decl.name] = value
            elif decl.default is not REQUIRED:
                self.initial.append((f"{ns}/{decl.name}", decl.default))
                inner_scope.constants[decl.name] = decl.default
        # the tree's own root decorators sit inside the instance's
        return self.node(tree.root, path, inner_scope, parent, instance=spec, instance_scope=scope)

    def type_conflicts(self) -> list[Problem]:
        """Ports of incompatible declared types bound to one blackboard key (one problem per later use)."""
        problems = []
        for key, uses in self.key_uses.items():
            typed = [u for u in uses if u[0] is not typing.Any and u[0] is not object]
            if not typed:
                continue
            first = typed[0]  # the first typed use sets what the key holds
            for tp, label, spec, port in typed[1:]:
                if types_compatible(first[0], tp):
                    continue
                line, col = spec.port_lines.get(port, (spec.line, spec.col))
                problems.append(Problem(spec.file, line, col, format_path(spec.yaml_path + ("ports", port)),
                                        f"blackboard key {key} is a {type_name(tp)} here but a "
                                        f"{type_name(first[0])} for {first[1]} ({first[2].file}:{first[2].line})"))
        return problems

    def tree_problems(self) -> list[Problem]:
        """What a skill finds wrong in how it meets the other skills of the tree: its class's
        ``tree_problems(skill, others) -> [(port, message)]``, at that port's line."""
        skills = [skill for skill, _ in self.skill_specs]
        problems = []
        for skill, spec in self.skill_specs:
            check = getattr(type(skill), "tree_problems", None)
            for port, message in (check(skill, skills) if check is not None else ()):
                line, col = spec.port_lines.get(port, (spec.line, spec.col))
                problems.append(Problem(spec.file, line, col, format_path(spec.yaml_path + ("ports", port)), message))
        return problems

    def policy(self, spec: NodeSpec, children: list[Behaviour]) -> Any:
        if spec.policy == "one":
            return ParallelPolicy.SuccessOnOne()
        if spec.policy == "selected":
            chosen = [c for c, s in zip(children, spec.children) if s.name in spec.selected]
            return ParallelPolicy.SuccessOnSelected(children=chosen, synchronise=spec.synchronise)
        return ParallelPolicy.SuccessOnAll(synchronise=spec.synchronise)

    def action(self, spec: NodeSpec, name: str, path: str, scope: _Scope) -> Behaviour:
        values: dict[str, Any] = {}
        for port in spec.cls.PORTS:
            given = spec.ports.get(port.name, REQUIRED)
            if port.direction == "param":
                if isinstance(given, KeyRef):  # a param taking a subtree port: the instance's constant
                    if given.name not in scope.constants:
                        line, col = spec.port_lines.get(port.name, (spec.line, spec.col))
                        raise ConfigError([Problem(spec.file, line, col,
                                                   format_path(spec.yaml_path + ("ports", port.name)),
                                                   f"param {port.name!r} takes subtree port {given.name!r}, which "
                                                   f"{scope.instance} remaps to a key: a param needs a constant")])
                    given = coerce_literal(port.type, scope.constants[given.name])
                if given is not REQUIRED:
                    values[port.name] = given
                continue
            if isinstance(given, KeyRef):
                values[port.name] = Binding(key=scope.resolve(given.name, given.root))
            elif given is not REQUIRED:
                values[port.name] = Binding.const(given)
            else:
                values[port.name] = Binding(key=scope.resolve(port.name))
            if values[port.name].key is not None:
                self.key_uses.setdefault(values[port.name].key, []).append(
                    (port.type, f"{path} ({spec.type}.{port.name})", spec, port.name))
        try:
            skill = spec.cls(name, **values)
        except Exception as e:  # a skill whose constructor rejects what validation let through
            raise ConfigError([Problem(spec.file, spec.line, spec.col, format_path(spec.yaml_path),
                                       f"cannot create {spec.type}: {type(e).__name__}: {e}")]) from None
        skill.path = path
        skill.errors = self.errors
        skill.tree_file = spec.file  # where the node is written (params naming files are relative to it)
        self.skill_specs.append((skill, spec))
        object.__setattr__(skill.blackboard, "name", path)  # activity shows the node's path
        return skill

    def condition(self, cond: conditions.Condition, owner: str, scope: _Scope) -> BlackboardCondition:
        return BlackboardCondition(owner, cond, lambda c: scope.resolve(c.key, c.root))

    # ------------------------------------------------------------ decorators
    def decorate(self, node: Behaviour, spec: NodeSpec, path: str,
                 scope: _Scope) -> tuple[Behaviour, list[Behaviour]]:
        """Wrap ``node`` in ``spec``'s decorators; conditions and hooks read/write in ``scope``."""
        d = spec.deco
        wrappers: list[Behaviour] = []
        name = path.rsplit("/", 1)[-1]

        def wrap(kind: str, make) -> None:
            nonlocal node
            label, n = kind, 1
            while f"{path}@{label}" in self.used:  # a subtree's root and its instance both decorated
                n += 1
                label = f"{kind}{n}"
            self.used.add(f"{path}@{label}")
            node = make(f"{name}@{label}", node)
            self.paths[id(node)] = f"{path}@{label}"
            wrappers.append(node)

        if d.inverter:
            wrap("inverter", lambda n, c: py_trees.decorators.Inverter(n, c))
        if d.timeout is not None:
            wrap("timeout", lambda n, c: ClockTimeout(n, c, d.timeout))
        if d.retry is not None:
            wrap("retry", lambda n, c: Retry(n, c, d.retry))
        if d.repeat is not None or d.until is not None:
            until = self.condition(d.until, f"{path}@until", scope) if d.until is not None else None
            wrap("loop", lambda n, c: Loop(n, c, d.repeat, until))
        if d.while_ is not None:
            wrap("while", lambda n, c: Guard(n, c, self.condition(d.while_, f"{path}@while", scope)))
        if d.skip_if is not None:
            wrap("skip_if", lambda n, c: SkipIf(n, c, self.condition(d.skip_if, f"{path}@skip_if", scope)))
        if d.hooks:
            hooks = {event: {"set": {scope.resolve(k.name, k.root): v for k, v in h.set.items()},
                             "unset": [scope.resolve(k.name, k.root) for k in h.unset], "log": h.log}
                     for event, h in d.hooks.items()}
            wrap("hooks", lambda n, c: Hooks(n, c, hooks, f"{path}@hooks"))
        return node, wrappers


def types_compatible(a: Any, b: Any) -> bool:
    """True if a value of port type ``a`` may meet one of type ``b`` (numbers mix; subclasses fit)."""
    left = a if isinstance(a, tuple) else (a,)
    right = b if isinstance(b, tuple) else (b,)
    for x in left:
        for y in right:
            if x is y or x is typing.Any or y is typing.Any or x is object or y is object:
                return True
            if {x, y} <= {int, float} or {x, y} <= {list, tuple}:
                return True
            if isinstance(x, type) and isinstance(y, type) and (issubclass(x, y) or issubclass(y, x)):
                return True
            if not isinstance(x, type) or not isinstance(y, type):
                return True  # a typing construct: not checked
    return False


def build_tree(document: Document, substitutions: list | None = None) -> BuiltTree:
    """Build the document's main tree (fresh behaviours and blackboard clients each call).

    ``substitutions``: :class:`~executive.substitution.Substitution` rules
    (from :func:`~executive.substitution.load_substitutions`) replacing nodes by path.
    ConfigError if a rule matches no node or ports of incompatible types share a key.
    """
    for rule in substitutions or []:
        rule.used = 0
    return _Builder(document, substitutions).build()
