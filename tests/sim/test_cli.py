"""``ironing sim render / show / random``: files written, bad input as one line per problem, exit 2."""

from __future__ import annotations

import json
from pathlib import Path

from drivers.scanfile import read_scan
from drivers.sim import load_scenario
from executive.cli import main

ROOT = Path(__file__).resolve().parents[2]
DEFAULT = ROOT / "trees" / "scenarios" / "default.yaml"


def test_render_writes_a_scan_and_truth(tmp_path, capsys):
    assert main(["sim", "render", str(DEFAULT), "--out", str(tmp_path / "scan"), "--frames", "2"]) == 0
    assert "2 depth frames" in capsys.readouterr().out
    scan = read_scan(tmp_path / "scan")
    assert len(scan.depth_frames) == 2
    truth = json.loads((tmp_path / "scan" / "truth.json").read_text())
    assert len(truth["wrinkles"]) == 4 and sum(w["on_bump"] for w in truth["wrinkles"]) == 1
    assert {"center", "sigma", "angle", "height"} <= set(truth["bumps"][0])


def test_show_and_random(tmp_path):
    assert main(["sim", "show", str(DEFAULT), "--out", str(tmp_path / "s.png")]) == 0
    assert (tmp_path / "s.png").read_bytes()[:4] == b"\x89PNG"
    assert main(["sim", "random", "5", "--out", str(tmp_path / "r.yaml")]) == 0
    assert load_scenario(tmp_path / "r.yaml").seed == 5


def test_bad_scenario_is_reported_without_traceback(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("format: ironing-scenario/1\ncloth: {size: [0.5, 0.4]}\nbumps:\n"
                   "  - {center: [0.4, 0.0], sigma: [0.02, 0.02], height: 0.01}\n")
    assert main(["sim", "render", str(bad), "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"{bad}:4:6: bumps[0].center: bump centre [0.4, 0.0] is outside the cloth (|x| <= 0.25, |y| <= 0.2)"]
    assert main(["sim", "show", str(tmp_path / "missing.yaml"), "--out", str(tmp_path / "s.png")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_render_many_writes_one_scan_per_scenario_and_checks_all_first(tmp_path, capsys):
    """Several scenarios or --random N: DIR/NAME/ each (a training set); a bad file stops it before rendering."""
    out = tmp_path / "set"
    assert main(["sim", "render", "--random", "2", "--seed", "7", "--out", str(out), "--frames", "1"]) == 0
    captured = capsys.readouterr()
    assert captured.out.startswith(f"wrote 2 scans to {out}/")
    assert captured.err.splitlines()[0].startswith(f"[1/2] {out / 'seed-7'}: ")  # not a terminal: lines
    for seed in (7, 8):
        assert load_scenario(out / f"seed-{seed}" / "scenario.yaml").seed == seed
        assert (out / f"seed-{seed}" / "label.png").is_file() and read_scan(out / f"seed-{seed}").depth_frames
    bad = tmp_path / "bad.yaml"
    bad.write_text("format: ironing-scenario/1\ncloth: {size: [0.5, 0.4]}\nbumps: 3\n")
    assert main(["sim", "render", str(DEFAULT), str(bad), "--out", str(tmp_path / "two")]) == 2
    assert not (tmp_path / "two").exists()
    assert main(["sim", "render", str(DEFAULT), str(DEFAULT), "--out", str(tmp_path / "two")]) == 2
    assert "same directory" in capsys.readouterr().err
    assert main(["sim", "render", str(DEFAULT), "--random", "2", "--out", str(tmp_path / "x")]) == 2
    assert main(["sim", "render", "--out", str(tmp_path / "x")]) == 2
