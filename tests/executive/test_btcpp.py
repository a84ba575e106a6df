"""Trees as BehaviorTree.CPP users write them: its node names, InOut ports, params from subtree ports, XML export
and import (a fixed point, a run that ticks the same), Graphviz rendering, and the command line's manners."""

from __future__ import annotations

import io
import json
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import jsonschema
import pytest
import yaml

from drivers.yamlsource import ConfigError
from executive.btcpp import export_xml, import_xml
from executive.cli import main
from executive.loader import load_document
from executive.render import tree_dot
from executive.runner import run_tree
from executive.treeschema import render as schema_text

ROOT = Path(__file__).resolve().parents[2]
NAMES = """
trees:
  main:
    root:
      type: SequenceWithMemory
      children:
        - {type: SetValue, name: mode, ports: {value: slide, key: "{mode}"}}
        - type: Switch
          name: pick
          variable: "{mode}"
          cases: [press, slide]
          children:
            - {type: Fail, name: pressing}
            - {type: subtree, name: sliding, tree: Slide, ports: {settle: 0.2, count: "{n}"}}
            - {type: Fail, name: unknown}
        - {type: ForceSuccess, child: {type: Fail, name: oops}}
        - {type: RunOnce, child: {type: Increment, name: once, ports: {value: "{n}", result: "{n}"}}}
        - {type: Delay, seconds: 0.3, child: {type: Log, name: later, ports: {message: later}}}
        - {type: Inverter, child: {type: ForceFailure, child: {type: Succeed}}}
        - type: ReactiveFallback
          children:
            - {type: KeepRunningUntilFailure, child: {type: FailTimes, ports: {times: 0, ticks: 1}}, timeout: 0.25}
            - {type: Succeed, name: after}
  Slide:
    ports:
      settle: {direction: in, type: float, default: 0.1}
      count: {direction: inout, type: int}
    root:
      type: sequence
      memory: true
      children:
        - {type: SetValue, ports: {value: 5, key: "{count}"}}
        - {type: Wait, name: settle, ports: {seconds: "{settle}"}}
"""


def test_behaviortree_cpp_names_run_with_their_semantics(tree_file, none_profile):
    out = io.StringIO()
    result = run_tree(tree_file(NAMES), hardware=none_profile, fast=True, out=out, max_ticks=100)
    text = out.getvalue()
    assert result.exit_code == 0, text
    assert result.blackboard["/n"] == 6  # the inout port wrote 5 into the instance's key; RunOnce added 1 once
    assert "main/pick/sliding/settle: INVALID -> RUNNING: 0.20 s left" in text  # the param took the port's value
    assert "main/force_success: INVALID -> SUCCESS" in text and "main/inverter: INVALID -> SUCCESS" in text
    assert "main/delay: INVALID -> RUNNING: 0.30 s before later starts" in text
    assert "main/selector/keep_running_until_failure: RUNNING -> FAILURE: timed out after 0.25 s" in text and result.ticks >= 8


def test_validation_of_the_new_names_and_hints(tree_file):
    bad = tree_file("""
trees:
  main:
    root:
      type: ReactiveSequence
      memory: true
      children:
        - {type: Switch, variable: "{m}", cases: [a], children: [{type: Succeed}]}
        - {type: Wait, ports: {seconds: "{x}"}}
""")
    with pytest.raises(ConfigError) as e:
        load_document(bad)
    text = str(e.value)
    assert "a ReactiveSequence has memory: false by its name; remove memory:" in text
    assert "a switch of 1 case(s) has 2 children (the last is the default), not 1" in text
    assert "'seconds' is a param: a static value, not a key" in text


def test_export_import_is_a_fixed_point_and_the_import_runs_the_same(tmp_path):
    demo = load_document(ROOT / "trees" / "demo.yaml")
    xml = export_xml(demo)
    root = ET.fromstring(xml)
    assert root.get("BTCPP_format") == "4" and root.get("main_tree_to_execute") == "main"
    assert root.find(".//RetryUntilSuccessful[@num_attempts='3']/FailTimes[@name='capture']") is not None
    assert root.find(".//TreeNodesModel/Action[@ID='Wait']/input_port[@name='seconds']") is not None
    imported = tmp_path / "demo.yaml"
    imported.write_text(yaml.safe_dump(import_xml(xml), sort_keys=False))
    assert export_xml(load_document(imported)) == xml
    mission = load_document(ROOT / "trees" / "ironing.yaml")
    again = tmp_path / "mission.yaml"
    again.write_text(yaml.safe_dump(import_xml(export_xml(mission)), sort_keys=False))
    assert export_xml(load_document(again)) == export_xml(mission)
    a = run_tree(ROOT / "trees" / "demo.yaml", fast=True, out=io.StringIO())
    b = run_tree(imported, hardware="none", fast=True, out=io.StringIO())
    assert (a.ticks, a.outcome, a.blackboard["/passes"]) == (b.ticks, b.outcome, b.blackboard["/passes"])
    with pytest.raises(ConfigError, match="not XML"):
        import_xml("<root><BehaviorTree", "x.xml")


def test_render_writes_dot_and_svg(tmp_path, capsys):
    dot = tree_dot(load_document(ROOT / "trees" / "demo.yaml"))
    assert dot.startswith("digraph tree {") and 'subgraph cluster_' in dot and "retry 3" in dot
    assert main(["render", "trees/demo.yaml", "--out", str(tmp_path / "t.dot")]) == 0
    assert (tmp_path / "t.dot").read_text() == dot
    assert main(["render", "trees/demo.yaml", "--out", str(tmp_path / "t.txt")]) == 2
    assert "--out ends in one of .dot, .svg, .png, .pdf" in capsys.readouterr().err
    if subprocess.run(["which", "dot"], capture_output=True).returncode == 0:
        assert main(["render", "trees/ironing.yaml", "--out", str(tmp_path / "t.svg")]) == 0
        svg = ET.parse(tmp_path / "t.svg").getroot()
        assert svg.tag.endswith("svg") and "MountSweep" in (tmp_path / "t.svg").read_text()


def test_the_command_line_suggests_and_says_its_version(capsys):
    done = subprocess.run([sys.executable, "-m", "executive.cli", "run", "trees/demo.yaml", "--fats"], cwd=ROOT,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and "unrecognized arguments: --fats; did you mean --fast?" in done.stderr
    with pytest.raises(SystemExit):
        main(["--version"])
    assert capsys.readouterr().out.startswith("ironing ")
    assert main(["validate", "tests/scenarios/clean.expect.yaml"]) == 0
    assert "skipped (an expectation file" in capsys.readouterr().out


def test_the_schema_gives_each_behaviour_its_port_names():
    from executive.registry import names

    schema = json.loads(schema_text(names()))
    validator = jsonschema.Draft202012Validator(schema)
    tree = {"format": "ironing-tree/1", "trees": {"main": {"root": {"type": "Wait", "ports": {"seconds": 1}}}}}
    assert validator.is_valid(tree)
    tree["trees"]["main"]["root"]["ports"] = {"secs": 1}
    assert not validator.is_valid(tree)
    assert validator.is_valid(yaml.safe_load("format: ironing-tree/1\n" + NAMES))
