"""Depth noise statistics, light shading and shadows, scan round trip."""

from __future__ import annotations

import json

import numpy as np
import pytest

from drivers.base import Intrinsics
from drivers.mount_model import MountModel
from drivers.scanfile import read_scan
from drivers.sim import parse_scenario, render_scan
from drivers.sim.cloth import Cloth
from drivers.sim.render import (DEFAULT_COLOR_INTRINSICS, DEFAULT_DEPTH_INTRINSICS, KINECT_BASELINE, ClothScene,
                                kinect_sigma, quantise_depth, render_depth, render_light)
from drivers.yamlsource import ConfigError

SMALL = Intrinsics(160, 120, 144.0, 144.0, 79.5, 59.5)


def _looking_down(height: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T[2, 3] = height
    return T


@pytest.mark.parametrize("z", [0.8, 1.2])
def test_depth_noise_matches_kinect_model(z):
    """On the bare table at normal incidence: std = sqrt(sigma(z)^2 + step^2 / 12), no bias."""
    scene = ClothScene(None)
    rng = np.random.default_rng(5)
    K = Intrinsics(320, 240, 575.8, 575.8, 159.5, 119.5)  # full-resolution focal length: same quantisation
    errors = np.concatenate([
        (render_depth(scene, _looking_down(z), K, rng, smoothing_px=0.0, holes=0.0) - z)[80:160, 100:220].ravel()
        for _ in range(4)])
    step = z ** 2 / (K.fx * KINECT_BASELINE) / 8
    expected = np.sqrt(kinect_sigma(z) ** 2 + step ** 2 / 12)
    assert np.std(errors) == pytest.approx(expected, rel=0.08)
    assert abs(np.mean(errors)) < 0.0003


def test_quantisation_is_one_eighth_pixel_of_disparity():
    fx = 575.8
    z = quantise_depth(np.linspace(0.78, 0.82, 500), fx)
    levels = np.unique(z)
    d = fx * KINECT_BASELINE / levels
    assert np.allclose(d * 8, np.round(d * 8), atol=1e-6)
    assert 0.0015 < np.median(np.diff(levels)) < 0.0022  # about 1.85 mm at 0.8 m


def test_noise_free_depth_is_exact_z():
    scene = ClothScene(None)
    d = render_depth(scene, _looking_down(0.9), SMALL, np.random.default_rng(0), noise=False)
    assert np.allclose(d, 0.9, atol=1e-5)


def test_holes_and_range():
    scene = ClothScene(None)
    d = render_depth(scene, _looking_down(0.8), SMALL, np.random.default_rng(1), holes=0.05)
    assert 0.03 < np.mean(d == 0) < 0.08
    d = render_depth(scene, _looking_down(0.3), SMALL, np.random.default_rng(1))
    assert np.all(d == 0)  # closer than the sensor's minimum range


def _ridge_cloth(light_x: float = -0.75):
    sc = parse_scenario(f"""
format: ironing-scenario/1
seed: 3
cloth: {{size: [0.4, 0.4], albedo: {{base: 0.6, texture: none}}}}
wrinkles: [{{p0: [0.0, -0.1], p1: [0.0, 0.1], height: 0.004, width: 0.008}}]
lights: {{positions: [[{light_x}, 0.0, 0.15], [0.0, 0.7, 0.15]]}}
sensors: {{image_noise: 0.0}}
""")
    return sc, Cloth.from_scenario(sc)


def _pixel(T: np.ndarray, K: Intrinsics, p) -> tuple[int, int]:
    pc = np.linalg.inv(T) @ np.array([p[0], p[1], 0.001, 1.0])
    return int(round(K.fx * pc[0] / pc[2] + K.cx)), int(round(K.fy * pc[1] / pc[2] + K.cy))


def test_ridge_is_lit_on_the_light_side_and_shadows_the_far_side():
    sc, cloth = _ridge_cloth()
    scene = ClothScene(cloth)
    T = MountModel().T_table_color()
    K = DEFAULT_COLOR_INTRINSICS
    kw = dict(power=sc.lights.power, ambient=sc.lights.ambient, table_albedo=sc.table_albedo, rng=None)
    img = render_light(scene, cloth, T, K, sc.lights.positions[0], **kw)
    flat = img[_pixel(T, K, (0.0, -0.15))[::-1]]
    lit_side = img[_pixel(T, K, (-0.002, 0.0))[::-1]]
    shadow = img[_pixel(T, K, (0.008, 0.0))[::-1]]
    assert lit_side > 1.5 * flat
    assert shadow < 0.5 * flat  # only ambient reaches it
    dark = render_light(scene, cloth, T, K, None, **kw)
    # no light on: ambient only, albedo times ambient everywhere
    assert np.all(dark <= sc.lights.ambient + 1e-6)
    assert dark[_pixel(T, K, (0.0, -0.15))[::-1]] == pytest.approx(cloth.albedo_base * sc.lights.ambient, rel=1e-4)


def test_rendered_scan_round_trips(tmp_path):
    sc, cloth = _ridge_cloth()
    path = render_scan(sc, tmp_path / "scan", n_frames=3)
    scan = read_scan(tmp_path / "scan")
    assert path == tmp_path / "scan" / "scan.yaml"
    assert len(scan.depth_frames) == 3 and len(scan.lights) == 2
    f = scan.depth_frames[1]
    assert f.mount is not None and np.allclose(f.T_table_camera, MountModel().T_table_depth(*f.mount))
    assert 0.5 < np.median(f.depth[f.depth > 0]) < 1.0
    assert scan.lights[0].position == sc.lights.positions[0]
    assert scan.lights[0].image.dtype == np.float32 and scan.lights[0].image.max() <= 1.0
    truth = json.loads((tmp_path / "scan" / "truth.json").read_text())
    assert truth["wrinkles"][0]["p0"] == [0.0, -0.1] and truth["wrinkles"][0]["on_bump"] is False
    assert truth["cloth"]["min"] == [-0.2, -0.2]


def test_corrupt_scan_names_file_and_line(tmp_path):
    sc, _ = _ridge_cloth()
    render_scan(sc, tmp_path / "scan", n_frames=2)
    (tmp_path / "scan" / "depth" / "001.png").unlink()
    y = tmp_path / "scan" / "scan.yaml"
    y.write_text(y.read_text().replace("depth_scale: 1000.0", "depth_scale: -1"))
    with pytest.raises(ConfigError) as e:
        read_scan(tmp_path / "scan")
    text = str(e.value)
    assert "depth/001.png: no such file" in text and "depth_camera.depth_scale: must be > 0" in text
    assert all(line.startswith(str(y) + ":") for line in text.splitlines())
    with pytest.raises(ConfigError, match="no such file"):
        read_scan(tmp_path / "nothing")


@pytest.mark.parametrize("x0", [-0.2, 0.2])
def test_projector_shadow_holes_fall_on_the_side_away_from_the_projector(x0):
    """A 4 cm bump 20 cm to either side of the camera: the projector (7.5 cm to the camera's +x) sees it
    obliquely, so its far flank and the table behind it get no reading; its near side keeps every pixel."""
    sc = parse_scenario("format: ironing-scenario/1\ncloth: {size: [0.6, 0.4]}\n"
                        f"bumps: [{{center: [{x0}, 0.0], sigma: [0.008, 0.008], height: 0.04}}]\n")
    scene = ClothScene(Cloth.from_scenario(sc))
    K = DEFAULT_DEPTH_INTRINSICS
    d = render_depth(scene, _looking_down(0.8), K, np.random.default_rng(0), smoothing_px=0.0, holes=0.0)
    u = int(round(K.fx * x0 / 0.8 + K.cx))  # the bump's centre column
    window = d[220:260, u - 40:u + 40] == 0
    minus_x, plus_x = window[:, :40].sum(), window[:, 40:].sum()
    away, towards = (minus_x, plus_x) if x0 < KINECT_BASELINE else (plus_x, minus_x)
    assert away >= 15 and towards == 0


def test_pixel_u_v_looks_through_its_centre_as_the_scan_format_has_it():
    """cx = 79.5 on a 160-pixel row: pixel (u, v) sees along K^-1 (u, v, 1), as OpenCV and perception project."""
    T = _looking_down(0.8)
    c = ClothScene(None).cast(T, SMALL)
    R = T[:3, :3]
    for u, v in ((0, 0), (79, 59), (159, 119)):
        ray = R @ np.array([(u - SMALL.cx) / SMALL.fx, (v - SMALL.cy) / SMALL.fy, 1.0])
        assert np.allclose(c["dirs"][v, u], ray, atol=1e-6)
