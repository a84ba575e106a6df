"""Validation: every error class, reported as file:line:col: YAML path: message, all at once."""

from __future__ import annotations

import pytest

from drivers.yamlsource import ConfigError
from executive.loader import load_document


def problems(path):
    with pytest.raises(ConfigError) as e:
        load_document(path)
    return e.value.problems


def one(path, fragment):
    """The single problem mentioning ``fragment``."""
    found = [p for p in problems(path) if fragment in p.message]
    assert len(found) == 1, [str(p) for p in problems(path)]
    return found[0]


SEQ = """
trees:
  main:
    root:
      type: sequence
      memory: true
      children:
{children}
"""


def seq(children: str) -> str:
    return SEQ.format(children="\n".join("        " + line for line in children.strip("\n").splitlines()))


def test_unknown_node_type_names_line_and_suggests(tree_file):
    path = tree_file(seq("- {type: Wiat, ports: {seconds: 1}}"))
    p = one(path, "unknown node type 'Wiat'")
    assert (p.line, p.path) == (8, "trees.main.root.children[0].type")
    assert "did you mean Wait" in p.message
    assert str(p).startswith(f"{path}:8:")


def test_unknown_and_missing_parameter(tree_file):
    path = tree_file(seq("""
- type: Wait
  ports: {secs: 1}
- type: Log
"""))
    unknown = one(path, "no port 'secs'")
    assert unknown.line == 9 and unknown.path == "trees.main.root.children[0].ports.secs"
    missing = one(path, "needs param 'message'")
    assert missing.line == 10


def test_wrong_types(tree_file):
    path = tree_file(seq("""
- {type: Wait, name: a, ports: {seconds: fast}}
- {type: Wait, name: b, ports: {seconds: 1}, retry: 0}
- {type: Wait, name: c, ports: {seconds: 1}, timeout: -2}
- {type: sequence, memory: maybe, children: [{type: Wait}]}
"""))
    msgs = {p.line: p.message for p in problems(path)}
    assert "'seconds' takes a float, got str" in msgs[8]
    assert "retry is a number of attempts >= 1" in msgs[9]
    assert "timeout is a number of seconds > 0" in msgs[10]
    assert "memory is true or false" in msgs[11]


def test_unknown_subtree_and_undeclared_port(tree_file):
    path = tree_file("""
trees:
  main:
    root:
      type: sequence
      memory: true
      children:
        - {type: subtree, tree: Scna}
        - type: subtree
          tree: Scan
          ports: {frames: 3, colour: "{c}"}
  Scan:
    ports:
      frames: {direction: in, type: int}
    root: {type: Wait}
""")
    unknown = one(path, "unknown subtree 'Scna'")
    assert unknown.line == 8 and "did you mean Scan" in unknown.message
    port = one(path, "declares no port 'colour'")
    assert port.line == 11 and port.path == "trees.main.root.children[1].ports.colour"


def test_subtree_port_types_and_required_ports(tree_file):
    path = tree_file("""
trees:
  main:
    root:
      type: sequence
      memory: true
      children:
        - {type: subtree, tree: Scan, ports: {frames: many}}
        - {type: subtree, name: second, tree: Scan, ports: {result: 3}}
  Scan:
    ports:
      frames: {direction: in, type: int}
      result: {direction: out, type: bool}
    root: {type: Wait}
""")
    assert one(path, "'frames' takes a int").line == 8
    assert one(path, "'result' is an output").line == 9
    assert one(path, "needs its in port 'frames'").line == 9


def test_include_cycle_and_missing_include(tree_file, tmp_path):
    a = tree_file("""
include: [b.yaml, nowhere.yaml]
trees:
  main:
    root: {type: subtree, tree: B}
""", "a.yaml")
    tree_file("""
include: [a.yaml]
trees:
  B:
    root: {type: Wait}
""", "b.yaml")
    cycle = one(a, "include cycle")
    assert cycle.file.endswith("b.yaml") and cycle.line == 2
    assert "a.yaml -> b.yaml -> a.yaml" in cycle.message
    missing = one(a, "does not exist")
    assert missing.file.endswith("a.yaml") and missing.line == 2 and missing.path == "include[1]"


def test_duplicate_names_keys_and_trees(tree_file):
    path = tree_file(seq("""
- {type: Wait, name: settle}
- {type: Wait, name: settle}
- {type: Wait}
- {type: Wait}
"""))
    dups = [p for p in problems(path) if "duplicate name" in p.message]
    assert [p.line for p in dups] == [9, 11]
    path = tree_file("""
trees:
  main:
    root: {type: Wait}
    root: {type: Log}
""", "dupkey.yaml")
    assert [(p.line, p.message) for p in problems(path)] == [(5, "duplicate key")]


def test_malformed_condition_keys_and_ops(tree_file):
    path = tree_file(seq("""
- {type: condition, name: a, check: {key: "two words", op: "==", value: 1}}
- {type: condition, name: b, check: {key: x, op: "=~", value: 1}}
- {type: condition, name: c, check: {key: x, op: exists, value: 1}}
- {type: Wait, name: d, while: {any: []}}
- {type: Wait, name: e, skip_if: {key: "@@x", op: truthy}}
"""))
    msgs = {p.line: p.message for p in problems(path)}
    assert "malformed key 'two words'" in msgs[8]
    assert "op is one of" in msgs[9]
    assert "takes no value" in msgs[10]
    assert "non-empty list" in msgs[11]
    assert "malformed key '@@x'" in msgs[12]


def test_remapping_rules(tree_file):
    path = tree_file(seq("""
- {type: Reader, name: a, ports: {source: "{bad key}"}}
- {type: Reader, name: b, ports: {copy: 3}}
- {type: Wait, name: c, ports: {seconds: "{s}"}}
"""))
    msgs = {p.line: p.message for p in problems(path)}
    assert "malformed remapping" in msgs[8]
    assert "is an output" in msgs[9]
    assert "is a param" in msgs[10]


def test_structure_errors(tree_file):
    path = tree_file("""
trees:
  main:
    root:
      type: sequence
      name: top
      children: []
  Other:
    root:
      type: parallel
      policy: selected
      selected: [nobody]
      children: [{type: Wait}]
""")
    msgs = [(p.line, p.message) for p in problems(path)]
    assert any(line == 6 and "root node takes the tree's" in m for line, m in msgs)
    assert any(line == 4 and "needs memory" in m for line, m in msgs)
    assert any(line == 7 and "non-empty list" in m for line, m in msgs)
    assert any(line == 12 and "no child named 'nobody'" in m for line, m in msgs)


def test_subtree_recursion(tree_file):
    path = tree_file("""
trees:
  main:
    root: {type: subtree, tree: A}
  A:
    root: {type: subtree, tree: B}
  B:
    root: {type: subtree, tree: A}
""")
    p = one(path, "subtree recursion")
    assert "A -> B -> A" in p.message or "B -> A -> B" in p.message


def test_malformed_yaml_reports_the_parser_line(tree_file):
    path = tree_file("trees:\n  main:\n    root: {type: Wait\n  x: 1\n")
    (p,) = problems(path)
    assert p.message.startswith("malformed YAML") and p.line == 5


def test_every_error_is_reported_at_once(tree_file):
    path = tree_file("""
format: ironing-tree/2
trees:
  main:
    root:
      type: sequence
      memory: true
      extra: 1
      children:
        - {type: Nope}
        - {type: Wait, ports: {seconds: x}}
        - {type: subtree, tree: Missing}
""")
    assert len(problems(path)) == 5


def test_wrong_format_and_missing_main(tree_file):
    path = tree_file("format: something\ntrees:\n  Other:\n    root: {type: Wait}\n")
    msgs = [p.message for p in problems(path)]
    assert any("expected format: ironing-tree/1" in m for m in msgs)
    assert any("no tree named 'main'" in m for m in msgs)


def test_behaviour_types_from_entry_points_and_module_strings(tree_file, monkeypatch):
    from importlib.metadata import EntryPoint

    from executive import registry
    from skills.common import Log

    monkeypatch.setattr(registry, "entry_points", lambda group: [
        EntryPoint("Shout", "skills.common:Log", group), EntryPoint("Broken", "no_such_pkg.mod:X", group)])
    assert registry.behaviour_class("Shout") is Log and "Shout" in registry.names()
    path = tree_file(seq("""
- {type: Shout, name: a, ports: {message: hi}}
- {type: "skills.common:Log", name: b, ports: {message: hi}}
- {type: Broken, name: c}
- {type: "skills.common:Nope", name: d}
- {type: Sequence, name: e, memory: true, children: [{type: Log, ports: {message: x}}]}
"""))
    msgs = {p.line: p.message for p in problems(path)}
    assert set(msgs) == {10, 11}
    assert "cannot be loaded: ModuleNotFoundError" in msgs[10] and "skills.common has no Nope" in msgs[11]


def test_ports_of_different_types_on_one_key(tree_file):
    from executive.builder import build_tree

    path = tree_file("""
trees:
  main:
    root:
      type: sequence
      memory: true
      children:
        - {type: Reader, name: a, ports: {source: "{n}", copy: "{m}"}}
        - {type: Log, name: b, ports: {message: hi}}
        - {type: subtree, name: s, tree: T, ports: {text: "{m}"}}
        - {type: Increment, name: c, ports: {value: "{m}", result: "{m}"}}
  T:
    ports:
      text: {direction: in, type: str}
    root: {type: Log, ports: {message: x}}
""")
    with pytest.raises(ConfigError) as e:
        build_tree(load_document(path))
    (p,) = e.value.problems
    assert p.line == 10 and p.path == "trees.main.root.children[2].ports.text"
    assert p.message.startswith("blackboard key /m is a str here but a int for main/a (Reader.copy)")


def test_a_file_of_subtrees_validates_as_a_library(tree_file, capsys):
    from executive.cli import main

    lib = tree_file("trees:\n  Greet:\n    root: {type: Log, ports: {message: hi}}\n", "lib.yaml")
    assert main(["validate", str(lib)]) == 0
    assert "ok (1 tree, a library: no main tree)" in capsys.readouterr().out
    assert main(["run", str(lib), "--fast", "--hardware", "none"]) == 2
    assert "no tree named 'main' to run; trees: Greet" in capsys.readouterr().err


def test_port_declarations_of_odd_shapes(tree_file):
    path = tree_file("""
trees:
  main:
    root: {type: subtree, tree: T, ports: {a: 1}}
  T:
    ports:
      a: {direction: in, type: {int: 1}}
      b: {direction: sideways}
      c: 5
    root: {type: Wait}
""")
    msgs = {p.line: p.message for p in problems(path)}
    assert "unknown type {'int': 1}" in msgs[7]
    assert "direction is in, out or inout" in msgs[8]
    assert "a port is {direction: in|out" in msgs[9]
