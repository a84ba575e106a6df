"""The JSON Schema of ``ironing-tree/1`` for editors (completion, early red squiggles).

The schema checks the shape of a file; ``ironing validate`` remains the
authority (it also knows each behaviour's ports, subtree references and
include files). The shipped copy is ``executive/ironing-tree-1.schema.json``
(control node types only, so that adding a skill needs no regeneration);
``ironing nodes --schema`` prints one that also offers the behaviour types
registered on this machine. Point an editor at it, e.g. for VS Code's YAML
extension: ``# yaml-language-server: $schema=<path>/ironing-tree-1.schema.json``.
"""

from __future__ import annotations

import json
from pathlib import Path

from .conditions import OPS
from .spec import ALIASES, CONTROL_TYPES, FORMAT, PARALLEL_POLICIES

SCHEMA_PATH = Path(__file__).resolve().parent / "ironing-tree-1.schema.json"


def behaviour_ports(name: str) -> dict:
    """The ``if type == name then ports: {its port names}`` rule of one behaviour type (for completion)."""
    from skills.ports import type_name

    from .registry import behaviour_class

    cls = behaviour_class(name)
    ports = {p.name: {"description": f"{p.direction}, {type_name(p.type)}"
                      + ("" if p.required else f", default {p.default!r}") + (f": {p.doc}" if p.doc else "")}
             for p in cls.PORTS}
    return {"if": {"properties": {"type": {"const": name}}, "required": ["type"]},
            "then": {"properties": {"ports": {"properties": ports, "additionalProperties": False,
                                              "description": cls.doc()}}}}


def tree_schema(behaviours: list[str], ports: bool = False) -> dict:
    """The schema, with ``behaviours`` offered as node types (and, with ``ports``, each one's port names)."""
    name = {"type": "string", "pattern": "^[A-Za-z_][A-Za-z0-9_-]*$"}
    key_ref = {"type": "string", "pattern": r"^\{@?[A-Za-z_][A-Za-z0-9_]*\}$"}
    compare = {
        "type": "object", "additionalProperties": False, "required": ["key", "op"],
        "properties": {
            "key": {"type": "string", "pattern": r"^@?[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$",
                    "description": "blackboard key in this scope, @key for the root scope, .attr for attributes"},
            "op": {"enum": list(OPS)},
            "value": {"description": "what to compare with (not for exists/missing/truthy/falsy)"},
        },
    }
    condition = {"oneOf": [
        compare,
        {"type": "object", "additionalProperties": False, "required": ["all"],
         "properties": {"all": {"type": "array", "minItems": 1, "items": {"$ref": "#/$defs/condition"}}}},
        {"type": "object", "additionalProperties": False, "required": ["any"],
         "properties": {"any": {"type": "array", "minItems": 1, "items": {"$ref": "#/$defs/condition"}}}},
        {"type": "object", "additionalProperties": False, "required": ["not"],
         "properties": {"not": {"$ref": "#/$defs/condition"}}},
    ]}
    hook_key = {"type": "string", "pattern": "^@?[A-Za-z_][A-Za-z0-9_]*$"}
    hook = {"type": "object", "additionalProperties": False, "properties": {
        "set": {"type": "object", "propertyNames": hook_key},
        "unset": {"oneOf": [hook_key, {"type": "array", "items": hook_key}]},
        "log": {"type": "string"}}}
    types = list(CONTROL_TYPES) + sorted(ALIASES) + sorted(behaviours)
    node = {
        "type": "object", "additionalProperties": False, "required": ["type"],
        "properties": {
            "type": {"anyOf": [{"enum": types},
                               {"type": "string", "pattern": r"^[A-Za-z_][\w.]*(:[A-Za-z_]\w*)?$"}],
                     "description": "a control node, a registered behaviour (ironing nodes) or module:Class"},
            "name": {**name, "description": "unique among siblings; the node's path is parent/name"},
            "doc": {"type": "string"},
            "memory": {"type": "boolean", "description": "sequence/selector: resume the running child (true)"},
            "children": {"type": "array", "minItems": 1, "items": {"$ref": "#/$defs/node"}},
            "child": {"$ref": "#/$defs/node", "description": "retry / timeout / inverter / repeat nodes: the node"},
            "attempts": {"type": "integer", "minimum": 1, "description": "retry node: runs in all"},
            "seconds": {"type": "number", "exclusiveMinimum": 0, "description": "timeout node: on the executive's clock"},
            "count": {"anyOf": [{"type": "integer", "minimum": 1}, {"const": -1}], "description": "repeat node"},
            "variable": {**key_ref, "description": "switch: the key whose value picks the child"},
            "cases": {"type": "array", "minItems": 1, "description": "switch: one value per child but the last"},
            "policy": {"enum": list(PARALLEL_POLICIES)},
            "synchronise": {"type": "boolean"},
            "selected": {"type": "array", "items": name},
            "tree": {**name, "description": "subtree: the tree definition to instantiate"},
            "ports": {"type": "object", "propertyNames": {"pattern": "^[A-Za-z_][A-Za-z0-9_]*$"},
                      "additionalProperties": {"description": "a value, \"{key}\" or \"{@key}\""}},
            "check": {"$ref": "#/$defs/condition"},
            "inverter": {"type": "boolean"},
            "timeout": {"type": "number", "exclusiveMinimum": 0, "description": "seconds on the executive's clock"},
            "retry": {"type": "integer", "minimum": 1, "description": "attempts in all"},
            "repeat": {"anyOf": [{"type": "integer", "minimum": 1}, {"const": -1}]},
            "until": {"$ref": "#/$defs/condition"},
            "while": {"$ref": "#/$defs/condition"},
            "guard": {"$ref": "#/$defs/condition", "description": "another name for while"},
            "skip_if": {"$ref": "#/$defs/condition"},
            "on_success": {"$ref": "#/$defs/hook"},
            "on_failure": {"$ref": "#/$defs/hook"},
            "on_halted": {"$ref": "#/$defs/hook"},
        },
        "allOf": [
            {"if": {"properties": {"type": {"enum": ["sequence", "selector", "fallback", "Sequence", "Fallback"]}},
                    "required": ["type"]},
             "then": {"required": ["memory", "children"]}},
            {"if": {"properties": {"type": {"enum": ["ReactiveSequence", "ReactiveFallback", "SequenceWithMemory"]}},
                    "required": ["type"]},
             "then": {"required": ["children"]}},
            {"if": {"properties": {"type": {"enum": ["switch", "Switch"]}}, "required": ["type"]},
             "then": {"required": ["variable", "cases", "children"]}},
            {"if": {"properties": {"type": {"enum": ["delay", "Delay"]}}, "required": ["type"]},
             "then": {"required": ["child", "seconds"]}},
            {"if": {"properties": {"type": {"enum": ["force_success", "ForceSuccess", "force_failure", "ForceFailure",
                                                      "run_once", "RunOnce", "keep_running_until_failure",
                                                      "KeepRunningUntilFailure"]}}, "required": ["type"]},
             "then": {"required": ["child"]}},
            {"if": {"properties": {"type": {"const": "parallel"}}, "required": ["type"]},
             "then": {"required": ["policy", "children"]}},
            {"if": {"properties": {"type": {"const": "subtree"}}, "required": ["type"]},
             "then": {"required": ["tree"]}},
            {"if": {"properties": {"type": {"const": "condition"}}, "required": ["type"]},
             "then": {"required": ["check"]}},
            {"if": {"properties": {"type": {"enum": ["retry", "Retry", "RetryUntilSuccessful"]}}, "required": ["type"]},
             "then": {"required": ["child", "attempts"]}},
            {"if": {"properties": {"type": {"enum": ["timeout", "Timeout"]}}, "required": ["type"]},
             "then": {"required": ["child", "seconds"]}},
            {"if": {"properties": {"type": {"enum": ["inverter", "Inverter"]}}, "required": ["type"]},
             "then": {"required": ["child"]}},
            {"if": {"properties": {"type": {"enum": ["repeat", "Repeat"]}}, "required": ["type"]},
             "then": {"required": ["child", "count"]}},
        ],
    }
    if ports:
        from .registry import UnknownBehaviour

        for b in sorted(behaviours):
            try:
                node["allOf"].append(behaviour_ports(b))
            except UnknownBehaviour:  # a plugin that cannot be imported here: offered by name only
                pass
    port_decl = {"oneOf": [
        {"enum": ["in", "out", "inout"]},
        {"type": "object", "additionalProperties": False, "required": ["direction"], "properties": {
            "direction": {"enum": ["in", "out", "inout"]},
            "type": {"enum": ["any", "int", "float", "bool", "str", "list", "dict"]},
            "default": {}, "doc": {"type": "string"}}},
    ]}
    tree = {"type": "object", "additionalProperties": False, "required": ["root"], "properties": {
        "doc": {"type": "string"},
        "ports": {"type": "object", "additionalProperties": {"$ref": "#/$defs/port"}},
        "root": {"$ref": "#/$defs/node"}}}
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": "urn:ironing-executive:ironing-tree-1",
        "title": FORMAT,
        "description": "A behaviour tree file of the ironing executive (docs/trees.md).",
        "type": "object", "additionalProperties": False, "required": ["format", "trees"],
        "properties": {
            "format": {"const": FORMAT},
            "doc": {"type": "string"},
            "main": {**name, "description": "the tree to run (default: main)"},
            "hardware": {"type": "string", "description": "the profile to use when --hardware is not given"},
            "include": {"oneOf": [{"type": "string"}, {"type": "array", "items": {"type": "string"}}],
                        "description": "tree files whose trees this one may use, relative to this file"},
            "trees": {"type": "object", "minProperties": 1, "propertyNames": name,
                      "additionalProperties": {"$ref": "#/$defs/tree"}},
        },
        "$defs": {"node": node, "tree": tree, "port": port_decl, "condition": condition, "hook": hook,
                  "keyref": key_ref},
    }


def render(behaviours: list[str], ports: bool = True) -> str:
    return json.dumps(tree_schema(behaviours, ports), indent=2, ensure_ascii=False) + "\n"
