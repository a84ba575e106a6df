"""Scenarios without the newer optional keys render as they did: fingerprints pinned in data/pinned_renders.json.

A fingerprint is a few sums of each array (plain, squared, and weighted by fixed pseudo-random weights), so a
change anywhere in a map or an image shows, while a last-bit difference of another CPU's maths does not.
``python -m tests.sim.test_old_scenarios_render_as_before [OUT.json]`` writes the file: do that only on purpose,
from the commit whose rendering is the reference (the file names it).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from drivers.base import Intrinsics
from drivers.mount_model import MountModel
from drivers.sim import load_scenario, parse_scenario
from drivers.sim.cloth import Cloth
from drivers.sim.scan import SceneRenderer

ROOT = Path(__file__).resolve().parents[2]
DEPTH_K = Intrinsics(320, 240, 287.9, 287.9, 159.5, 119.5)  # the Kinect-class cameras at half resolution
COLOR_K = Intrinsics(320, 240, 262.5, 262.5, 159.5, 119.5)
PINNED = Path(__file__).with_name("data") / "pinned_renders.json"
# The lit images' last bits differ between machines (measured: 3.9e-6 of the default scene's sums on an
# AVX-512 Xeon, where the commit that had passed CI failed a 1e-7 pin; 0 on the machine that pinned them). A change of a few pixels still shows: one pixel is 1e-5 to 6e-5 of the default scene's sums.
RTOL = {"lights": 5e-5}
LARGE = """\
format: ironing-scenario/1
seed: 21
cloth: {size: [0.80, 0.60], albedo: {base: 0.55, texture: stripes, contrast: 0.25}, table_albedo: 0.35}
bumps: [{center: [0.2, -0.1], sigma: [0.05, 0.03], angle_deg: -20, height: 0.02}]
wrinkles: [{p0: [-0.3, 0.1], p1: [-0.05, 0.2], height: 0.004, width: 0.008}]
lights: {positions: [[-0.7, 0.1, 0.2], [0.1, 0.65, 0.12]], power: 0.3, ambient: 0.04}
sensors: {holes: 0.01, image_noise: 0.02}
"""


def scenarios() -> dict:
    out = {name: load_scenario(ROOT / path) for name, path in (
        ("default", "trees/scenarios/default.yaml"), ("striped", "tests/scenarios/striped.yaml"),
        ("textured", "tests/scenarios/textured.yaml"))}
    out["large"] = parse_scenario(LARGE, "large")
    return out


def fingerprint(a: np.ndarray) -> list[float]:
    a = np.asarray(a, np.float64)
    w = np.random.default_rng(99).uniform(0.0, 1.0, a.shape)
    return [float(a.sum()), float((a * a).sum()), float((a * w).sum()), float(np.count_nonzero(a == 0))]


def render_fingerprints(sc) -> dict:
    cloth = Cloth.from_scenario(sc)
    renderer = SceneRenderer(cloth, sc)
    mount = MountModel.from_params(sc.mount)
    rng = np.random.default_rng([sc.seed, 1])
    depth = [renderer.depth(mount.T_table_depth(p, t), DEPTH_K, rng) for p, t in ((0, 0), (0.1, -0.05))]
    T_c = mount.T_table_color(0.0, 0.0)
    lights = renderer.images(T_c, COLOR_K, [[1], [2], [1, 2], []], rng)
    refs = renderer.images(T_c, COLOR_K, [[1], [2]], rng, reference=True)
    return {"height": fingerprint(cloth.height_map()[2]), "albedo": fingerprint(cloth.albedo_map()),
            "depth": [fingerprint(d) for d in depth], "lights": [fingerprint(i) for i in lights],
            "references": [fingerprint(r) for r in refs]}


@pytest.mark.parametrize("name", ["default", "striped", "textured", "large"])
def test_old_scenarios_render_as_before(name):
    pinned = json.loads(PINNED.read_text(encoding="utf-8"))["scenarios"][name]
    now = render_fingerprints(scenarios()[name])
    for key, expected in pinned.items():
        got, expected = np.asarray(now[key], float), np.asarray(expected, float)
        # the sums to 1e-7 (a 0.1 mm change of one cell shows); the count of empty pixels to 2
        assert np.allclose(got[..., :3], expected[..., :3], rtol=RTOL.get(key, 1e-7), atol=1e-9), (name, key)
        assert np.all(np.abs(got[..., 3] - expected[..., 3]) <= 2), (name, key)


def main(out: str) -> None:
    import subprocess

    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, cwd=ROOT).stdout.strip()
    doc = {"commit": commit, "scenarios": {k: render_fingerprints(s) for k, s in scenarios().items()}}
    Path(out).write_text(json.dumps(doc, indent=1))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else str(PINNED))
