"""The shipped profiles: sim.yaml runs the CANopen drivers against the simulated world, lab.yaml fails fast here."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from drivers.errors import DeviceUnavailable
from drivers.profile import build_drivers, load_profile, make_clock

ROOT = Path(__file__).resolve().parents[2]


def test_both_profiles_validate_with_the_real_drivers():
    sim, lab, emulated = load_profile("sim"), load_profile("lab"), load_profile("lab_emulated")
    assert {r: s.driver for r, s in emulated.devices.items()} == {
        "mount": "cia402_mount", "lights": "cia401_lights", "camera": "sim_camera", "robot": "baxter_rosbridge"}
    assert {r: s.driver for r, s in sim.devices.items()} == {
        "mount": "cia402_mount", "lights": "cia401_lights", "camera": "sim_camera", "robot": "sim_baxter"}
    assert {r: s.driver for r, s in lab.devices.items()} == {
        "mount": "cia402_mount", "lights": "cia401_lights", "camera": "azure_kinect", "robot": "baxter_rosbridge"}
    assert sim.clock == "sim" and lab.clock == "wall"


def test_sim_profile_moves_the_world_mount_over_the_virtual_bus():
    from drivers.sim import make_world

    profile = load_profile("sim")
    clock = make_clock(profile)
    world = make_world(profile.path.parent.parent / "scenarios" / "default.yaml", clock, profile.rig)
    drivers = build_drivers(profile, clock, world)
    try:
        drivers.mount.bring_up()
        drivers.lights.bring_up()
        state = drivers.mount.move_to(0.2, -0.1, timeout=5.0)
        assert (state.pan, state.tilt) == pytest.approx((0.2, -0.1), abs=1e-4)
        assert world.mount.angles() == pytest.approx((0.2, -0.1), abs=1e-4)
        drivers.lights.only(2)
        assert (world.lamps.is_on(1), world.lamps.is_on(2)) == (False, True)
    finally:
        drivers.shutdown()
    assert not world.lamps.is_on(2)


def test_lab_profile_without_its_hardware_fails_fast_naming_each_device():
    profile = load_profile("lab")
    drivers = build_drivers(profile, make_clock(profile))
    names = {}
    try:
        for device in drivers.devices():
            t0 = time.monotonic()
            with pytest.raises(DeviceUnavailable) as caught:
                device.bring_up()
            assert time.monotonic() - t0 < 5.0
            names[device.role] = str(caught.value)
    finally:
        drivers.shutdown()
    assert names["mount"].startswith("mount: cannot open CAN interface 'socketcan' channel 'can0'")
    assert names["lights"].startswith("lights (node 20): cannot open CAN interface")
    assert names["camera"].startswith("camera: Azure Kinect SDK missing")
    assert names["robot"].startswith("robot: no rosbridge ws://011502P0001.local:9090 within 3.0 s")
    assert all("\n" not in m for m in names.values())


BAD_MOUNT = """format: ironing-hardware/1
clock: wall
devices:
  mount:
    driver: cia402_mount
    params:
      interface: socketcan
      channel: can0
      heartbeat_period: 0.5
      heartbeat_timeout: 0.2
      axes:
        pan:  {node_id: 11, counts_per_rad: 32595.9, min: 0.5, max: -0.5, homing_method: 35}
        tilt: {node_id: 12, counts_per_rad: 32595.9, min: -0.5, max: 0.5}
"""


def test_mount_parameters_a_schema_cannot_check_are_refused_at_their_line(tmp_path):
    from drivers.yamlsource import ConfigError

    path = tmp_path / "bad.yaml"
    path.write_text(BAD_MOUNT)
    with pytest.raises(ConfigError) as caught:
        load_profile(path)
    said = [f"{p.line}: {p.message}" for p in caught.value.problems]
    assert said == [
        "10: 0.2 s must be longer than heartbeat_period (0.5 s)",
        "12: min (0.5) must be below max (-0.5)",
        "12: method 35 makes the current position home: only where the mechanics put the mount at a known pose "
        "at power-up (say so with home_pose_known: true), else use a switch or index method",
        "13: homing_method is required for a real drive: the CiA 402 method that homes this axis (0 for none: "
        "an absolute encoder)",
    ]


def test_fingers_that_do_not_reach_the_frame_the_controller_grips_at_are_refused_at_their_line(tmp_path):
    from drivers.yamlsource import ConfigError

    text = (ROOT / "trees" / "hardware" / "lab_emulated.yaml").read_text()
    path = tmp_path / "fingers.yaml"
    path.write_text(text.replace("left: {finger_length: 0.1127", "left: {finger_length: 0.075"))
    line = next(i for i, t in enumerate(path.read_text().splitlines(), 1) if "finger_length: 0.075" in t)
    with pytest.raises(ConfigError) as caught:
        load_profile(path)
    assert [(p.line, p.message) for p in caught.value.problems] == [
        (line, "0.075 m fingers put the tips 0.1200 m from the hand, but the controller grips at the URDF's "
               "left_gripper frame, 0.1577 m: fit 0.1127 m fingers (a grip would be 3.8 cm off)")]
