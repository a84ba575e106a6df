"""The sim profile (CANopen drivers against simulated devices) gives the same ticks and events on every run.

Issue 12, item 10: on python-can's virtual bus the same scenario gave 512, 513, 513 and 515 ticks, so a fault
at a fixed time landed in different phases. A scan as the mission's (mount sweep, both lamps) with a drive
fault and a bus timeout in it, run twice: the tick logs must be the same, record for record.
"""

from __future__ import annotations

import io
import json

from executive.runner import run_tree

TREE = """
format: ironing-tree/1
main: Scan
hardware: sim
trees:
  Scan:
    root:
      type: sequence
      memory: true
      children:
        - {type: ResetMount, name: ready, ports: {timeout: 3.0}}
        - {type: MountSweep, name: sweep, ports: {frames: 2, amplitude: 0.12, turns: 1.0, move_timeout: 5.0}}
        - {type: CaptureLights, name: lights}
"""

SCENARIO = """
format: ironing-scenario/1
seed: 3
cloth: {size: [0.60, 0.50]}
faults:
  - {device: mount, kind: fault, at_s: 0.5}
  - {device: mount, kind: timeout, at_s: 1.0, for_s: 0.3}
  - {device: lights, kind: dead, at_s: 0.0, light: 2}
"""


def _run(tmp_path, name: str) -> list[dict]:
    tree, scenario = tmp_path / "scan_only.yaml", tmp_path / "scenario.yaml"
    tree.write_text(TREE)
    scenario.write_text(SCENARIO)
    log = tmp_path / f"{name}.jsonl"
    run_tree(tree, scenario=scenario, hardware="sim", fast=True, max_ticks=400, out=io.StringIO(), log_path=log)
    records = [json.loads(line) for line in log.read_text().splitlines()[1:]]
    return [{k: v for k, v in r.items() if k != "wall"} for r in records]


def test_the_same_scenario_gives_the_same_tick_log_twice(tmp_path):
    first, second = _run(tmp_path, "first"), _run(tmp_path, "second")
    assert len(first) > 10
    changes = [c for r in first for c in r.get("changes", [])]
    assert any("FAULT" in (c.get("msg") or "") or c["to"] == "FAILURE" for c in changes)  # the faults did land
    for a, b in zip(first, second):
        assert a == b
    assert len(first) == len(second)
