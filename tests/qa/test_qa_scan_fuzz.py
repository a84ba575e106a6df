"""Broken scan directories: ``read_scan`` (the ``recorded`` camera) and ``ironing analyze`` never traceback.

One scan is rendered per module; each case copies it and breaks it (a file
deleted, truncated, replaced by junk or by a directory, an image of another
size or depth, scan.yaml mutated as the tree fuzzer does). ``read_scan`` must
load it or raise ConfigError whose every line names a file of the directory;
``ironing analyze`` must exit 0 or 2 with no internal error. ``read_scan``
must also print nothing (libpng's own error lines for a cut-off PNG).
"""

from __future__ import annotations

import random
import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from drivers.scanfile import read_scan
from drivers.sim import render_scan
from drivers.yamlsource import ConfigError
from executive.cli import main

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "tests" / "scenarios" / "short_wrinkle.yaml"
CASES = 80


@pytest.fixture(scope="module")
def scan(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("scan") / "scan"
    render_scan(SCENARIO, out, n_frames=4)
    return out


def broken_copy(scan: Path, target: Path, rng: random.Random, mutations) -> str:
    """Copy ``scan`` to ``target`` with one thing broken; what was broken."""
    shutil.copytree(scan, target)
    files = sorted(p for p in target.rglob("*") if p.is_file() and p.name != "truth.json")
    victim = rng.choice(files)
    kind = rng.choice(["delete", "truncate", "junk", "directory", "resize", "8bit", "color", "yaml", "yaml"])
    if kind == "yaml" or (victim.name == "scan.yaml" and kind in ("resize", "8bit", "color")):
        victim = target / "scan.yaml"
        raw = victim.read_bytes()
        if rng.random() < 0.6:
            data = mutations.data(yaml.safe_load(raw), rng)
            victim.write_text(yaml.safe_dump(data, sort_keys=False) if data is not None else "")
        else:
            victim.write_bytes(mutations.text(raw, rng))
    elif kind == "delete":
        victim.unlink()
    elif kind == "truncate":
        victim.write_bytes(victim.read_bytes()[: rng.randrange(max(1, victim.stat().st_size))])
    elif kind == "junk":
        victim.write_bytes(bytes(rng.randrange(256) for _ in range(200)))
    elif kind == "directory":
        victim.unlink()
        victim.mkdir()
    else:
        img = cv2.imread(str(victim), cv2.IMREAD_UNCHANGED)
        if kind == "resize":
            img = cv2.resize(img, (img.shape[1] // 2, img.shape[0] // 2))
        elif kind == "8bit":
            # the other bit depth (label.png is 8-bit already)
            img = (img // 256).astype(np.uint8) if img.dtype == np.uint16 else img.astype(np.uint16) * 257
        else:
            img = cv2.merge([img, img, img])
        cv2.imwrite(str(victim), img)
    return f"{kind} {victim.relative_to(target)}"


def test_broken_scans_load_or_fail_naming_a_file_of_the_scan(scan, tmp_path, mutations, capfd):
    rng = random.Random(7)
    for i in range(CASES):
        target = tmp_path / f"s{i}"
        what = broken_copy(scan, target, rng, mutations)
        try:
            read_scan(target)
        except ConfigError as e:
            lines = str(e).strip().splitlines()
            assert lines and all(line.startswith(str(target)) for line in lines), (what, lines)
        except Exception as e:
            pytest.fail(f"{what}: {type(e).__name__}: {e}")
        shutil.rmtree(target)
        # nothing else on the terminal (libpng printed "Read Error" lines for a cut-off PNG)
        assert capfd.readouterr().err == "", what


@pytest.mark.parametrize("seed", range(6))
def test_ironing_analyze_on_a_broken_scan_exits_0_or_2(scan, tmp_path, capsys, mutations, seed):
    target = tmp_path / "scan"
    what = broken_copy(scan, target, random.Random(1000 + seed), mutations)
    code = main(["analyze", str(target), "--out", str(tmp_path / "a.json")])
    err = capsys.readouterr().err
    assert code in (0, 2) and "internal error" not in err, (what, err)
    if code == 2:
        assert len(err.strip().splitlines()) == 1, (what, err)
