"""Scenario loading and validation: every problem named with its file line."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pytest

from drivers.sim import load_scenario, parse_scenario, random_scenario
from drivers.sim.scenario import TEXTURES
from drivers.yamlsource import ConfigError

ROOT = Path(__file__).resolve().parents[2]


def _problems(text: str) -> list[str]:
    with pytest.raises(ConfigError) as e:
        parse_scenario(textwrap.dedent(text), "s.yaml")
    return [str(p) for p in e.value.problems]


def test_default_scenario_loads():
    sc = load_scenario(ROOT / "trees" / "scenarios" / "default.yaml")
    assert sc.cloth_size == (0.60, 0.50)
    assert 3 <= len(sc.wrinkles) <= 4 + 1 and len(sc.bumps) == 2
    assert sc.texture in TEXTURES


def test_every_problem_is_reported_with_its_line():
    problems = _problems("""\
        format: ironing-scenario/1
        cloth:
          size: [0.5, 0.4]
          colour: red
        wrinkles:
          - {p0: [0.4, 0.0], p1: [0.1, 0.1], height: 0.002, width: 0.005}
          - {p0: [0.0, 0.0], p1: [0.1, 0.1], height: -0.002, width: 0.005}
        bumps:
          - {center: [0, 0], sigma: [0.02, "a"], height: 0.01}
        faults:
          - {device: lights, kind: timeout, at_s: 1}
        """)
    assert any(p.startswith("s.yaml:4:") and "cloth.colour: unknown key" in p for p in problems)
    assert any(p.startswith("s.yaml:6:") and "wrinkles[0].p0" in p and "outside the cloth" in p for p in problems)
    assert any(p.startswith("s.yaml:7:") and "wrinkles[1].height" in p for p in problems)
    assert any(p.startswith("s.yaml:9:") and "bumps[0].sigma[1]" in p for p in problems)
    assert any(p.startswith("s.yaml:11:") and "lights faults are dead" in p for p in problems)
    assert len(problems) == 5


@pytest.mark.parametrize("fault, message", [
    ("{device: mount, kind: timeout, at_s: 1}", "needs for_s"),
    ("{device: lights, kind: dead, at_s: 0}", "light: 1 or 2"),
    ("{device: camera, kind: drop_frames, at_s: 0}", "needs count"),
    ("{device: robot, kind: estop, at_s: -1}", "at_s"),
    ("{device: toaster, kind: fault, at_s: 1}", "faults[0].device"),
    ("{device: mount, kind: fault, at_s: 1, light: 2}", "light applies only"),
])
def test_fault_fields_are_checked(fault, message):
    problems = _problems(f"""\
        format: ironing-scenario/1
        cloth: {{size: [0.5, 0.4]}}
        faults:
          - {fault}
        """)
    assert any(message in p and p.startswith("s.yaml:4:") for p in problems), problems


def test_mount_fault_kind_is_accepted():
    sc = parse_scenario("format: ironing-scenario/1\ncloth: {size: [0.5, 0.4]}\n"
                        "faults: [{device: mount, kind: fault, at_s: 2.0}]\n")
    assert sc.faults[0].kind == "fault" and sc.faults[0].for_s is None


def test_malformed_yaml_and_wrong_format():
    assert any("malformed YAML" in p for p in _problems("format: [\n"))
    assert any("format" in p for p in _problems("format: ironing-scenario/2\ncloth: {size: [0.5, 0.4]}\n"))
    assert any("a scenario is a mapping" in p for p in _problems("- 1\n"))


def test_missing_file_is_one_line():
    with pytest.raises(ConfigError) as e:
        load_scenario("/nonexistent/s.yaml")
    assert str(e.value) == "/nonexistent/s.yaml: no such file"


def test_random_scenarios_are_valid_varied_and_reproducible():
    a, b = random_scenario(11), random_scenario(11)
    assert a == b
    scenarios = [random_scenario(s) for s in range(40)]
    assert len({s.texture for s in scenarios}) == len(TEXTURES)
    assert len({s.cloth_size for s in scenarios}) > 30
    assert len({len(s.wrinkles) for s in scenarios}) >= 3
    assert len({s.lights.positions for s in scenarios}) == 40
    # round trip through the file format
    import yaml
    again = parse_scenario(yaml.safe_dump(a.to_dict()), a.source)
    assert again.wrinkles == a.wrinkles and again.lights == a.lights and again.cloth_size == a.cloth_size
    assert again.pose == a.pose
    assert [b.angle for b in again.bumps] == pytest.approx([b.angle for b in a.bumps], abs=1e-12)


def test_empty_sections_are_allowed_and_non_finite_numbers_are_not():
    sc = parse_scenario("format: ironing-scenario/1\ncloth: {size: [0.5, 0.4], albedo:}\n"
                        "bumps:\nwrinkles:\nsensors:\nlights:\nmount:\nphysics:\nfaults:\n")
    assert sc.bumps == () and sc.sensors.depth_noise == "kinect"
    problems = _problems("format: ironing-scenario/1\ncloth: {size: [0.5, .nan]}\n"
                         "bumps: [{center: [0, 0], sigma: [0.02, 0.02], height: .inf}]\n")
    assert any("cloth.size[1]: nan is not a finite number" in p for p in problems)
    assert any(p.startswith("s.yaml:3:") and "bumps[0].height: inf is not a finite number" in p for p in problems)


SPEC_EXAMPLE = """\
format: ironing-scenario/1
seed: 7                          # all randomness (noise, texture) derives from it
cloth:
  size: [0.60, 0.50]             # xy extent, centred on the table origin
  albedo: {base: 0.7, texture: weave, contrast: 0.08}   # texture: none | weave | stripes | print
bumps:                           # smooth height bumps: removable by pulling
  - {center: [0.12, 0.05], sigma: [0.04, 0.025], angle_deg: 30, height: 0.018}
wrinkles:                        # permanent wrinkles: sharp ridges, removable by ironing
  - {p0: [-0.20, -0.10], p1: [-0.05, -0.12], height: 0.003, width: 0.006}
sensors:                         # optional; defaults model a Kinect-class sensor
  depth_noise: kinect            # kinect | none
  image_noise: 0.01              # std of additive noise on light images, relative
faults:                          # optional
  - {device: mount, kind: timeout, at_s: 2.0, for_s: 1.5}
  - {device: lights, kind: dead, light: 2, at_s: 0.0}
  - {device: robot, kind: estop, at_s: 30.0}
  - {device: camera, kind: drop_frames, at_s: 0.0, count: 3}
"""


def test_the_spec_example_loads_as_written():
    """The example of ../shared/spec/scenario.md, verbatim."""
    sc = parse_scenario(SPEC_EXAMPLE, "scenario.md")
    assert sc.seed == 7 and sc.texture == "weave" and len(sc.faults) == 4
    assert [f.kind for f in sc.faults] == ["timeout", "dead", "estop", "drop_frames"]
    assert sc.bumps[0].angle == pytest.approx(np.radians(30))
