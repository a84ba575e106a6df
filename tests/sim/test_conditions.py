"""The cloths as they come (docs/simulation.md): posed cloths, curved wrinkles, plaid and dark textures,
unequal lamps and clustered depth dropouts; each checked against what the scenario says, not against itself."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest
import yaml

from drivers.base import Intrinsics
from drivers.mount_model import MountModel
from drivers.sim import parse_scenario
from drivers.sim.cloth import Cloth
from drivers.sim.render import ClothScene, render_depth
from drivers.sim.scan import SceneRenderer, cloth_truth
from drivers.yamlsource import ConfigError

POSED = """\
format: ironing-scenario/1
seed: 4
cloth:
  size: [0.40, 0.30]
  pose: {offset: [0.05, -0.02], angle_deg: 15}
  albedo: {base: 0.2, texture: plaid, contrast: 0.3, period: 0.02}
wrinkles:
  # an arc bulging 1.5 cm over 20 cm
  - {polyline: [[-0.10, 0.0], [-0.05, 0.01125], [0.0, 0.015], [0.05, 0.01125], [0.10, 0.0]],
     height: 0.002, width: 0.005}
lights: {power: [0.3, 0.15], ambient: 0.03}
sensors: {dropout_blobs: 12}
"""


def _problems(text: str) -> list[str]:
    with pytest.raises(ConfigError) as e:
        parse_scenario(textwrap.dedent(text), "s.yaml")
    return [str(p) for p in e.value.problems]


def test_validation_checks_points_against_the_posed_cloth():
    problems = _problems("""\
        format: ironing-scenario/1
        cloth: {size: [0.4, 0.3], pose: {offset: [0.1, 0.0], angle_deg: 10}}
        bumps:
          - {center: [-0.12, 0.0], sigma: [0.02, 0.02], height: 0.01}
        wrinkles:
          - {polyline: [[0.0, 0.0], [0.1, 0.0], [0.29, 0.17]], height: 0.002, width: 0.005}
          - {p0: [0.0, 0.0], polyline: [[0.0, 0.0], [0.1, 0.0]], height: 0.002, width: 0.005}
          - {p0: [0.0, 0.0], height: 0.002, width: 0.005}
        lights: {power: [0.2, -1]}
        """)
    # inside the unposed 40 x 30 cm rectangle, outside the shifted one
    assert any(p.startswith("s.yaml:4:") and "bumps[0].center" in p and "frame of the cloth" in p for p in problems)
    assert any(p.startswith("s.yaml:6:") and "wrinkles[0].polyline[2]" in p and "outside" in p for p in problems)
    assert any(p.startswith("s.yaml:7:") and "not both" in p for p in problems)
    assert any(p.startswith("s.yaml:8:") and "p0 and p1" in p for p in problems)
    assert any(p.startswith("s.yaml:9:") and "lights.power" in p for p in problems)
    assert len(problems) == 5, problems


def test_new_keys_round_trip_through_the_file_format():
    sc = parse_scenario(POSED, "posed.yaml")
    assert sc.pose.angle == pytest.approx(np.radians(15)) and sc.lights.powers == (0.3, 0.15)
    assert sc.period == 0.02 and sc.sensors.dropout_blobs == 12 and len(sc.wrinkles[0].via) == 3
    again = parse_scenario(yaml.safe_dump(sc.to_dict()), "again.yaml")
    assert again.wrinkles == sc.wrinkles and again.pose == sc.pose and again.lights == sc.lights
    assert again.period == sc.period and again.sensors == sc.sensors


def test_a_posed_cloth_lies_where_its_pose_puts_it():
    cloth = Cloth.from_scenario(parse_scenario(POSED))
    c, s = np.cos(np.radians(15)), np.sin(np.radians(15))
    corner = np.array([0.05, -0.02]) + 0.2 * np.array([c, s]) + 0.15 * np.array([-s, c])  # (+u, +v) corner
    inward = np.array([0.05, -0.02]) - corner
    inward /= np.linalg.norm(inward)
    assert cloth.contains(corner + 0.002 * inward) and not cloth.contains(corner - 0.002 * inward)
    assert cloth.surface_at(corner + 0.002 * inward)[0] == pytest.approx(0.001)
    assert cloth.surface_at(corner - 0.002 * inward)[0] == 0.0
    truth = cloth_truth(cloth)["cloth"]
    assert np.allclose(np.max(truth["outline"], axis=0), truth["max"])
    assert any(np.allclose(p, corner) for p in truth["outline"])
    assert truth["pose"] == {"offset": [0.05, -0.02], "angle_deg": pytest.approx(15)}
    # the texture is printed on the cloth: a plaid line's cells, placed by the pose, are dark on the table
    x, y = cloth.rect_axes()
    A = cloth.albedo_map()
    iy, ix = np.nonzero(A[1:-1, 1:-1] < 0.15)  # (off the very edge, which a round trip may leave)
    iy, ix = iy + 1, ix + 1
    uv = np.stack([x[ix], y[iy]], -1)
    assert np.array_equal(cloth.albedo_at(cloth.pose.to_table(uv)), A[iy, ix])


def test_a_curved_wrinkle_rises_along_its_arc_and_is_left_along_it():
    cloth = Cloth.from_scenario(parse_scenario(POSED))
    w = cloth.wrinkles[0]
    on_arc = np.array([[0.0, 0.015], [-0.05, 0.01125], [0.05, 0.01125]])
    assert np.allclose(cloth.features_at(on_arc), 0.002)
    assert cloth.features_at(np.array([[0.0, 0.0]]))[0] == 0.0  # the chord's middle: 1.5 cm off the ridge
    arc = w.length
    assert 0.2025 < arc < 0.2035  # the polyline's length, not the chord's 20 cm
    assert w.standing_length(1.0, 0.001) == pytest.approx(arc, rel=1e-9)
    w.amp[: len(w.amp) // 2] = 0.0  # ironed along half its length
    assert w.standing_length(1.0, 0.001) == pytest.approx(arc / 2, rel=0.02)
    t = cloth_truth(cloth)["wrinkles"][0]
    assert t["length"] == pytest.approx(arc) and len(t["polyline"]) == 5 and t["p1"] == [0.10, 0.0]


def test_plaid_lines_are_thin_and_dark_and_run_along_the_cloth():
    cloth = Cloth.from_scenario(parse_scenario(POSED))
    A = cloth.albedo_map()
    assert A.max() == pytest.approx(0.2)
    dark = A < 0.2 * (1 - 0.15)
    # two families of 2 mm lines every 2 cm: about 2 x 10% of the cells, a little less where they cross
    assert 0.15 < dark.mean() < 0.22
    assert A.min() == pytest.approx(0.2 * 0.7 ** 2, rel=0.02)  # crossings: both lines' shade
    rows, cols = dark.all(axis=1), dark.all(axis=0)  # lines along the cloth's u and v axes
    assert 15 <= rows.sum() <= 40 and 20 <= cols.sum() <= 50


def test_each_lamp_lights_with_its_own_power_and_ambient_adds_everywhere():
    sc = parse_scenario(POSED)
    renderer = SceneRenderer(Cloth.from_scenario(sc), sc)
    K = Intrinsics(160, 120, 131.25, 131.25, 79.5, 59.5)
    T = MountModel().T_table_color()
    one, two, dark = renderer.images(T, K, [[1], [2], []], None, reference=True)
    gain = sc.table_albedo * renderer.exposure(K)
    for u, v in ((20, 30), (80, 60), (140, 100)):
        ray = T[:3, :3] @ np.array([(u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0])
        p = T[:3, 3] - T[2, 3] / ray[2] * ray  # the table point seen at pixel (u, v)
        for img, pos, power in ((one, *[sc.lights.positions[0], sc.lights.powers[0]]),
                                (two, *[sc.lights.positions[1], sc.lights.powers[1]])):
            d = np.asarray(pos) - p
            irradiance = power * d[2] / np.linalg.norm(d) ** 3  # power cos / r^2
            assert img[v, u] == pytest.approx(gain * (irradiance + sc.lights.ambient), rel=2e-3)
        assert dark[v, u] == pytest.approx(gain * sc.lights.ambient, rel=1e-4)


def test_dropout_blobs_are_clusters_and_add_to_the_holes():
    import cv2

    sc = parse_scenario(POSED)
    scene = ClothScene(Cloth.from_scenario(sc))
    K = Intrinsics(320, 240, 287.9, 287.9, 159.5, 119.5)
    T = MountModel().T_table_depth(0.0, 0.0)
    plain = render_depth(scene, T, K, np.random.default_rng(1), holes=0.0)
    blobs = render_depth(scene, T, K, np.random.default_rng(1), holes=0.0, blobs=12)
    lost = (blobs == 0) & (plain > 0)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(lost.astype(np.uint8))
    big = np.flatnonzero(stats[1:, cv2.CC_STAT_AREA] >= 15) + 1  # half resolution: 6 mm across is ~ 20 px
    assert 6 <= len(big) <= 12  # (blobs that overlap merge)
    assert np.isin(labels[lost], big).mean() > 0.95  # the pixels lost are in clusters, not scattered
    assert np.array_equal(blobs[~lost], plain[~lost])  # the rest of the frame is the same frame


def test_a_pull_drags_the_posed_edge_it_grasps_and_the_next_scan_sees_it():
    from drivers.rig import Rig
    from drivers.sim.physics import ClothPhysics

    sc = parse_scenario("format: ironing-scenario/1\ncloth: {size: [0.4, 0.3], pose: {offset: [0.02, 0.0], "
                        "angle_deg: 10}}\nbumps: [{center: [0.02, 0.08], sigma: [0.05, 0.02], angle_deg: 10, "
                        "height: 0.012}]\n")
    cloth = Cloth.from_scenario(sc)
    ph = ClothPhysics(cloth, sc.physics, Rig())
    sole = np.eye(4)
    sole[2, 3] = 0.3
    a = np.radians(10)
    normal = np.array([-np.sin(a), np.cos(a)])  # the +v side's outward normal
    edge = np.array([0.02, 0.0]) + 0.15 * normal
    # where the unposed cloth's corner would be is 2.3 cm off the posed cloth: no cloth to grasp there
    corner = np.array([0.22, 0.15, 0.01])
    ph.step(0.0, 0.0, sole, corner, True, True)
    assert ph.pulls == [] and "outside the cloth edge" in ph.events[-1]["why"]
    ph.step(0.0, 0.0, sole, corner, False, True)
    grip = edge - 0.005 * normal
    ph.step(0.0, 0.0, sole, np.array([*grip, 0.01]), True, True)
    assert len(ph.pulls) == 1
    for k in range(1, 11):  # 2 cm outward
        ph.step(0.1 * (k - 1), 0.1 * k, sole, np.array([*(grip + 0.002 * k * normal), 0.01]), True, True)
    assert cloth.bumps[0].height < 0.012  # the slack came out of the bump
    beyond = edge + 0.015 * normal
    assert cloth.contains(beyond) and not cloth.contains(edge + 0.025 * normal)
    far = np.array([0.02, 0.0]) + 0.15 * normal + 0.19 * np.array([np.cos(a), np.sin(a)])  # a corner, 19 cm away
    assert cloth.edge_distance(far) < 0.002  # barely moved
    truth = cloth_truth(cloth)["cloth"]
    assert truth["dragged"] and len(truth["outline"]) > 4
    assert ((np.asarray(truth["outline"]) - [0.02, 0.0]) @ normal).max() == pytest.approx(0.15 + 0.02, abs=0.002)
    # the next scan sees the dragged edge: a ray straight down at `beyond` hits cloth, not table
    K = Intrinsics(41, 41, 100.0, 100.0, 20.0, 20.0)  # pixel (20, 20) looks straight down at `beyond`
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T[:3, 3] = (*beyond, 0.8)
    assert ClothScene(cloth).cast(T, K)["t"][20, 20] == pytest.approx(0.8 - 0.001, abs=1e-5)
    assert ClothScene(Cloth.from_scenario(sc)).cast(T, K)["t"][20, 20] == pytest.approx(0.8, abs=1e-5)
