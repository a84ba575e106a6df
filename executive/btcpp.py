"""Trees as BehaviorTree.CPP v4 XML: ``ironing export --btcpp`` (so Groot2 can show them) and
``ironing import --btcpp`` (the control-flow subset back to ``ironing-tree/1``).

The mapping (docs/trees.md, "BehaviorTree.CPP"):

- ``sequence``/``selector`` with ``memory: true`` are ``Sequence``/``Fallback``, with ``memory: false``
  ``ReactiveSequence``/``ReactiveFallback``; ``parallel`` is ``Parallel`` (``success_count`` -1: all, 1: one);
- decorator nodes are their BehaviorTree.CPP names (``RetryUntilSuccessful num_attempts``, ``Timeout msec``,
  ``Inverter``, ``Repeat num_cycles``, ``ForceSuccess``, ``ForceFailure``, ``RunOnce``, ``Delay delay_msec``,
  ``KeepRunningUntilFailure``), a ``switch`` is ``SwitchN`` with ``variable`` and ``case_1..case_N``;
- decorator attributes become those elements around the node, from the inside out; ``skip_if`` and
  ``while`` are the ``_skipIf`` / ``_while`` pre-conditions, hooks the ``_onSuccess`` / ``_onFailure`` /
  ``_onHalted`` scripts (``key:=value``), conditions ``ScriptCondition`` with ``code``; ``until`` has no
  BehaviorTree.CPP counterpart and is kept as an ``until`` attribute of ``Repeat``;
- a behaviour is an element named by its type with its ports as attributes (``{key}``, ``{@key}`` or the
  value); ``TreeNodesModel`` lists every behaviour type used and every subtree with their ports.

Import reads that subset (and ``Sequence``/``Fallback`` written by hand); any other element is an error
naming its line.
"""

from __future__ import annotations

import json
import re
import xml.etree.ElementTree as ET
from typing import Any

import yaml

from drivers.yamlsource import ConfigError, Problem
from skills.ports import REQUIRED, type_name

from . import conditions
from .loader import snake
from .spec import Decorations, Document, KeyRef, NodeSpec

DECORATOR_XML = {"retry": ("RetryUntilSuccessful", "num_attempts"), "timeout": ("Timeout", "msec"),
                 "inverter": ("Inverter", None), "repeat": ("Repeat", "num_cycles"),
                 "force_success": ("ForceSuccess", None), "force_failure": ("ForceFailure", None),
                 "run_once": ("RunOnce", None), "delay": ("Delay", "delay_msec"),
                 "keep_running_until_failure": ("KeepRunningUntilFailure", None)}
XML_DECORATOR = {tag: (kind, param) for kind, (tag, param) in DECORATOR_XML.items()}
XML_COMPOSITE = {"Sequence": ("sequence", True), "SequenceWithMemory": ("sequence", True),
                 "ReactiveSequence": ("sequence", False), "Fallback": ("selector", True),
                 "ReactiveFallback": ("selector", False)}
_OPS_CODE = {"==": "==", "!=": "!=", "<": "<", "<=": "<=", ">": ">", ">=": ">="}


# ------------------------------------------------------------------ export
def _text(value: Any) -> str:
    if isinstance(value, KeyRef):
        return value.text()
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float, str)):
        return str(value)
    return json.dumps(value)


def condition_code(cond: conditions.Condition) -> str:
    """A condition as BehaviorTree.CPP script (``key > 0``, ``@estop == false``, ``a && b``, ``!(a)``)."""
    if isinstance(cond, conditions.Compare):
        key = ("@" if cond.root else "") + ".".join((cond.key,) + cond.attrs)
        if cond.op in conditions.UNARY or cond.op in ("in", "not_in"):
            value = "" if cond.op in conditions.UNARY else " " + json.dumps(cond.value)
            return f"{key} {cond.op}{value}"
        value = cond.value
        text = json.dumps(value) if not isinstance(value, str) else f"'{value}'"
        return f"{key} {_OPS_CODE[cond.op]} {text}"
    if cond.kind == "not":
        return f"!({condition_code(cond.items[0])})"
    joiner = " && " if cond.kind == "all" else " || "
    return joiner.join(f"({condition_code(c)})" if isinstance(c, conditions.Combine) else condition_code(c)
                       for c in cond.items)


def _hook_script(hook) -> str:
    parts = [f"{k.text()[1:-1]}:={_text(v) if not isinstance(v, str) else repr(v)}" for k, v in hook.set.items()]
    parts += [f"{k.text()[1:-1]}:=''" for k in hook.unset]  # BehaviorTree.CPP scripts cannot unset: emptied
    return "; ".join(parts)


def _element(spec: NodeSpec, default_name: str | None) -> ET.Element:
    kind = spec.kind
    attrs: dict[str, str] = {}
    if kind == "sequence":
        el = ET.Element("Sequence" if spec.memory else "ReactiveSequence")
    elif kind == "selector":
        el = ET.Element("Fallback" if spec.memory else "ReactiveFallback")
    elif kind == "parallel":
        el = ET.Element("Parallel")
        attrs["success_count"] = {"all": "-1", "one": "1"}.get(spec.policy, str(len(spec.selected)))
        attrs["failure_count"] = "1"
        if spec.policy == "selected":
            attrs["selected"] = " ".join(spec.selected)
    elif kind == "switch":
        el = ET.Element(f"Switch{len(spec.cases)}")
        attrs["variable"] = spec.variable.text()
        attrs.update({f"case_{i}": _text(c) for i, c in enumerate(spec.cases, 1)})
    elif kind == "subtree":
        el = ET.Element("SubTree", ID=spec.tree)
        attrs.update({k: _text(v) for k, v in spec.ports.items()})
    elif kind == "condition":
        el = ET.Element("ScriptCondition", code=condition_code(spec.check))
    elif kind in DECORATOR_XML:
        tag, param = DECORATOR_XML[kind]
        el = ET.Element(tag)
        if param is not None:
            attrs[param] = str(round(spec.value * 1000)) if param.endswith("msec") else str(spec.value)
    else:
        el = ET.Element(spec.type)
        attrs.update({k: _text(v) for k, v in spec.ports.items()})
    if spec.name != default_name:
        el.set("name", spec.name)
    for k, v in attrs.items():
        el.set(k, v)
    for child in spec.children:
        el.append(_decorated(child, _default_name(child)))
    return el


def _default_name(spec: NodeSpec) -> str:
    return snake(spec.tree) if spec.kind == "subtree" else snake(spec.type)


def _decorated(spec: NodeSpec, default_name: str | None) -> ET.Element:
    """The node inside its attribute decorators, from the inside out (as the builder applies them)."""
    el = _element(spec, default_name)
    d: Decorations = spec.deco
    if d.skip_if is not None:
        el.set("_skipIf", condition_code(d.skip_if))
    if d.while_ is not None:
        el.set("_while", condition_code(d.while_))
    for event, attr in (("on_success", "_onSuccess"), ("on_failure", "_onFailure"), ("on_halted", "_onHalted")):
        if event in d.hooks:
            el.set(attr, _hook_script(d.hooks[event]))
    wraps = []
    if d.inverter:
        wraps.append(ET.Element("Inverter"))
    if d.timeout is not None:
        wraps.append(ET.Element("Timeout", msec=str(round(d.timeout * 1000))))
    if d.retry is not None:
        wraps.append(ET.Element("RetryUntilSuccessful", num_attempts=str(d.retry)))
    if d.repeat is not None or d.until is not None:
        w = ET.Element("Repeat", num_cycles=str(d.repeat if d.repeat is not None else -1))
        if d.until is not None:
            w.set("until", condition_code(d.until))
        wraps.append(w)
    for w in wraps:
        w.append(el)
        el = w
    return el


def _models(document: Document) -> ET.Element:
    models = ET.Element("TreeNodesModel")
    used: dict[str, type] = {}
    for tree in document.trees.values():
        stack = [tree.root]
        while stack:
            n = stack.pop()
            if n.kind == "action" and n.cls is not None:
                used[n.type] = n.cls
            stack.extend(n.children)
    for name in sorted(used):
        cls = used[name]
        el = ET.SubElement(models, "Action", ID=name)
        for port in cls.PORTS:
            tag = {"param": "input_port", "in": "input_port", "out": "output_port"}[port.direction]
            p = ET.SubElement(el, tag, name=port.name, type=type_name(port.type))
            if not port.required and port.default is not None and port.direction != "out":
                p.set("default", _text(port.default))
            p.text = port.doc or None
    for name, tree in sorted(document.trees.items()):
        if name == document.main:
            continue
        el = ET.SubElement(models, "SubTree", ID=name)
        for port in tree.ports.values():
            tag = {"in": "input_port", "out": "output_port", "inout": "inout_port"}[port.direction]
            p = ET.SubElement(el, tag, name=port.name, type=type_name(port.type))
            if port.default is not REQUIRED:
                p.set("default", _text(port.default))
            p.text = port.doc or None
    return models


def export_xml(document: Document) -> str:
    """The document (its trees and those it includes) as BehaviorTree.CPP v4 XML."""
    root = ET.Element("root", BTCPP_format="4", main_tree_to_execute=document.main or "")
    for name, tree in document.trees.items():
        bt = ET.SubElement(root, "BehaviorTree", ID=name)
        bt.append(_decorated(tree.root, tree.root.name))
    root.append(_models(document))
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


# ------------------------------------------------------------------ import
_COMPARE = re.compile(r"^\s*(@?[A-Za-z_][\w.]*)\s*(==|!=|<=|>=|<|>|exists|missing|truthy|falsy|in|not_in)\s*(.*?)\s*$")


def parse_code(code: str) -> dict:
    """A BehaviorTree.CPP condition script of the exported form back to an ironing condition mapping."""
    code = code.strip()
    if code.startswith("!(") and code.endswith(")"):
        return {"not": parse_code(code[2:-1])}
    for joiner, kind in (("&&", "all"), ("||", "any")):
        if joiner in code:
            return {kind: [parse_code(part.strip().removeprefix("(").removesuffix(")")) for part in code.split(joiner)]}
    m = _COMPARE.match(code)
    if m is None:
        raise ValueError(f"cannot read the condition {code!r} (KEY OP VALUE, && and || of them, !(...))")
    key, op, value = m.groups()
    out: dict = {"key": key, "op": op}
    if op not in conditions.UNARY:
        out["value"] = yaml.safe_load(value.replace("'", '"')) if value.startswith("'") else yaml.safe_load(value)
    return out


def _value(text: str, kind: str | None = None) -> Any:
    """An attribute's text as a value: a remapping stays text, as does anything of a ``str`` port."""
    if kind == "str" or text == "" or re.match(r"^\{@?[A-Za-z_]\w*\}$", text):
        return text
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def _hook(script: str) -> dict:
    sets = {}
    for part in filter(None, (p.strip() for p in script.split(";"))):
        key, _, value = part.partition(":=")
        sets[key.strip()] = _value(value.strip().strip("'"))
    return {"set": sets}


_PORT_TYPES: dict[str, dict[str, str]] = {}  # Action ID -> port -> type, from the file's TreeNodesModel


def _node(el: ET.Element, where: str) -> dict:
    tag, a = el.tag, dict(el.attrib)
    kids = list(el)
    node: dict[str, Any] = {}
    name = a.pop("name", None)
    pre = {k: a.pop(k) for k in ("_skipIf", "_while", "_onSuccess", "_onFailure", "_onHalted") if k in a}
    if tag in XML_COMPOSITE:
        kind, memory = XML_COMPOSITE[tag]
        node = {"type": kind, "memory": memory, "children": [_node(k, where) for k in kids]}
    elif tag == "Parallel":
        count = a.pop("success_count", "-1")
        node = {"type": "parallel", "policy": "all" if count == "-1" else "one" if count == "1" else "selected",
                "children": [_node(k, where) for k in kids]}
        if node["policy"] == "selected":
            node["selected"] = a.pop("selected", "").split()
        a.pop("failure_count", None)
    elif re.match(r"^Switch\d$", tag):
        n = int(tag[-1])
        node = {"type": "switch", "variable": a.pop("variable", ""),
                "cases": [_value(a.pop(f"case_{i}", "")) for i in range(1, n + 1)],
                "children": [_node(k, where) for k in kids]}
    elif tag == "Repeat" and "until" in a and len(kids) == 1 and name is None:  # the do-until loop attribute
        node = _node(kids[0], where)
        cycles = int(a.pop("num_cycles", "-1"))
        node.update({"until": parse_code(a.pop("until"))}, **({"repeat": cycles} if cycles != -1 else {}))
    elif tag in XML_DECORATOR:
        kind, param = XML_DECORATOR[tag]
        if len(kids) != 1:
            raise ValueError(f"{where}: <{tag}> has {len(kids)} children, not one")
        node = {"type": kind, "child": _node(kids[0], where)}
        if param is not None:
            value = int(a.pop(param, "1"))
            node["seconds" if param.endswith("msec") else "attempts" if kind == "retry" else "count"] = \
                value / 1000.0 if param.endswith("msec") else value
        if "until" in a:
            node["until"] = parse_code(a.pop("until"))
    elif tag == "SubTree":
        node = {"type": "subtree", "tree": a.pop("ID")}
        a.pop("_autoremap", None)
        if a:
            node["ports"] = {k: _value(v) for k, v in a.items()}
            a = {}
    elif tag == "ScriptCondition":
        node = {"type": "condition", "check": parse_code(a.pop("code", ""))}
    elif kids:
        raise ValueError(f"{where}: <{tag}> has children but is not a control node this subset knows")
    else:
        node = {"type": tag}
        if a:
            types = _PORT_TYPES.get(tag, {})
            node["ports"] = {k: _value(v, types.get(k)) for k, v in a.items()}
            a = {}
    if a:
        raise ValueError(f"{where}: <{tag}>: attributes this subset does not read: {', '.join(sorted(a))}")
    if name is not None:
        node = {"type": node.pop("type"), "name": name, **node}
    for attr, key in (("_skipIf", "skip_if"), ("_while", "while")):
        if attr in pre:
            node[key] = parse_code(pre[attr])
    for attr, key in (("_onSuccess", "on_success"), ("_onFailure", "on_failure"), ("_onHalted", "on_halted")):
        if attr in pre:
            node[key] = _hook(pre[attr])
    return node


def import_xml(text: str, source: str = "<xml>") -> dict:
    """BehaviorTree.CPP v4 XML (the subset :func:`export_xml` writes) as an ``ironing-tree/1`` mapping."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as e:
        line, col = e.position
        raise ConfigError([Problem(source, line, col + 1, "", f"not XML: {e}")]) from None
    if root.tag != "root":
        raise ConfigError([Problem(source, 1, 1, "", "a BehaviorTree.CPP file has a <root> element")])
    _PORT_TYPES.clear()
    for model in root.iter("Action"):
        _PORT_TYPES[model.get("ID", "")] = {p.get("name"): p.get("type") for p in model}
    ports: dict[str, dict] = {}
    for model in root.iter("SubTree"):
        if model.get("ID") and any(c.tag.endswith("_port") for c in model):
            ports[model.get("ID")] = {
                p.get("name"): {k: v for k, v in (("direction", {"input_port": "in", "output_port": "out",
                                                                  "inout_port": "inout"}[p.tag]),
                                                   ("type", p.get("type") if p.get("type") in (
                                                       "any", "int", "float", "bool", "str", "list", "dict")
                                                    else "any"),
                                                   ("default", _value(p.get("default"))
                                                    if p.get("default") is not None else None),
                                                   ("doc", (p.text or "").strip() or None)) if v is not None}
                for p in model if p.tag.endswith("_port")}
    trees = {}
    for bt in root.findall("BehaviorTree"):
        name = bt.get("ID")
        kids = list(bt)
        if not name or len(kids) != 1:
            raise ConfigError([Problem(source, 0, 0, "", f"<BehaviorTree ID={name!r}> needs an ID and one root")])
        try:
            node = _node(kids[0], f"{source}: tree {name}")
        except (ValueError, KeyError) as e:
            raise ConfigError([Problem(source, 0, 0, "", str(e).strip("'"))]) from None
        node.pop("name", None)
        trees[name] = {"root": node}
        if name in ports:
            trees[name] = {"ports": ports[name], "root": node}
    if not trees:
        raise ConfigError([Problem(source, 0, 0, "", "no <BehaviorTree> in the file")])
    doc = {"format": "ironing-tree/1"}
    main = root.get("main_tree_to_execute") or next(iter(trees))
    doc["main"] = main
    doc["trees"] = trees
    return doc
