"""The CiA 402 mount driver against simulated drives on python-can's virtual bus."""

from __future__ import annotations

import struct
import time

import can
import pytest

from drivers.errors import CommandRefused, DeviceFault, DeviceTimeout, DeviceUnavailable
from drivers.lifecycle import State


def _controlwords(drive):
    seen = []
    drive.add_write_callback(lambda index, subindex, od, data: seen.append(struct.unpack("<H", data)[0])
                             if index == 0x6040 else None)
    return seen


def test_bring_up_walks_the_state_machine_and_a_move_follows_the_sim_clock(make_mount, sim_clock):
    mount = make_mount()
    mount.bring_up()
    assert mount.state is State.ACTIVE
    for drive in mount.sim_drives.values():
        assert drive.state == "OPERATION ENABLED" and drive.nmt.state == "OPERATIONAL"
    # the driver mapped the PDOs over SDO: TPDO1 synchronous with statusword + position + mode display
    tilt = mount.sim_drives["tilt"]
    assert tilt.sdo[0x1800][2].raw == 1
    assert [tilt.sdo[0x1A00][i].raw for i in (1, 2, 3)] == [0x60410010, 0x60640020, 0x60610008]
    assert tilt.sdo[0x607D][2].raw == round(0.6 * 32595.9)  # soft limit in counts on the drive too
    start = sim_clock.now()
    state = mount.move_to(0.3, -0.2, timeout=5.0)
    assert not state.moving
    assert state.pan == pytest.approx(0.3, abs=1e-4) and state.tilt == pytest.approx(-0.2, abs=1e-4)
    # 0.3 rad at 0.5 rad/s and 1 rad/s^2: 0.5 s + 0.35 s + 0.5 s (pan is the longer axis)
    assert sim_clock.now() - start == pytest.approx(1.1, abs=0.05)
    assert mount.positions() == pytest.approx((0.3, -0.2), abs=1e-4)


def test_new_set_point_handshake(make_mount):
    mount = make_mount()
    mount.bring_up()
    seen = _controlwords(mount.sim_drives["pan"])
    mount.start_move(0.1, 0.0, timeout=5.0)
    # bit 4 raised with the target (and change-set-immediately), then lowered once acknowledged
    assert seen == [0x003F, 0x002F]
    assert mount.poll().moving
    mount._wait_settled()


def test_move_outside_the_soft_limits_is_refused_before_anything_is_sent(make_mount):
    mount = make_mount()
    mount.bring_up()
    sniffer = can.Bus(interface="virtual", channel=mount.bus.channel)
    try:
        with pytest.raises(CommandRefused, match=r"mount/tilt \(node 12\).*outside the soft limits"):
            mount.start_move(0.0, 0.7, timeout=5.0)
        assert sniffer.recv(timeout=0.05) is None
    finally:
        sniffer.shutdown()


def test_homing_returns_both_axes_to_zero_and_back_to_profile_position(make_mount):
    mount = make_mount()
    mount.bring_up()
    mount.move_to(0.2, -0.1, timeout=5.0)
    state = mount.home(timeout=5.0)
    assert (state.pan, state.tilt) == pytest.approx((0.0, 0.0), abs=1e-4)
    assert all(d.mode == 1 for d in mount.sim_drives.values())
    assert mount.move_to(0.05, 0.05, timeout=5.0).pan == pytest.approx(0.05, abs=1e-4)


def test_fault_mid_move_is_reset_once_and_the_move_completes(make_mount, sim_clock):
    mount = make_mount()
    mount.bring_up()
    mount.start_move(0.4, 0.4, timeout=5.0)
    sim_clock.advance(0.3)
    mount.sim_drives["tilt"].inject_fault()
    state = mount._wait_settled()
    assert (state.pan, state.tilt) == pytest.approx((0.4, 0.4), abs=1e-4)


def test_fault_that_stays_names_axis_node_and_error_code(make_mount, sim_clock):
    mount = make_mount()
    mount.bring_up()
    mount.start_move(0.4, 0.4, timeout=5.0)
    sim_clock.advance(0.3)
    drive = mount.sim_drives["tilt"]
    drive.inject_lasting_fault(0x2310)
    with pytest.raises(DeviceFault, match=r"mount/tilt \(node 12\): drive in FAULT \(error code 0x2310 "
                                          r"\(continuous overcurrent\)\); one fault reset tried"):
        mount._wait_settled()
    assert mount.state is State.ACTIVE  # the tree may call reset_fault() later
    drive.clear_injected_fault()
    mount.reset_fault()
    assert mount.move_to(0.1, 0.1, timeout=5.0).tilt == pytest.approx(0.1, abs=1e-4)


def test_without_fault_reset_the_first_fault_is_raised(make_mount, sim_clock):
    mount = make_mount(fault_reset=False)
    mount.bring_up()
    mount.start_move(0.4, 0.4, timeout=5.0)
    sim_clock.advance(0.2)
    mount.sim_drives["pan"].inject_fault()
    with pytest.raises(DeviceFault, match=r"mount/pan \(node 11\): drive in FAULT \(error code 0x8611"):
        mount._wait_settled()


def test_a_move_that_never_arrives_times_out_on_the_sim_clock(make_mount, sim_clock):
    mount = make_mount()
    mount.bring_up()
    mount.sim_drives["pan"].stall()
    start = sim_clock.now()
    with pytest.raises(DeviceTimeout, match=r"mount/pan \(node 11\): target 0.3000 rad not reached within 2.0 s"):
        mount.move_to(0.3, 0.0, timeout=2.0)
    assert sim_clock.now() - start == pytest.approx(2.0, abs=0.05)


def test_a_drive_that_stops_answering_is_a_timeout_and_the_mount_can_recover(make_mount):
    mount = make_mount()
    mount.bring_up()
    drive = mount.sim_drives["tilt"]
    drive.mute()
    t0 = time.monotonic()
    with pytest.raises(DeviceTimeout, match=r"mount/tilt \(node 12\): no status PDO in answer to SYNC"):
        mount.move_to(0.1, 0.1, timeout=5.0)
    assert time.monotonic() - t0 < 5.0
    assert mount.state is State.ERROR
    assert mount.recover()
    mount.bring_up()  # a fresh bus with fresh simulated drives
    assert mount.move_to(0.1, 0.1, timeout=5.0).tilt == pytest.approx(0.1, abs=1e-4)


def test_lost_heartbeat_is_a_timeout_naming_the_node(make_mount, sim_clock):
    mount = make_mount(heartbeat_timeout=0.3)
    mount.bring_up()
    mount.move_to(0.05, 0.05, timeout=5.0)
    mount.sim_drives["pan"].stop_heartbeat()
    sim_clock.advance(0.2)
    mount.poll()  # still within the limit
    sim_clock.advance(0.2)
    with pytest.raises(DeviceTimeout, match=r"mount/pan \(node 11\): no heartbeat for 0\.[34]\d s"):
        mount.poll()


def test_no_drive_on_the_bus_fails_configure_quickly(context, channel):
    from drivers.canopen.mount import CiA402Mount

    from .conftest import mount_params

    mount = CiA402Mount.from_params("mount", mount_params(channel, simulate=False, sdo_timeout=0.2), context)
    t0 = time.monotonic()
    with pytest.raises(DeviceUnavailable, match=r"mount/pan \(node 11\): no answer to SDO within 0.2 s"):
        mount.bring_up()
    assert time.monotonic() - t0 < 5.0
    mount.shutdown()


def test_commands_are_refused_unless_active(make_mount):
    mount = make_mount()
    with pytest.raises(CommandRefused, match="unconfigured"):
        mount.start_move(0.0, 0.0, timeout=1.0)


def test_bad_axis_parameters_are_one_line_errors(context, channel):
    from drivers.canopen.mount import CiA402Mount

    from .conftest import AXES, mount_params

    axes = {"pan": dict(AXES["pan"], min=0.5, max=0.1), "tilt": AXES["tilt"]}
    with pytest.raises(ValueError, match=r"mount/pan: min \(0.5\) must be below max \(0.1\)"):
        CiA402Mount.from_params("mount", dict(mount_params(channel), axes=axes), context)
    axes = {"pan": AXES["pan"], "tilt": dict(AXES["tilt"], node_id=11)}
    with pytest.raises(ValueError, match="different node ids"):
        CiA402Mount.from_params("mount", dict(mount_params(channel), axes=axes), context)


def test_a_drive_in_fault_at_power_up_is_reset_once_at_activation(make_mount):
    mount = make_mount()
    mount.configure()
    mount.sim_drives["pan"].inject_fault(0x3210)
    mount.activate()  # the fault's cause is gone: one reset brings the drive up
    assert mount.move_to(0.1, 0.0, timeout=5.0).pan == pytest.approx(0.1, abs=1e-4)


def test_a_drive_stuck_in_fault_fails_activation_naming_it(make_mount):
    mount = make_mount()
    mount.configure()
    mount.sim_drives["tilt"].inject_lasting_fault(0x3210)
    with pytest.raises(DeviceFault, match=r"mount/tilt \(node 12\): drive in FAULT \(error code 0x3210 \(DC link "
                                          r"overvoltage\)\) at activation; one fault reset tried"):
        mount.activate()
    assert mount.state is State.ERROR
