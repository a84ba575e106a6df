"""Bad input gets a clear error at its line, fast: malformed hardware profiles, YAML alias bombs, deep nesting.

Each profile below was accepted before (issue 12, item 9): NaN and infinite numbers, absurd or inverted
ranges, a 1 nm iron, a +-100 m work area (its reach grids spun in setup for over 20 minutes), duplicate CAN
node ids. Now each is refused by ``load_profile`` with the file, line and key, and ``ironing validate`` /
``ironing run`` exit 2 with no traceback.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from drivers.profile import load_profile
from drivers.yamlsource import MAX_DEPTH, ConfigError, loads
from executive.cli import main

HEADER = "format: ironing-hardware/1\nclock: sim\n"
NO_DEVICES = "devices: {}\n"
SIM_MOUNT = "devices: {{mount: {{driver: sim_mount, params: {params}}}}}\n"
CAN = """devices:
  mount:
    driver: cia402_mount
    params:
      interface: virtual
      channel: bus-a
      simulate: true
      axes:
        pan:  {{node_id: {pan}, counts_per_rad: 32595.9, min: -0.5, max: 0.5}}
        tilt: {{node_id: 12, counts_per_rad: 32595.9, min: -0.5, max: 0.5}}
  lights: {{driver: cia401_lights, params: {{interface: virtual, channel: {channel}, simulate: true, node_id: 12}}}}
"""

# (name, profile text after the header, line, key path, words of the message)
BAD_PROFILES = [
    ("nan_base", "rig: {robot_base: {xyz: [.nan, 0, 0.2]}}\n" + NO_DEVICES, 3, "rig.robot_base.xyz[0]", "not a finite"),
    ("inf_yaw", "rig: {robot_base: {yaw: .inf}}\n" + NO_DEVICES, 3, "rig.robot_base.yaw", "not a finite"),
    ("overflow", "rig: {robot_base: {yaw: 1e999}}\n" + NO_DEVICES, 3, "rig.robot_base.yaw", "not a finite"),
    ("base_far", "rig: {robot_base: {xyz: [0, -40, 0.2]}}\n" + NO_DEVICES, 3, "rig.robot_base.xyz[1]", "minimum"),
    ("nan_offset", "rig: {iron: {offset: [0, .nan, 0.1]}}\n" + NO_DEVICES, 3, "rig.iron.offset[1]", "not a finite"),
    ("nm_iron", "rig: {iron: {length: 1e-9}}\n" + NO_DEVICES, 3, "rig.iron.length", "minimum of 0.05"),
    ("huge_iron", "rig: {iron: {width: 5}}\n" + NO_DEVICES, 3, "rig.iron.width", "maximum"),
    ("wide_iron", "rig: {iron: {length: 0.2, width: 0.25}}\n" + NO_DEVICES, 3, "rig.iron.width", "exceeds its length"),
    ("huge_area", "rig: {work_area: {min: [-100, -100], max: [100, 100]}}\n" + NO_DEVICES, 3, "rig.work_area",
     "maximum of 2.0"),
    ("inverted_area", "rig: {work_area: {min: [0.3, -0.25], max: [-0.3, 0.25]}}\n" + NO_DEVICES, 3,
     "rig.work_area.max[0]", "inverted"),
    ("sliver_area", "rig: {work_area: {min: [-0.3, 0.0], max: [0.3, 0.01]}}\n" + NO_DEVICES, 3,
     "rig.work_area.max[1]", "narrower"),
    ("nan_foam", "rig: {foam_stiffness: .nan}\n" + NO_DEVICES, 3, "rig.foam_stiffness", "not a finite"),
    ("zero_foam", "rig: {foam_stiffness: 0}\n" + NO_DEVICES, 3, "rig.foam_stiffness", "minimum"),
    ("nan_mount_speed", SIM_MOUNT.format(params="{velocity: .nan}"), 3, "devices.mount.params.velocity",
     "not a finite"),
    ("absurd_mount_speed", SIM_MOUNT.format(params="{velocity: 1e6}"), 3, "devices.mount.params.velocity",
     "maximum"),
    ("inverted_mount_limits", SIM_MOUNT.format(params="{limits: {pan: [0.5, -0.5]}}"), 3,
     "devices.mount.params.limits.pan", "inverted"),
    ("absurd_mount_limits", SIM_MOUNT.format(params="{limits: {tilt: [-100, 100]}}"), 3,
     "devices.mount.params.limits.tilt", "minimum"),
    ("home_outside", SIM_MOUNT.format(params="{home: [0.9, 0]}"), 3, "devices.mount.params.home[0]", "outside"),
    ("duplicate_axis_ids", CAN.format(pan=12, channel="bus-b"), 12, "devices.mount.params.axes.tilt.node_id",
     "already used on this bus by devices.mount.params.axes.pan.node_id (line 11)"),
    ("duplicate_bus_ids", CAN.format(pan=11, channel="bus-a"), 13, "devices.lights.params.node_id",
     "node id 12 is already used on this bus"),
]


@pytest.mark.parametrize("name,text,line,key,words", BAD_PROFILES, ids=[c[0] for c in BAD_PROFILES])
def test_a_malformed_profile_is_refused_at_its_line(tmp_path: Path, name, text, line, key, words):
    path = tmp_path / f"{name}.yaml"
    path.write_text(HEADER + text)
    with pytest.raises(ConfigError) as caught:
        load_profile(path)
    assert any(p.line == line and p.path.startswith(key) and words in p.message for p in caught.value.problems), \
        str(caught.value)


def test_the_same_node_ids_on_two_buses_and_1e_numbers_are_fine(tmp_path: Path):
    path = tmp_path / "ok.yaml"
    path.write_text(HEADER + "rig: {iron: {length: 2.4e-1}}\n" + CAN.format(pan=11, channel="bus-b"))
    profile = load_profile(path)
    assert profile.rig.iron.length == pytest.approx(0.24)  # a plain 2.4e-1 is a number (YAML 1.2), not text


BOMB = "a: &a [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{chr(98 + i)}: &{chr(98 + i)} [{', '.join([f'*{chr(97 + i)}'] * 10)}]\n" for i in range(8))


def test_an_alias_bomb_is_refused_at_the_alias_that_crosses_the_bound_before_anything_expands():
    t0 = time.process_time()
    with pytest.raises(ConfigError, match=r"^f.yaml:6:\d+: YAML alias \*e makes the file expand to more than"):
        loads(BOMB, "f.yaml")  # 10^9 nodes once expanded
    assert time.process_time() - t0 < 1.0


def test_shared_values_written_as_aliases_by_other_writers_are_read():
    import yaml

    pose = [[1.0, 0.0], [0.0, 1.0]]
    text = yaml.safe_dump({"frames": [{"T": pose}, {"T": pose}]})  # PyYAML writes the shared list once
    assert "*id001" in text
    assert loads(text, "f.yaml")[0] == {"frames": [{"T": pose}, {"T": pose}]}


def test_deep_nesting_is_refused_at_its_line_not_an_internal_error():
    with pytest.raises(ConfigError, match=rf"^f.yaml:1:\d+: nested more than {MAX_DEPTH} levels deep"):
        loads("a: " + "[" * 100000 + "]" * 100000, "f.yaml")
    assert loads("a: " + "[" * (MAX_DEPTH - 1) + "]" * (MAX_DEPTH - 1), "f.yaml")[0]["a"] is not None


TREE = Path(__file__).parents[2] / "trees" / "ironing.yaml"


@pytest.mark.parametrize("command", [["validate", "BOMB"], ["run", str(TREE), "--fast", "--scenario", "BOMB"],
                                     ["sim", "render", "BOMB", "--out", "OUT"]], ids=["validate", "run", "sim"])
def test_the_commands_refuse_an_alias_bomb_with_exit_2(tmp_path: Path, capsys, command):
    bomb = tmp_path / "bomb.yaml"
    bomb.write_text("format: ironing-scenario/1\n" + BOMB)
    assert main([a.replace("BOMB", str(bomb)).replace("OUT", str(tmp_path / "out")) for a in command]) == 2
    err = capsys.readouterr().err
    assert "YAML alias *e makes the file expand" in err and "Traceback" not in err


def test_a_work_area_of_100_m_stops_ironing_run_at_once(tmp_path: Path, capsys):
    profile = tmp_path / "far.yaml"
    profile.write_text((Path(__file__).parents[2] / "trees" / "hardware" / "sim_direct.yaml").read_text() +
                       "rig: {work_area: {min: [-100, -100], max: [100, 100]}}\n")
    t0 = time.process_time()
    assert main(["run", str(TREE), "--fast", "--hardware", str(profile)]) == 2
    assert time.process_time() - t0 < 5.0  # refused while reading the profile, before any world or reach grid
    assert "rig.work_area.max[0]: 100 is greater than the maximum of 2.0" in capsys.readouterr().err
