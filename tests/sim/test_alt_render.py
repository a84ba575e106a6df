"""bench/alt_render.py, the independent renderer: it imports nothing of the simulator, and its conditions of
cloths as they come are what they claim (checked on its scene and fields, without rendering a scan)."""

from __future__ import annotations

import ast
import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
ALT = ROOT / "bench" / "alt_render.py"


@pytest.fixture(scope="module")
def alt():
    name = "alt_render"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, ALT)
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        spec.loader.exec_module(mod)
    return sys.modules[name]


def test_it_imports_nothing_of_the_project():
    tree = ast.parse(ALT.read_text(encoding="utf-8"))
    names = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    names |= {n.module.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
    assert not names & {"drivers", "perception", "skills", "executive"}, names


def _scene(alt, seed: int, conditions: tuple):
    return alt.random_scene(np.random.default_rng(seed), conditions=conditions,
                            crng=np.random.default_rng([seed, 13]), n_wrinkles=4)


def test_curved_wrinkles_are_arcs_bulging_one_to_two_centimetres(alt):
    bulges = []
    for seed in range(12):
        for w in _scene(alt, seed, ("curved",)).wrinkles:
            if "polyline" in w:
                line = np.array(w["polyline"])
                a, b = line[0], line[-1]
                chord = b - a
                rel = line - a
                off = np.abs(chord[0] * rel[:, 1] - chord[1] * rel[:, 0]) / np.linalg.norm(chord)
                bulges.append(off.max())
                assert alt._arc_length(line) > np.linalg.norm(chord)
    assert len(bulges) >= 5 and all(0.0099 <= b <= 0.0201 for b in bulges)


def test_a_curved_ridge_follows_its_arc(alt):
    w = {"p0": [-0.1, 0.0], "p1": [0.1, 0.0], "height": 0.002, "width": 0.006, "profile": "crease",
         "on_bump": False, "polyline": [[-0.1, 0.0], [0.0, 0.015], [0.1, 0.0]]}
    X, Y = np.meshgrid(np.array([-0.05, 0.0, 0.05], np.float32), np.linspace(-0.01, 0.03, 801).astype(np.float32))
    H = alt._wrinkle_height(w, X, Y)
    ridge = Y[np.argmax(H, axis=0), [0, 1, 2]]
    assert ridge == pytest.approx([0.0075, 0.015, 0.0075], abs=3e-4)
    assert H.max() == pytest.approx(0.002, rel=0.05)


def test_askew_cloths_are_smaller_turned_and_shifted_and_features_stay_on_them(alt):
    for seed in range(8):
        sc = _scene(alt, seed, ("askew",))
        assert 5 <= abs(math.degrees(sc.cloth_angle)) <= 15 and sc.cloth_size[0] <= 0.5
        outline = alt.cloth_outline(sc)
        edges = np.diff(np.vstack([outline, outline[:1]]), axis=0)
        assert np.linalg.norm(edges, axis=1) == pytest.approx([sc.cloth_size[0], sc.cloth_size[1]] * 2)
        for w in sc.wrinkles:
            assert alt._inside_cloth(sc, w["p0"], 0.0) and alt._inside_cloth(sc, w["p1"], 0.0)


def test_plaid_dark_and_striped_albedo(alt):
    X, Y = np.meshgrid(np.arange(-0.1, 0.1, 0.0005, dtype=np.float32), np.arange(-0.1, 0.1, 0.0005, dtype=np.float32))
    sc = alt.Scene((0.0, 0.0), (0.5, 0.4), 0.1, 0.0005, "plaid", conditions=("dark", "plaid"))
    A = alt.albedo_field(sc, np.random.default_rng(1), X, Y, np.random.default_rng(2))
    base = np.median(A)
    assert 0.14 <= base <= 0.31
    assert 0.03 < np.mean(A < 0.85 * base) < 0.35  # thin lines, a small part of the cloth
    sc = alt.Scene((0.0, 0.0), (0.5, 0.4), 0.0, 0.0005, "stripes", conditions=("striped",))
    A = alt.albedo_field(sc, np.random.default_rng(1), X, Y, np.random.default_rng(2))
    lo, hi = np.percentile(A, [2, 98])
    mid = (lo + hi) / 2
    assert 0.08 <= (hi - lo) / 2 / mid <= 0.33  # +-10-30% about the base, with 2% grain


def test_conditions_are_checked_and_a_scene_without_them_is_drawn_as_before(alt, tmp_path):
    with pytest.raises(ValueError, match="unknown conditions"):
        alt.render(0, tmp_path / "x", conditions=["glossy"])
    with pytest.raises(ValueError, match="at most one"):
        alt.render(0, tmp_path / "x", conditions=["plaid", "print"])
    plain = alt.random_scene(np.random.default_rng(3), n_wrinkles=4)
    again = _scene(alt, 3, ())
    assert plain.wrinkles == again.wrinkles and plain.cloth_size == again.cloth_size
