"""Reports and logs are data: structured JSON (never a repr), a tick log that grows linearly, shipped schemas."""

from __future__ import annotations

import io
import json
import math
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import jsonschema
import numpy as np
import py_trees

from executive import ticklog
from executive.console import BEHIND_WARNING, ConsoleStream, Reporter
from executive.jsondata import jsonable
from executive.mission_report import schema as report_schema
from executive.replay import Replay
from executive.runner import run_tree

ROOT = Path(__file__).resolve().parents[2]


@dataclass
class Leaf:
    pose: np.ndarray
    label: str


@dataclass
class Node:
    child: object
    items: list


class WithToJson:
    def to_json(self):
        return {"format": "x/1", "values": [np.float32(1.5), float("nan")]}


class Opaque:
    def __init__(self):
        self.name = "lamp"
        self.level = 3
        self.driver = object()  # not dragged along


def _no_repr(value) -> bool:
    if isinstance(value, dict):
        return "repr" not in value and all(_no_repr(v) for v in value.values())
    if isinstance(value, list):
        return all(_no_repr(v) for v in value)
    return True


def test_jsonable_renders_every_depth_structured():
    deep = Node(Node(Node(Node(Node(Leaf(np.eye(4), "x"), [{"a": {"b": [1, 2]}}]), []), []), []), [])
    out = jsonable({"deep": deep, "big": np.zeros((480, 640), np.float32), "obj": WithToJson(), "o": Opaque(),
                    "t": (1, 2), "s": "x" * 5000})
    assert _no_repr(out) and json.dumps(out, allow_nan=False)
    leaf = out["deep"]["child"]["child"]["child"]["child"]["child"]
    assert leaf == {"type": "Leaf", "pose": np.eye(4).tolist(), "label": "x"}  # a 4x4 pose stays a matrix
    assert out["big"] == {"ndarray": [480, 640], "dtype": "float32", "min": 0.0, "max": 0.0}
    assert out["obj"] == {"format": "x/1", "values": [1.5, "nan"]}
    assert out["o"] == {"type": f"{__name__}.Opaque", "name": "lamp", "level": 3}
    assert len(out["s"]) == 5000  # never cut
    loop: list = []
    loop.append(loop)
    assert jsonable(loop) == [{"cycle": "list"}]


def test_writes_are_logged_as_changes_so_the_log_grows_linearly():
    enc = ticklog.WriteEncoder()
    storage: dict = {}
    records, sizes = [], []
    for n in range(1, 41):
        records = records + [{"iteration": n, "done": [{"action": f"iron wrinkle {n}", "robot_time": 1.5}]}]
        entry = enc.encode({"key": "/iterations", "by": "end", "op": "WRITE", "new": records})
        sizes.append(len(json.dumps(entry)))
        ticklog.apply_write(storage, entry)
        assert storage["/iterations"] == jsonable(records)
    assert "new" in enc.encode({"key": "/x", "by": "a", "op": "INITIALISED", "new": [1]})
    assert enc.encode({"key": "/x", "by": "a", "op": "WRITE", "new": [1]})["same"] is True
    assert max(sizes[1:]) - min(sizes[1:]) < 10  # each iteration costs its own record, not the whole list


def test_a_run_logs_schema_valid_lines_that_replay_to_the_blackboard(tmp_path):
    log = tmp_path / "ticks.jsonl"
    result = run_tree(ROOT / "trees" / "demo.yaml", fast=True, log_path=log, report_dir=tmp_path, out=io.StringIO())
    validator = jsonschema.Draft202012Validator(ticklog.schema())
    lines = [json.loads(line) for line in log.read_text().splitlines()]
    for line in lines:
        validator.validate(line)
    data = ticklog.read_log(log)
    replay = Replay(data, io.StringIO())
    replay.goto(len(data.records) - 1)
    live = {k: jsonable(v) for k, v in result.blackboard.items()}
    assert replay.storage and all(live[k] == v for k, v in replay.storage.items())
    summary = json.loads((tmp_path / "summary.json").read_text())
    jsonschema.validate(summary, report_schema())
    assert summary["format"] == "ironing-report/1" and summary["sim_time"] == 3.8


def test_read_log_names_the_line_the_schema_refuses(tmp_path):
    header = {"type": "header", "format": "ironing-ticklog/1", "tree": "t.yaml",
              "nodes": [{"path": "main", "name": "main", "class": "behaviour", "parent": None}]}
    bad = {"type": "tick", "tick": 1, "time": 0, "status": "RUNNING", "changes": [],
           "writes": [{"key": "/x", "by": "a", "op": "WRITE", "new": 1, "append": [2]}]}
    path = tmp_path / "bad.jsonl"
    path.write_text(json.dumps(header) + "\n" + json.dumps(bad) + "\n")
    try:
        ticklog.read_log(path)
    except Exception as e:
        assert f"{path}:2:1: malformed tick record: writes/0" in str(e)
    else:
        raise AssertionError("read_log accepted a write with both new and append")
    assert not jsonschema.Draft202012Validator(ticklog.schema()).is_valid(bad)


def test_a_closed_output_stops_the_console_only(tmp_path):
    """`ironing run ... | head -1`: the run goes on to its end (its report says so) and keeps its exit code."""
    for tree, code in (("demo.yaml", 0), ("fail.yaml", 1)):
        if tree == "fail.yaml":
            (tmp_path / tree).write_text("format: ironing-tree/1\nhardware: none\ntrees:\n  main:\n    root:\n"
                                         "      {type: sequence, memory: true, children: [{type: Wait, ports: "
                                         "{seconds: 1.0}}, {type: Fail}]}\n")
        path = ROOT / "trees" / tree if tree == "demo.yaml" else tmp_path / tree
        report = tmp_path / f"rep-{code}"
        shell = f"{sys.executable} -m executive.cli run {path} --fast --report {report} | head -1; " \
                "exit ${PIPESTATUS[0]}"
        proc = subprocess.run(["bash", "-c", shell], cwd=ROOT, capture_output=True, text=True, timeout=120)
        assert proc.returncode == code and proc.stderr == "", proc.stderr
        summary = json.loads((report / "summary.json").read_text())
        assert summary["outcome"] == ("SUCCESS" if code == 0 else "FAILURE") and summary["ticks"] > 5


def test_a_real_time_run_that_falls_behind_says_so():
    out = io.StringIO()
    reporter = Reporter(ConsoleStream(out), period=0.05)
    for tick in range(1, 40):
        reporter.late(0.02, tick, tick * 0.05)
    text = out.getvalue()
    assert text.count("behind real time") == 1 and "25 tick(s) took longer than 1/rate = 0.05 s" in text
    assert math.isclose(reporter.behind, 39 * 0.02) and reporter.behind > BEHIND_WARNING
    quiet = Reporter(ConsoleStream(io.StringIO()), period=None)
    quiet.late(3.0, 1, 0.0)
    assert quiet.behind == 0.0  # --fast: nothing to fall behind
    py_trees.blackboard.Blackboard.clear()
