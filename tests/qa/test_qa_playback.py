"""``trees/hardware/playback.yaml``: the scan part of a tree runs on a scan rendered by ``ironing sim render``."""

from __future__ import annotations

import io
import shutil
from pathlib import Path

from drivers.profile import load_profile
from drivers.sim import render_scan
from executive.runner import needs_world, run_tree

ROOT = Path(__file__).resolve().parents[2]
PLAYBACK = ROOT / "trees" / "hardware" / "playback.yaml"
SCENARIO = ROOT / "tests" / "scenarios" / "short_wrinkle.yaml"

SCAN_TREE = f"""
format: ironing-tree/1
hardware: playback
include: [{ROOT / "trees" / "scan.yaml"}]
trees:
  main:
    root:
      type: sequence
      memory: true
      children:
        - type: subtree
          name: scan
          tree: Scan
          ports: {{depth_frames: "{{depth_frames}}", light_images: "{{light_images}}", references: "{{references}}"}}
        - {{type: AnalyzeSurface, name: analyse}}
"""


def test_the_playback_profile_needs_no_world():
    profile = load_profile("playback")
    assert profile.path == PLAYBACK and not needs_world(profile)
    assert needs_world(load_profile("sim"))


def test_the_scan_part_of_a_tree_runs_on_a_rendered_scan(tmp_path):
    # the shipped profile, at the same place relative to a scan/ directory as in the repository
    (tmp_path / "trees" / "hardware").mkdir(parents=True)
    profile = tmp_path / "trees" / "hardware" / "playback.yaml"
    shutil.copy(PLAYBACK, profile)
    render_scan(SCENARIO, tmp_path / "scan")
    tree = tmp_path / "scan_only.yaml"
    tree.write_text(SCAN_TREE)
    out = io.StringIO()
    result = run_tree(tree, hardware=profile, fast=True, out=out, log_path=tmp_path / "ticks.jsonl")
    assert (result.outcome, result.exit_code) == ("SUCCESS", 0), out.getvalue()
    assert result.world is None  # nothing simulated but the CAN drives: no ground truth of another cloth
    frames = result.blackboard["/depth_frames"]
    assert len(frames) == 12 and all(f.mount is not None for f in frames)
    assert result.blackboard["/iron_count"] == 1  # the scenario's one wrinkle, found in the played-back scan
    assert "main/analyse: INVALID -> SUCCESS" in out.getvalue()
    # a long-running skill shows its progress between status changes, at most once a second of clock time
    progress = [line for line in out.getvalue().splitlines() if "main/scan/sweep: RUNNING: frame" in line]
    assert progress[0].startswith("tick 12 t=1.17 main/scan/sweep: RUNNING: frame 3/12: moving to")
    times = [float(line.split()[2][2:]) for line in progress]
    assert len(progress) >= 5 and all(b - a >= 1.0 - 1e-9 for a, b in zip(times, times[1:]))

    # the run's tick log replays: where it stands after a quiet step, the tree at a tick, why it ended
    replayed = replay(tmp_path / "ticks.jsonl", "step 3\nbreak main/analyse\ncontinue\nwhy\ntick 1\ntree\nquit\n")
    assert f"replay of {tree}: {result.ticks} record(s), SUCCESS after {result.ticks} tick(s)" in replayed
    assert "at tick 3 (t=0.27, root RUNNING)" in replayed
    assert f"breakpoint 1: main/analyse -> SUCCESS at tick {result.ticks}" in replayed
    assert "main succeeded" in replayed
    assert "[*] main/scan/sweep  MountSweep: frame 1/12" in replayed


def replay(log: Path, commands: str) -> str:
    import sys

    from executive.cli import main

    stdin, stdout = sys.stdin, sys.stdout
    sys.stdin, sys.stdout = io.StringIO(commands), io.StringIO()
    try:
        assert main(["replay", str(log)]) == 0
        return sys.stdout.getvalue()
    finally:
        sys.stdin, sys.stdout = stdin, stdout


def test_playback_without_a_scan_directory_names_it(tmp_path, capsys):
    from executive.cli import main

    (tmp_path / "trees" / "hardware").mkdir(parents=True)
    shutil.copy(PLAYBACK, tmp_path / "trees" / "hardware" / "playback.yaml")
    tree = tmp_path / "scan_only.yaml"
    tree.write_text(SCAN_TREE)
    code = main(["run", str(tree), "--hardware", str(tmp_path / "trees" / "hardware" / "playback.yaml"), "--fast"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    assert err[0].startswith("camera: cannot play back the scan: ") and "scan/scan.yaml: no such file" in err[0]
