"""The CiA 401 lamp driver against a strict simulated I/O module (drivers/canopen/sim/io401.py)."""

from __future__ import annotations

import time

import pytest

from drivers.canopen.lights import CiA401Lights
from drivers.errors import CommandRefused, DeviceFault, DeviceTimeout, DeviceUnavailable

from .conftest import vendor_eds

FEEDBACK = {"bits": [0, 1]}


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


def test_switching_reaches_the_lamps_and_their_feedback_confirms_it(make_lights, context):
    lights = make_lights(feedback=FEEDBACK)
    lights.bring_up()
    lamps = context.shared["sim_lamps"]
    lights.set(2, True)
    assert lights.states() == (False, True) and lamps.lit(2)
    lights.only(1)
    assert lights.states() == (True, False)
    assert (lamps.lit(1), lamps.lit(2)) == (True, False)
    assert lights.sim_module.value(0x6200, 1) == 0b01


def test_output_bits_and_feedback_bits_come_from_the_profile(make_lights, context):
    lights = make_lights(bits=[3, 5], feedback={"bits": [6, 7]})
    lights.bring_up()
    lights.set(2, True)
    assert lights.sim_module.value(0x6200, 1) == 1 << 5
    assert lights.sim_module.value(0x6000, 1) == 1 << 7
    assert context.shared["sim_lamps"].lit(2) and lights.states() == (False, True)


def test_with_feedback_a_dead_lamp_is_a_fault_naming_it_and_its_input(make_lights, context):
    lights = make_lights(feedback=FEEDBACK)
    lights.bring_up()
    context.shared["sim_lamps"].dead.add(2)
    lights.set(1, True)
    with pytest.raises(DeviceFault, match=r"lights \(node 20\): light 2 did not switch on: its feedback "
                                          r"\(input bit 1 of 0x6000:1\) reads off"):
        lights.set(2, True)


def test_without_feedback_the_driver_does_not_claim_to_see_the_lamp(make_lights, context):
    lights = make_lights()
    lights.bring_up()
    context.shared["sim_lamps"].dead.add(2)
    lights.set(2, True)  # nothing can say the bulb is dead: 0x6200 reads back what was written (CiA 401)
    assert lights.sim_module.value(0x6200, 1) == 0b10 and not context.shared["sim_lamps"].lit(2)
    assert lights.states() == (False, True)  # the commanded outputs, as documented


def test_shutdown_switches_the_lamps_off(make_lights, context):
    lights = make_lights()
    lights.bring_up()
    lights.set(1, True)
    lights.shutdown()
    assert not context.shared["sim_lamps"].is_on(1)


def test_a_lost_master_switches_the_lamps_off(make_lights, context, sim_clock):
    lights = make_lights()
    lights.bring_up()
    assert lights.sim_module.value(0x6206, 1) & 0b11 == 0b11 and lights.sim_module.value(0x6207, 1) & 0b11 == 0
    lights.set(1, True)
    sim_clock.advance(0.2)  # the module watches the master's heartbeat once it has heard one (CiA 301)
    lights.bus.stop_heartbeat()
    for _ in range(60):
        sim_clock.advance(0.01)
    assert not context.shared["sim_lamps"].is_on(1)


def test_unknown_lamp_is_refused(make_lights):
    lights = make_lights()
    lights.bring_up()
    with pytest.raises(CommandRefused, match="no light 3"):
        lights.set(3, True)


def test_a_silent_module_is_a_timeout(make_lights):
    lights = make_lights(sdo_timeout=0.2)
    lights.bring_up()
    lights.sim_module.mute()
    with pytest.raises(DeviceTimeout, match=r"lights \(node 20\): no SDO answer switching light 1 on within 0.2 s"):
        lights.set(1, True)
    lights.sim_module.mute(False)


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
    lights = make_lights(feedback=FEEDBACK)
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


def test_canopennode_example_module_as_master_eds_and_as_the_device(make_lights, context):
    """CANopenNode's example I/O EDS: its lower-case comment key is read, its device type 0 is its own."""
    eds = vendor_eds("CANopenNode_IO.eds")
    lights = make_lights(eds=eds, feedback=FEEDBACK)
    lights.bring_up()
    lights.set(2, True)
    assert lights.states() == (False, True)
    context.shared["sim_lamps"].dead.add(1)
    with pytest.raises(DeviceFault, match="light 1 did not switch on"):
        lights.set(1, True)


def test_a_module_that_is_not_what_the_master_eds_says_is_refused_naming_the_remedy(make_lights):
    lights = make_lights(simulation={"eds": vendor_eds("CANopenNode_IO.eds")})  # the device reports type 0
    with pytest.raises(DeviceFault, match=r"not a CiA 401 I/O module \(device type 0x00000000, profile 0\); "
                                          r"if it is the device you mean, name its own EDS"):
        lights.bring_up()


def test_feedback_on_a_module_without_inputs_is_refused_at_configure(make_lights, tmp_path):
    from drivers.canopen import IO_EDS

    text = IO_EDS.read_text()
    start = text.index("[6000]")
    end = text.index("[6002]")
    stripped = tmp_path / "no_inputs.eds"
    stripped.write_text(text[:start] + text[end:].replace("0x6000\r\n", ""))
    lights = make_lights(eds=str(stripped), feedback=FEEDBACK)
    with pytest.raises(DeviceFault, match=r"has no 0x6000:1 for the lamp feedback the profile names"):
        lights.bring_up()
