"""Load and validate ``ironing-tree/1`` files, reporting every problem with its line.

:func:`load_document` reads a tree file and the files it includes, checks
everything that can be checked without running (node types, ports and their
types, subtree references and their ports, include cycles, subtree recursion,
duplicate names, conditions) and returns a :class:`~executive.spec.Document`,
or raises :class:`~drivers.yamlsource.ConfigError` listing every problem as
``file:line:col: YAML path: message``. The format is documented in
``docs/trees.md``.
"""

from __future__ import annotations

import difflib
import re
from pathlib import Path
from typing import Any

from drivers.yamlsource import ConfigError, Locator, Problem, load
from skills.ports import REQUIRED, TYPE_NAMES, coerce_literal, literal_matches, type_name

from . import conditions, registry
from .spec import (ALIASES, CONTROL_TYPES, DECORATOR_KEYS, DECORATOR_NODES, FORMAT, HOOK_KEYS, IMPLIED_MEMORY,
                   KEY_NAME_RE, NAME_RE, PARALLEL_POLICIES, REMAP_RE, Decorations, Document, Hook, KeyRef, NodeSpec, PortDecl, TreeDef)

TOP_KEYS = ("format", "main", "hardware", "include", "trees", "doc")
COMMON_KEYS = ("type", "name", "doc") + DECORATOR_KEYS + HOOK_KEYS
KIND_KEYS = {
    "sequence": ("memory", "children"),
    "selector": ("memory", "children"),
    "parallel": ("policy", "synchronise", "selected", "children"),
    "subtree": ("tree", "ports"),
    "condition": ("check",),
    "action": ("ports",),
    "retry": ("child", "attempts", "children"),  # children: reported as "has one child"
    "timeout": ("child", "seconds", "children"),
    "inverter": ("child", "children"),
    "repeat": ("child", "count", "children"),
    "force_success": ("child", "children"),
    "force_failure": ("child", "children"),
    "run_once": ("child", "children"),
    "delay": ("child", "seconds", "children"),
    "keep_running_until_failure": ("child", "children"),
    "switch": ("variable", "cases", "children"),
}


def snake(name: str) -> str:
    """``FailTimes`` -> ``fail_times``; ``pkg.mod:Class`` -> ``class``."""
    name = name.rpartition(":")[2]
    return re.sub(r"(?<=[a-z0-9])(?=[A-Z])", "_", name).lower().replace("-", "_")


def parse_keyref(value: Any) -> KeyRef | None:
    """A ``"{key}"`` / ``"{@key}"`` string (or the ``{key: null}`` mapping an unquoted ``{key}`` parses to)."""
    if isinstance(value, str):
        m = REMAP_RE.match(value.strip())
        return KeyRef(m.group(2), bool(m.group(1))) if m else None
    if isinstance(value, dict) and len(value) == 1:
        (name, inner), = value.items()
        if inner is None and isinstance(name, str) and KEY_NAME_RE.match(name):
            return KeyRef(name)
    return None


def looks_like_keyref(value: Any) -> bool:
    return isinstance(value, str) and value.strip().startswith("{") and value.strip().endswith("}")


def _with_hints(problems: list[Problem]) -> list[Problem]:
    """YAML's own messages, with what to do where it is known (an unquoted ``{@key}``)."""
    import dataclasses

    out = []
    for p in problems:
        if "'@'" in p.message and "cannot start any token" in p.message:
            p = dataclasses.replace(p, message=p.message + ' (a remapping to the root scope must be quoted: '
                                                           '"{@key}")')
        out.append(p)
    return out


def types_fit(declared: Any, wanted: Any) -> bool:
    """A subtree port of type ``declared`` may feed a param of type ``wanted`` (an int feeds a float)."""
    wanted = wanted if isinstance(wanted, tuple) else (wanted,)
    return any(w is Any or w is object or declared is w or (declared is int and w is float) for w in wanted)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


class _FileLoader:
    """Loads one document and its includes, collecting problems."""

    def __init__(self) -> None:
        self._tree_ports: dict[str, PortDecl] = {}
        self._raw_type = ""
        self.problems: list[Problem] = []
        self.trees: dict[str, TreeDef] = {}
        self.loaded: dict[Path, Any] = {}  # resolved path -> data
        self.locators: dict[str, Locator] = {}
        self.files: list[str] = []
        self.subtree_nodes: list[tuple[NodeSpec, Locator]] = []
        self.tree_names: set[str] = set()  # every tree name written, valid or not

    # ------------------------------------------------------------ files
    def load_file(self, path: Path, stack: tuple[Path, ...], include_at: tuple | None = None) -> Any:
        resolved = path.resolve()
        if resolved in stack:
            return None  # the caller reports the cycle
        if resolved in self.loaded:
            return self.loaded[resolved]
        try:
            data, where = load(path)
        except ConfigError as e:
            if include_at is not None and e.problems and e.problems[0].message == "no such file":
                loc, at = include_at
                self.problems.append(loc.problem(at, f"included file {path} does not exist"))
            else:
                self.problems.extend(_with_hints(e.problems))
            self.loaded[resolved] = None
            return None
        self.loaded[resolved] = data
        self.locators[str(path)] = where
        self.files.append(str(path))
        if not isinstance(data, dict):
            self.problems.append(where.problem((), f"a tree file is a mapping with format: {FORMAT} and trees:"))
            return data
        for key in data:
            if key not in TOP_KEYS:
                self.problems.append(where.problem((key,), f"unknown key; top-level keys: {', '.join(TOP_KEYS)}"))
        if data.get("format") != FORMAT:
            self.problems.append(where.problem(("format",) if "format" in data else (),
                                               f"expected format: {FORMAT}, got {data.get('format')!r}"))
        includes = data.get("include", [])
        if isinstance(includes, str):
            includes = [includes]
            data["include"] = includes
        if not isinstance(includes, list):
            self.problems.append(where.problem(("include",), "a list of tree files (relative to this one)"))
            includes = []
        for i, inc in enumerate(includes):
            at = ("include", i) if isinstance(data.get("include"), list) else ("include",)
            if not isinstance(inc, str) or not inc.strip():
                self.problems.append(where.problem(at, "an include is a file path"))
                continue
            target = Path(inc) if Path(inc).is_absolute() else path.parent / inc
            if target.resolve() in stack + (resolved,):
                chain = " -> ".join(p.name for p in stack + (resolved, target.resolve()))
                self.problems.append(where.problem(at, f"include cycle: {chain}"))
                continue
            self.load_file(target, stack + (resolved,), include_at=(where, at))
        trees = data.get("trees")
        if not isinstance(trees, dict) or not trees:
            if "trees" in data or include_at is None:
                # the problem's path already says `trees` when the key is there
                self.problems.append(where.problem(("trees",), "a mapping of tree name -> definition")
                                     if "trees" in data else
                                     where.problem((), "trees: a mapping of tree name -> definition"))
            return data
        for name, tree in trees.items():
            self.parse_tree(str(name), tree, where, str(path))
        return data

    # ------------------------------------------------------------ trees
    def parse_tree(self, name: str, data: Any, where: Locator, file: str) -> None:
        at = ("trees", name)
        line, _ = where.where(at)
        self.tree_names.add(name)
        if not NAME_RE.match(name):
            self.problems.append(where.problem(at, f"malformed tree name {name!r} (letters, digits, _ and -)"))
        if name in self.trees:
            first = self.trees[name]
            self.problems.append(where.problem(at, f"duplicate tree {name!r} (first defined at {first.file}:{first.line})"))
            return
        if not isinstance(data, dict) or "root" not in data:
            self.problems.append(where.problem(at, "a tree is a mapping with root: NODE (and optional ports:, doc:)"))
            return
        for key in data:
            if key not in ("root", "ports", "doc"):
                self.problems.append(where.problem(at + (key,), "unknown key; a tree has root, ports, doc"))
        ports = self.parse_port_decls(data.get("ports") or {}, at + ("ports",), where)
        self._tree_ports = ports  # a param inside may take one of them: "{port}"
        root = self.parse_node(data["root"], at + ("root",), where, file, name, is_root=True)
        self._tree_ports = {}
        if root is None:
            return
        self.trees[name] = TreeDef(name, file, line, root, ports, str(data.get("doc", "")))

    def parse_port_decls(self, data: Any, at: tuple, where: Locator) -> dict[str, PortDecl]:
        out: dict[str, PortDecl] = {}
        if not isinstance(data, dict):
            self.problems.append(where.problem(at, "ports: a mapping of port name -> {direction, type, default, doc}"))
            return out
        for name, decl in data.items():
            pat = at + (name,)
            if not KEY_NAME_RE.match(str(name)):
                self.problems.append(where.problem(pat, f"malformed port name {name!r}"))
                continue
            if isinstance(decl, str):
                decl = {"direction": decl}
            if not isinstance(decl, dict):
                self.problems.append(where.problem(pat, "a port is {direction: in|out, type, default, doc}"))
                continue
            for key in decl:
                if key not in ("direction", "type", "default", "doc"):
                    self.problems.append(where.problem(pat + (key,), "unknown key; a port has direction, type, default, doc"))
            direction = decl.get("direction")
            if direction not in ("in", "out", "inout"):
                self.problems.append(where.problem(pat + ("direction",) if "direction" in decl else pat,
                                                   "direction is in, out or inout"))
                continue
            tname = decl.get("type", "any")
            if not isinstance(tname, str) or tname not in TYPE_NAMES:
                self.problems.append(where.problem(pat + ("type",), f"unknown type {tname!r}; types: {', '.join(TYPE_NAMES)}"))
                continue
            tp = TYPE_NAMES[tname]
            default = decl.get("default", REQUIRED)
            if default is not REQUIRED:
                if direction in ("out", "inout"):
                    self.problems.append(where.problem(pat + ("default",), f"an {direction} port has no default "
                                                       "(it is remapped to a key)"))
                    continue
                if not literal_matches(tp, default):
                    self.problems.append(where.problem(pat + ("default",), f"default {default!r} is not a {tname}"))
                    continue
                default = coerce_literal(tp, default)
            out[str(name)] = PortDecl(str(name), direction, tp, default, str(decl.get("doc", "")))
        return out

    # ------------------------------------------------------------ nodes
    def parse_node(self, data: Any, at: tuple, where: Locator, file: str, default_name: str,
                   is_root: bool = False) -> NodeSpec | None:
        if not isinstance(data, dict):
            self.problems.append(where.problem(at, "a node is a mapping with a type"))
            return None
        line, col = where.where(at)
        raw_type = data.get("type")
        if not isinstance(raw_type, str) or not raw_type:
            self.problems.append(where.problem(at + (("type",) if "type" in data else ()),
                                               "a node needs type: sequence|selector|parallel|subtree|condition|<behaviour>"))
            return None
        ntype = ALIASES.get(raw_type, raw_type)
        if ntype in CONTROL_TYPES:
            kind = ntype
            cls = None
        else:
            kind = "action"
            try:
                cls = registry.behaviour_class(ntype)
            except registry.UnknownBehaviour as e:
                msg = str(e)
                if msg.startswith("unknown node type"):
                    close = difflib.get_close_matches(ntype, list(CONTROL_TYPES) + registry.names(), n=3)
                    msg += f"; did you mean {', '.join(close)}?" if close else "; see `ironing nodes`"
                self.problems.append(where.problem(at + ("type",), msg))
                cls = None
        for key in data:
            if key not in COMMON_KEYS and key not in KIND_KEYS[kind]:
                close = difflib.get_close_matches(str(key), list(KIND_KEYS[kind]) + list(COMMON_KEYS), n=1)
                self.problems.append(where.problem(at + (key,), f"unknown key for a {raw_type} node"
                                                   + (f"; did you mean {close[0]}?" if close else "")))
        name = data.get("name")
        if is_root and name is not None:
            self.problems.append(where.problem(at + ("name",), "a tree's root node takes the tree's (or the subtree "
                                                               "instance's) name; remove name:"))
            name = None
        if name is None:
            name = default_name if is_root else (snake(data.get("tree", "subtree")) if kind == "subtree"
                                                 else snake(ntype))
        elif not isinstance(name, str) or not NAME_RE.match(name):
            self.problems.append(where.problem(at + ("name",), f"malformed name {name!r} (letters, digits, _ and -)"))
            name = str(name)
        spec = NodeSpec(kind=kind, type=ntype, name=name, file=file, line=line, col=col,
                        doc=str(data.get("doc", "")), yaml_path=at, cls=cls)
        self._raw_type = raw_type
        spec.deco = self.parse_decorations(data, at, where)
        getattr(self, f"parse_{kind}")(spec, data, at, where, file)
        return spec

    def parse_children(self, spec: NodeSpec, data: dict, at: tuple, where: Locator, file: str) -> None:
        children = data.get("children")
        if not isinstance(children, list) or not children:
            self.problems.append(where.problem(at + (("children",) if "children" in data else ()),
                                               f"a {spec.type} needs children: a non-empty list of nodes"))
            return
        seen: dict[str, int] = {}
        for i, child in enumerate(children):
            node = self.parse_node(child, at + ("children", i), where, file, "")
            if node is None:
                continue
            if node.name in seen:
                cat = at + ("children", i) + (("name",) if isinstance(child, dict) and "name" in child else ())
                self.problems.append(where.problem(cat, f"duplicate name {node.name!r} under one parent "
                                                        f"(also child {seen[node.name]}); give one a name:"))
            seen[node.name] = i
            spec.children.append(node)

    def parse_memory(self, spec: NodeSpec, data: dict, at: tuple, where: Locator) -> None:
        implied = IMPLIED_MEMORY.get(self._raw_type)
        if implied is not None:  # ReactiveSequence / ReactiveFallback / SequenceWithMemory say it by their name
            if "memory" in data and data["memory"] is not implied:
                self.problems.append(where.problem(at + ("memory",), f"a {self._raw_type} has memory: "
                                                   f"{str(implied).lower()} by its name; remove memory:"))
            spec.memory = implied
            return
        if "memory" not in data:
            self.problems.append(where.problem(at, f"a {spec.type} needs memory: true (resume the running child) "
                                                   "or false (re-check earlier children every tick)"))
        elif not isinstance(data["memory"], bool):
            self.problems.append(where.problem(at + ("memory",), "memory is true or false"))
        else:
            spec.memory = data["memory"]

    def parse_sequence(self, spec, data, at, where, file) -> None:
        self.parse_memory(spec, data, at, where)
        self.parse_children(spec, data, at, where, file)

    parse_selector = parse_sequence

    def parse_decorator_node(self, spec, data, at, where, file) -> None:
        """``{type: retry, attempts: 3, child: NODE}`` and the like: one child, wrapped."""
        a = "an" if spec.kind == "inverter" else "a"
        if "children" in data and "child" not in data:
            self.problems.append(where.problem(at + ("children",), f"{a} {spec.kind} node has one child: child: NODE"))
            return
        if "child" not in data:
            self.problems.append(where.problem(at, f"{a} {spec.kind} node needs child: NODE"))
        else:
            child = self.parse_node(data["child"], at + ("child",), where, file, "")
            if child is not None:
                spec.children.append(child)
        param = DECORATOR_NODES[spec.kind]
        if param is None:
            return
        value = data.get(param)
        pat = at + ((param,) if param in data else ())
        if spec.kind in ("timeout", "delay"):
            ok = _is_number(value) and value > 0
            need = "a number of seconds > 0"
        elif spec.kind == "retry":
            ok = isinstance(value, int) and not isinstance(value, bool) and value >= 1
            need = "a number of attempts >= 1"
        else:
            ok = isinstance(value, int) and not isinstance(value, bool) and (value >= 1 or value == -1)
            need = "a count >= 1 (or -1: forever)"
        if not ok:
            got = f", not {value!r}" if param in data else ""
            self.problems.append(where.problem(pat, f"a {spec.type} node needs {param}: {need}{got}"))
        else:
            spec.value = float(value) if spec.kind in ("timeout", "delay") else value

    parse_retry = parse_timeout = parse_inverter = parse_repeat = parse_decorator_node
    parse_force_success = parse_force_failure = parse_run_once = parse_delay = parse_decorator_node
    parse_keep_running_until_failure = parse_decorator_node

    def parse_switch(self, spec, data, at, where, file) -> None:
        """``{type: switch, variable: "{key}", cases: [a, b], children: [A, B, DEFAULT]}`` (BehaviorTree.CPP's
        Switch2..Switch6): the child of the case equal to the key's value, else the last child."""
        ref = parse_keyref(data.get("variable"))
        if ref is None:
            self.problems.append(where.problem(at + (("variable",) if "variable" in data else ()),
                                               "a switch needs variable: \"{key}\" (the key whose value picks a child)"))
        spec.variable = ref
        cases = data.get("cases")
        if not isinstance(cases, list) or not cases:
            self.problems.append(where.problem(at + (("cases",) if "cases" in data else ()),
                                               "a switch needs cases: [value, ...] (one per child; the last child "
                                               "is the default)"))
            cases = []
        spec.cases = list(cases)
        self.parse_children(spec, data, at, where, file)
        if cases and spec.children and len(spec.children) != len(cases) + 1:
            self.problems.append(where.problem(at + ("children",), f"a switch of {len(cases)} case(s) has "
                                               f"{len(cases) + 1} children (the last is the default), not "
                                               f"{len(spec.children)}"))

    def parse_parallel(self, spec, data, at, where, file) -> None:
        policy = data.get("policy")
        if policy not in PARALLEL_POLICIES:
            self.problems.append(where.problem(at + (("policy",) if "policy" in data else ()),
                                               f"a parallel needs policy: {' | '.join(PARALLEL_POLICIES)}"))
        else:
            spec.policy = policy
        sync = data.get("synchronise", False)
        if not isinstance(sync, bool):
            self.problems.append(where.problem(at + ("synchronise",), "synchronise is true or false"))
        else:
            spec.synchronise = sync
        self.parse_children(spec, data, at, where, file)
        selected = data.get("selected")
        if policy == "selected":
            names = {c.name for c in spec.children}
            if not isinstance(selected, list) or not selected or not all(isinstance(s, str) for s in selected):
                self.problems.append(where.problem(at + (("selected",) if "selected" in data else ()),
                                                   "policy selected needs selected: [child names]"))
            else:
                for i, s in enumerate(selected):
                    if s not in names:
                        self.problems.append(where.problem(at + ("selected", i), f"no child named {s!r}"))
                spec.selected = list(selected)
        elif selected is not None:
            self.problems.append(where.problem(at + ("selected",), "selected: is only for policy: selected"))
        if policy == "one" and spec.synchronise:
            self.problems.append(where.problem(at + ("synchronise",), "synchronise has no meaning with policy: one"))

    def parse_condition(self, spec, data, at, where, file) -> None:
        if "check" not in data:
            self.problems.append(where.problem(at, "a condition needs check: {key, op, value}"))
            return
        spec.check = conditions.parse(data["check"], at + ("check",), where, self.problems)

    def parse_subtree(self, spec, data, at, where, file) -> None:
        tree = data.get("tree")
        if not isinstance(tree, str) or not tree:
            self.problems.append(where.problem(at + (("tree",) if "tree" in data else ()),
                                               "a subtree needs tree: NAME (a tree of this file or an included one)"))
            return
        spec.tree = tree
        ports = data.get("ports") or {}
        self.subtree_nodes.append((spec, where))
        if not isinstance(ports, dict):
            self.problems.append(where.problem(at + ("ports",), "ports: a mapping of port -> value or \"{key}\""))
            return
        for pname, value in ports.items():
            ref = parse_keyref(value)
            if ref is None and looks_like_keyref(value):
                self.problems.append(where.problem(at + ("ports", pname),
                                                   f"malformed remapping {value!r}: expected \"{{key}}\" or \"{{@key}}\""))
                continue
            spec.ports[str(pname)] = ref if ref is not None else value
            spec.port_marks[str(pname)] = at + ("ports", pname)
            spec.port_lines[str(pname)] = where.where(at + ("ports", pname))

    def parse_action(self, spec, data, at, where, file) -> None:
        ports = data.get("ports") or {}
        if not isinstance(ports, dict):
            self.problems.append(where.problem(at + ("ports",), "ports: a mapping of port -> value or \"{key}\""))
            return
        cls = spec.cls
        if cls is None:
            return
        declared = {p.name: p for p in cls.PORTS}
        for pname, value in ports.items():
            pat = at + ("ports", pname)
            port = declared.get(pname)
            if port is None:
                close = difflib.get_close_matches(str(pname), list(declared), n=1)
                hint = f"; did you mean {close[0]}?" if close else f"; ports: {', '.join(declared) or 'none'}"
                self.problems.append(where.problem(pat, f"{spec.type} has no port {pname!r}{hint}"))
                continue
            ref = parse_keyref(value)
            if ref is None and looks_like_keyref(value):
                self.problems.append(where.problem(pat, f"malformed remapping {value!r}: expected \"{{key}}\" or \"{{@key}}\""))
                continue
            if port.direction == "param":
                if ref is not None:
                    decl = self._tree_ports.get(ref.name) if not ref.root else None
                    if decl is None or decl.direction != "in":
                        ins = [n for n, d in self._tree_ports.items() if d.direction == "in"]
                        self.problems.append(where.problem(pat, f"{pname!r} is a param: a static value, not a key"
                                                           + (f", or an in port of this subtree ({', '.join(ins)})"
                                                              if ins else "")))
                        continue
                    if decl.type is not Any and not types_fit(decl.type, port.type):
                        self.problems.append(where.problem(pat, f"{pname!r} takes a {type_name(port.type)}, but "
                                                                f"port {ref.name!r} is a {type_name(decl.type)}"))
                        continue
                    spec.ports[pname] = ref  # the instance's constant for that port, when the tree is built
                    spec.port_marks[pname] = pat
                    spec.port_lines[pname] = where.where(pat)
                    continue
            elif port.direction == "out" and ref is None:
                self.problems.append(where.problem(pat, f"{pname!r} is an output: give a key \"{{name}}\" to write"))
                continue
            if ref is None:
                if not literal_matches(port.type, value):
                    self.problems.append(where.problem(pat, f"{pname!r} takes a {type_name(port.type)}, "
                                                            f"got {type(value).__name__} {value!r}"))
                    continue
                value = coerce_literal(port.type, value)
            spec.ports[pname] = ref if ref is not None else value
            spec.port_marks[pname] = pat
            spec.port_lines[pname] = where.where(pat)
        for port in cls.PORTS:
            if port.direction == "param" and port.required and port.name not in spec.ports \
                    and port.name not in ports:
                self.problems.append(where.problem(at + (("ports",) if "ports" in data else ()),
                                                   f"{spec.type} needs param {port.name!r} ({type_name(port.type)})"))

    # ------------------------------------------------------------ decorators
    def parse_decorations(self, data: dict, at: tuple, where: Locator) -> Decorations:
        d = Decorations()
        if "inverter" in data:
            if not isinstance(data["inverter"], bool):
                self.problems.append(where.problem(at + ("inverter",), "inverter is true or false"))
            else:
                d.inverter = data["inverter"]
        if "timeout" in data:
            t = data["timeout"]
            if not _is_number(t) or t <= 0:
                self.problems.append(where.problem(at + ("timeout",), f"timeout is a number of seconds > 0, not {t!r}"))
            else:
                d.timeout = float(t)
        if "retry" in data:
            r = data["retry"]
            if not isinstance(r, int) or isinstance(r, bool) or r < 1:
                self.problems.append(where.problem(at + ("retry",), f"retry is a number of attempts >= 1, not {r!r}"))
            else:
                d.retry = r
        if "repeat" in data:
            r = data["repeat"]
            if not isinstance(r, int) or isinstance(r, bool) or (r < 1 and r != -1):
                self.problems.append(where.problem(at + ("repeat",), f"repeat is a count >= 1 (or -1: forever), not {r!r}"))
            else:
                d.repeat = r
        if "while" in data and "guard" in data:
            self.problems.append(where.problem(at + ("guard",), "guard is another name for while: give one"))
        for key, attr in (("until", "until"), ("while", "while_"), ("guard", "while_"), ("skip_if", "skip_if")):
            if key in data:
                setattr(d, attr, conditions.parse(data[key], at + (key,), where, self.problems))
        for key in HOOK_KEYS:
            if key in data:
                hook = self.parse_hook(data[key], at + (key,), where)
                if hook is not None:
                    d.hooks[key] = hook
        return d

    def parse_hook(self, data: Any, at: tuple, where: Locator) -> Hook | None:
        if not isinstance(data, dict):
            self.problems.append(where.problem(at, "a hook is a mapping with set: {key: value}, unset: [key], log: text"))
            return None
        hook = Hook()
        for key, value in data.items():
            if key == "set":
                if not isinstance(value, dict):
                    self.problems.append(where.problem(at + ("set",), "set: a mapping of key -> value"))
                    continue
                for k, v in value.items():
                    ref = self._hook_key(k, at + ("set", k), where)
                    if ref is not None:
                        hook.set[ref] = v
            elif key == "unset":
                items = value if isinstance(value, list) else [value]
                for i, k in enumerate(items):
                    ref = self._hook_key(k, at + ("unset", i) if isinstance(value, list) else at + ("unset",), where)
                    if ref is not None:
                        hook.unset.append(ref)
            elif key == "log":
                hook.log = str(value)
            else:
                self.problems.append(where.problem(at + (key,), "unknown key in a hook (set, unset, log)"))
        return hook

    def _hook_key(self, key: Any, at: tuple, where: Locator) -> KeyRef | None:
        text = str(key)
        root = text.startswith("@")
        name = text[1:] if root else text
        if not KEY_NAME_RE.match(name):
            self.problems.append(where.problem(at, f"malformed key {text!r}: expected name or @name"))
            return None
        return KeyRef(name, root)

    # ------------------------------------------------------------ cross-checks
    def check_subtrees(self) -> None:
        """Every subtree instance names a known tree and only its declared ports, with fitting values."""
        for spec, where in self.subtree_nodes:
            at = spec.yaml_path
            tree = self.trees.get(spec.tree)
            if tree is None:
                if spec.tree in self.tree_names:
                    continue  # the tree itself is broken; its problems are reported
                close = difflib.get_close_matches(spec.tree, list(self.trees), n=1)
                hint = f"; did you mean {close[0]}?" if close else (f"; trees: {', '.join(sorted(self.trees))}")
                self.problems.append(where.problem(at + ("tree",), f"unknown subtree {spec.tree!r}{hint}"))
                continue
            for pname, value in spec.ports.items():
                decl = tree.ports.get(pname)
                pat = spec.port_marks[pname]
                if decl is None:
                    self.problems.append(where.problem(pat, f"tree {spec.tree!r} declares no port {pname!r}; "
                                                            f"ports: {', '.join(tree.ports) or 'none'}"))
                    continue
                if isinstance(value, KeyRef):
                    continue
                if decl.direction in ("out", "inout"):
                    what = "an output" if decl.direction == "out" else "an inout port"
                    self.problems.append(where.problem(pat, f"{pname!r} is {what}: give a key \"{{name}}\""))
                elif not literal_matches(decl.type, value):
                    self.problems.append(where.problem(pat, f"{pname!r} takes a {type_name(decl.type)}, got {value!r}"))
                else:
                    spec.ports[pname] = coerce_literal(decl.type, value)
            for decl in tree.ports.values():
                if decl.direction in ("in", "inout") and decl.default is REQUIRED and decl.name not in spec.ports:
                    self.problems.append(where.problem(at, f"subtree {spec.tree!r} needs its {decl.direction} "
                                                           f"port {decl.name!r}"))

    def check_recursion(self) -> None:
        """No tree instantiates itself, directly or through others."""
        edges: dict[str, list[NodeSpec]] = {name: [] for name in self.trees}
        for name, tree in self.trees.items():
            stack = [tree.root]
            while stack:
                node = stack.pop()
                if node.kind == "subtree" and node.tree in self.trees:
                    edges[name].append(node)
                stack.extend(node.children)
        reported: set[frozenset] = set()

        def visit(name: str, chain: tuple[str, ...]) -> None:
            for node in edges[name]:
                if node.tree in chain:
                    cycle = frozenset(chain[chain.index(node.tree):])
                    if cycle not in reported:  # one problem per cycle, at the instance that closes it
                        reported.add(cycle)
                        loop = " -> ".join(chain[chain.index(node.tree):] + (node.tree,))
                        where = self.locators[node.file]
                        self.problems.append(where.problem(node.yaml_path + ("tree",), f"subtree recursion: {loop}"))
                    continue
                visit(node.tree, chain + (node.tree,))

        for name in self.trees:
            visit(name, (name,))


def load_document(path: str | Path, require_main: bool = True) -> Document:
    """Read, include and validate a tree file; ConfigError with every problem found.

    A file without ``main:`` and without a tree named ``main`` is a library of
    subtrees: with ``require_main=False`` it validates (``Document.main`` is
    None); running one needs a main tree.
    """
    path = Path(path)
    loader = _FileLoader()
    data = loader.load_file(path, ())
    main: str | None = "main"
    if isinstance(data, dict):
        where = loader.locators.get(str(path))
        main = data.get("main", "main")
        if not require_main and "main" not in data and "main" not in loader.tree_names:
            main = None  # a library of subtrees
        elif not isinstance(main, str):
            loader.problems.append(where.problem(("main",), "main: the name of the tree to run"))
        elif main not in loader.tree_names and where is not None:
            loader.problems.append(where.problem(("main",) if "main" in data else ("trees",),
                                                 f"no tree named {main!r} to run; trees: "
                                                 f"{', '.join(sorted(loader.trees)) or 'none'}"))
    hardware = None
    if isinstance(data, dict) and "hardware" in data:
        hardware = data["hardware"]
        if not isinstance(hardware, str) or not hardware.strip():
            loader.problems.append(loader.locators[str(path)].problem(
                ("hardware",), "hardware: the profile to use by default (a name under trees/hardware, or a file)"))
            hardware = None
        elif "/" in hardware or hardware.endswith((".yaml", ".yml")):
            hardware = str((path.parent / hardware)) if not Path(hardware).is_absolute() else hardware
    loader.check_subtrees()
    loader.check_recursion()
    if loader.problems:
        raise ConfigError(_dedupe(loader.problems))
    return Document(path=str(path), main=main, trees=loader.trees, files=loader.files, hardware=hardware)


def _dedupe(problems: list[Problem]) -> list[Problem]:
    """Problems without repeats, in line order within each file (files in the order they were read)."""
    seen = set()
    out = []
    for p in problems:
        if p not in seen:
            seen.add(p)
            out.append(p)
    file_order = {}
    for p in out:
        file_order.setdefault(p.file, len(file_order))
    return sorted(out, key=lambda p: (file_order[p.file], p.line, p.col))

