"""The CiA 401 lamp driver against a simulated output module on the virtual bus."""

from __future__ import annotations

import time

import pytest

from drivers.canopen.lights import CiA401Lights
from drivers.errors import CommandRefused, DeviceFault, DeviceTimeout, DeviceUnavailable


@pytest.fixture
def make_lights(context, channel):
    made = []

    def make(**params):
        lights = CiA401Lights.from_params("lights", {"channel": channel, "simulate": True, "node_id": 20,
                                                     **params}, context)
        made.append(lights)
        return lights

    yield make
    for lights in reversed(made):
        lights.shutdown()


def test_switching_is_read_back_and_reaches_the_lamps(make_lights, context):
    lights = make_lights()
    lights.bring_up()
    lamps = context.shared["sim_lamps"]
    lights.set(2, True)
    assert lights.states() == (False, True) and lamps.is_on(2)
    lights.only(1)
    assert lights.states() == (True, False)
    assert (lamps.is_on(1), lamps.is_on(2)) == (True, False)
    assert lights.sim_module.sdo[0x6200][1].raw == 0b01


def test_output_bits_come_from_the_profile(make_lights, context):
    lights = make_lights(bits=[1, 0])
    lights.bring_up()
    lights.set(1, True)
    # lamp 1 on output bit 1, which the simulated module wires to its second lamp
    assert context.shared["sim_lamps"].is_on(2)
    assert lights.states() == (True, False)


def test_a_dead_lamp_is_a_fault_naming_it(make_lights, context):
    lights = make_lights()
    lights.bring_up()
    context.shared["sim_lamps"].dead.add(2)
    lights.set(1, True)
    with pytest.raises(DeviceFault, match=r"lights \(node 20\): light 2 did not switch on \(reads back off\)"):
        lights.set(2, True)


def test_shutdown_switches_the_lamps_off(make_lights, context):
    lights = make_lights()
    lights.bring_up()
    lights.set(1, True)
    lights.shutdown()
    assert not context.shared["sim_lamps"].is_on(1)


def test_unknown_lamp_is_refused(make_lights):
    lights = make_lights()
    lights.bring_up()
    with pytest.raises(CommandRefused, match="no light 3"):
        lights.set(3, True)


def test_a_silent_module_is_a_timeout(make_lights):
    lights = make_lights(sdo_timeout=0.5)
    lights.bring_up()
    lights.sim_module.mute()
    with pytest.raises(DeviceTimeout, match=r"lights \(node 20\): no SDO answer switching light 1 on within 0.5 s"):
        lights.set(1, True)


def test_no_module_on_the_bus_fails_configure_quickly(context, channel):
    lights = CiA401Lights.from_params("lights", {"channel": channel, "node_id": 21, "sdo_timeout": 0.2}, context)
    t0 = time.monotonic()
    with pytest.raises(DeviceUnavailable, match=r"lights \(node 21\): no answer to SDO"):
        lights.bring_up()
    assert time.monotonic() - t0 < 5.0
    lights.shutdown()


def test_a_node_id_already_on_the_bus_is_refused(make_mount, context, channel):
    mount = make_mount()
    mount.bring_up()
    lights = CiA401Lights.from_params("lights", {"channel": channel, "simulate": True, "node_id": 12}, context)
    with pytest.raises(DeviceUnavailable, match="node id 12 is used twice"):
        lights.bring_up()
    lights.shutdown()


def test_mount_and_lights_share_one_bus(make_mount, make_lights, context, channel):
    mount = make_mount()
    lights = make_lights()
    mount.bring_up()
    lights.bring_up()
    assert mount.bus is lights.bus and mount.bus.users == 2
    lights.set(1, True)
    mount.move_to(0.1, 0.0, timeout=5.0)
    assert lights.states() == (True, False)
    lights.shutdown()
    assert mount.bus.users == 1
    assert mount.move_to(0.0, 0.0, timeout=5.0).pan == pytest.approx(0.0, abs=1e-4)


def test_simulated_buses_of_two_rigs_do_not_hear_each_other(sim_clock, channel):
    from drivers.registry import DriverContext

    rigs = [CiA401Lights.from_params("lights", {"channel": channel, "simulate": True, "node_id": 20},
                                     DriverContext(clock=sim_clock)) for _ in range(2)]
    try:
        for lights in rigs:
            lights.bring_up()  # the same node id on the same channel name: fine, the buses are private
        rigs[0].set(1, True)
        assert rigs[0].states() == (True, False) and rigs[1].states() == (False, False)
    finally:
        for lights in rigs:
            lights.shutdown()
