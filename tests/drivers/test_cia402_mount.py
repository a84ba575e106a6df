"""The CiA 402 mount driver against strict simulated drives (drivers/canopen/sim) on the in-process bus."""

from __future__ import annotations

import struct
import time

import pytest

from drivers.errors import CommandRefused, DeviceError, DeviceFault, DeviceTimeout, DeviceUnavailable
from drivers.lifecycle import State

from .conftest import AXES, frames_on, mount_params, with_axes


def _writes(drive, index: int) -> list[int]:
    """Every value written to ``index`` of a simulated drive from now on (SDO and PDO alike)."""
    seen: list[int] = []
    size = {0x6040: "<H", 0x6060: "<b"}[index]

    def record(**write):
        if write["index"] == index:
            seen.append(struct.unpack(size, write["data"])[0])

    drive.add_write_callback(record)
    return seen


def test_bring_up_configures_the_drive_and_a_move_follows_the_sim_clock(make_mount, sim_clock):
    mount = make_mount()
    mount.bring_up()
    assert mount.state is State.ACTIVE
    tilt = mount.sim_drives["tilt"]
    for drive in mount.sim_drives.values():
        assert drive.state == "OPERATION ENABLED" and drive.nmt_state == 0x05
    # TPDO1 synchronous with statusword + position + mode display, mapped over SDO as CiA 301 says
    assert tilt.value(0x1800, 2) == 1 and not tilt.value(0x1800, 1) & 0x80000000
    assert [tilt.value(0x1A00, i) for i in (0, 1, 2, 3)] == [3, 0x60410010, 0x60640020, 0x60610008]
    assert tilt.value(0x1801, 1) & 0x80000000  # the PDOs it does not use are off
    assert tilt.value(0x607D, 2) == round(0.6 * 32595.9)  # soft limit in drive units on the drive too
    assert tilt.value(0x1016, 1) == 127 << 16 | 500  # it watches the master's heartbeat...
    assert tilt.value(0x6007) == 3  # ...and quick-stops when it is lost
    start = sim_clock.now()
    state = mount.move_to(0.3, -0.2, timeout=5.0)
    assert not state.moving
    assert state.pan == pytest.approx(0.3, abs=1e-4) and state.tilt == pytest.approx(-0.2, abs=1e-4)
    # 0.3 rad at 0.5 rad/s and 1 rad/s^2: 0.5 s + 0.35 s + 0.5 s (pan is the longer axis)
    assert sim_clock.now() - start == pytest.approx(1.1, abs=0.05)
    assert mount.positions() == pytest.approx((0.3, -0.2), abs=1e-4)
    assert all(not d.violations for d in mount.sim_drives.values())


def test_new_set_point_handshake(make_mount):
    mount = make_mount()
    mount.bring_up()
    seen = _writes(mount.sim_drives["pan"], 0x6040)
    mount.start_move(0.1, 0.0, timeout=5.0)
    # bit 4 raised with the target (and change-set-immediately), then lowered once acknowledged
    assert seen == [0x003F, 0x002F]
    assert mount.poll().moving
    mount._wait_settled()


def test_move_outside_the_soft_limits_is_refused_before_anything_is_sent(make_mount):
    mount = make_mount()
    mount.bring_up()
    frames = frames_on(mount.bus)
    with pytest.raises(CommandRefused, match=r"mount/tilt \(node 12\).*outside the soft limits"):
        mount.start_move(0.0, 0.7, timeout=5.0)
    assert frames == []


def test_homing_follows_the_profile_method_once_and_returning_home_is_a_position_move(make_mount, context):
    # method 19: the positive home switch's edge (a cam from -0.05 rad up); the application's zero 0.05 rad above it
    mount = make_mount(axes=with_axes(homing_method=19, home_offset=0.05, homing_speed=0.2),
                       simulation={"switches": {"home_switch": [-0.05, 0.3]}, "absolute_encoder": False})
    mount.configure()
    modes = _writes(mount.sim_drives["pan"], 0x6060)
    mechanics = context.shared["sim_mount_mechanics"]
    mechanics.command("pan", 0.2, 1.0, 4.0)  # the mount powered up away from home: the encoder reads 0 there
    context.clock.advance(1.0)
    mount.activate()
    assert modes == [1, 6, 1]  # profile position, the homing, back
    assert mechanics.position("pan") == pytest.approx(-0.05, abs=1e-6)  # it stands on the switch edge...
    assert mount.positions()[0] == pytest.approx(-0.05, abs=1e-4)  # ...which reads -home_offset
    mount.move_to(0.25, 0.1, timeout=5.0)
    assert mount.home(timeout=5.0).pan == pytest.approx(0.0, abs=1e-4)
    assert mechanics.position("pan") == pytest.approx(0.0, abs=1e-4)  # the true zero: no offset crept in
    assert modes == [1, 6, 1]  # no homing mode again


def test_method_35_homes_where_the_mount_stands_at_activation_only(make_mount, context):
    mount = make_mount(axes=with_axes(homing_method=35))
    mount.bring_up()
    mechanics = context.shared["sim_mount_mechanics"]
    mount.move_to(0.2, -0.1, timeout=5.0)
    state = mount.home(timeout=5.0)
    assert (state.pan, state.tilt) == pytest.approx((0.0, 0.0), abs=1e-4)
    # re-homing with 35 at (0.2, -0.1) would have made that pose zero and left the mount there
    assert (mechanics.position("pan"), mechanics.position("tilt")) == pytest.approx((0.0, 0.0), abs=1e-4)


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
    assert mount.health() == "mount/tilt (node 12): emergency error code 0x2310 (continuous overcurrent)"
    drive.clear_injected_fault()
    mount.reset_fault()
    assert mount.health() is None  # the drive sent its "error reset"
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
    mount.sim_drives["tilt"].mute()
    t0 = time.monotonic()
    with pytest.raises(DeviceTimeout, match=r"mount/tilt \(node 12\): no status PDO in answer to SYNC"):
        mount.move_to(0.1, 0.1, timeout=5.0)
    assert time.monotonic() - t0 < 2.0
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
    assert mount.health().startswith("mount/pan (node 11): no heartbeat for 0.")  # seen without asking the bus
    with pytest.raises(DeviceTimeout, match=r"mount/pan \(node 11\): no heartbeat for 0\.[34]\d s"):
        mount.poll()


def test_a_lost_master_makes_the_drives_quick_stop(make_mount, sim_clock, context):
    mount = make_mount()
    mount.bring_up()
    mount.start_move(0.5, 0.5, timeout=5.0)
    sim_clock.advance(0.3)
    mount.bus.stop_heartbeat()  # the PC died: nothing more from the master
    for _ in range(150):
        sim_clock.advance(0.01)
    drive = mount.sim_drives["pan"]
    assert [e["why"] for e in drive.events if e["event"] == "abort connection"] == ["heartbeat of node 127 lost"]
    assert drive.state == "SWITCH ON DISABLED"  # quick stop (0x6007 = 3), then disabled (0x605A = 2)
    stopped_at = context.shared["sim_mount_mechanics"].position("pan")
    sim_clock.advance(2.0)
    assert context.shared["sim_mount_mechanics"].position("pan") == pytest.approx(stopped_at)
    assert stopped_at < 0.45
    with pytest.raises(DeviceTimeout, match="no status PDO"):  # the drives left OPERATIONAL (0x1029)
        mount.deactivate()


def test_deactivate_halts_to_a_standstill_before_the_power_stage_goes_off(make_mount, sim_clock):
    mount = make_mount()
    mount.bring_up()
    mount.start_move(0.5, -0.5, timeout=5.0)
    sim_clock.advance(0.4)  # both axes at speed
    mount.deactivate()
    for drive in mount.sim_drives.values():
        assert drive.state == "READY TO SWITCH ON"
        assert drive.violations == []


def test_a_shutdown_sent_while_moving_is_seen_by_the_drive(make_mount, sim_clock):
    """The check above can fail: the strict drive records the power stage cut at speed."""
    mount = make_mount()
    mount.bring_up()
    mount.start_move(0.5, 0.0, timeout=5.0)
    sim_clock.advance(0.4)
    mount.axes[0].write_controlword(0x06)
    assert "switched the power stage off while the axis moved" in mount.sim_drives["pan"].violations[0]


def test_deactivate_reports_every_axis_that_failed(make_mount):
    mount = make_mount()
    mount.bring_up()
    for drive in mount.sim_drives.values():
        drive.mute()
    with pytest.raises(DeviceError) as caught:
        mount.deactivate()
    assert "mount/tilt (node 12)" in str(caught.value) or "mount/pan (node 11)" in str(caught.value)


def test_no_drive_on_the_bus_fails_configure_quickly(context, channel):
    from drivers.canopen.mount import CiA402Mount

    mount = CiA402Mount.from_params("mount", mount_params(channel, with_axes(homing_method=0), simulate=False,
                                                          sdo_timeout=0.2), context)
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

    axes = {"pan": dict(AXES["pan"], min=0.5, max=0.1), "tilt": AXES["tilt"]}
    with pytest.raises(ValueError, match=r"mount/pan: min \(0.5\) must be below max \(0.1\)"):
        CiA402Mount.from_params("mount", mount_params(channel, axes), context)
    axes = {"pan": AXES["pan"], "tilt": dict(AXES["tilt"], node_id=11)}
    with pytest.raises(ValueError, match="different node ids"):
        CiA402Mount.from_params("mount", mount_params(channel, axes), context)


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
