"""Fixtures of the perception tests: one small scan from bench/alt_render.py (4 depth frames), made once."""

from __future__ import annotations

import importlib.util
import shutil
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _alt_render():
    if "alt_render" not in sys.modules:
        spec = importlib.util.spec_from_file_location("alt_render", ROOT / "bench" / "alt_render.py")
        mod = importlib.util.module_from_spec(spec)
        sys.modules["alt_render"] = mod
        spec.loader.exec_module(mod)
    return sys.modules["alt_render"]


@pytest.fixture(scope="session")
def alt_render():
    return _alt_render()


@pytest.fixture(scope="session")
def scan_master(tmp_path_factory, alt_render) -> Path:
    """A plain-cloth scene with one bump and two wrinkles away from it; do not modify (copy it)."""
    r = alt_render
    scene = r.Scene(cloth_center=(0.0, 0.0), cloth_size=(0.5, 0.4), cloth_angle=0.05, thickness=0.0005,
                    texture="plain",
                    bumps=[{"center": [0.12, 0.06], "sigma": [0.04, 0.025], "angle": 0.4, "height": 0.018}],
                    wrinkles=[{"p0": [-0.18, -0.12], "p1": [-0.04, -0.05], "height": 0.003, "width": 0.007,
                               "profile": "crease", "on_bump": False},
                              {"p0": [-0.15, 0.05], "p1": [-0.12, 0.16], "height": 0.003, "width": 0.007,
                               "profile": "gauss", "on_bump": False}])
    return r.render(7, tmp_path_factory.mktemp("scan") / "scan", n_frames=6, scene=scene)


@pytest.fixture
def scan_copy(scan_master, tmp_path) -> Path:
    out = tmp_path / "scan"
    shutil.copytree(scan_master, out)
    return out
