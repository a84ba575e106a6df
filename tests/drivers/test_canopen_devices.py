"""The simulated CANopen devices hold a master to CiA 301 / 402 / 401: checked over the bus with plain canopen.

These tests talk to the models with the ``canopen`` library directly (no
driver), so that what they check is the device's behaviour, not the driver's
habits. Expected values come from the specifications' tables, written out
here, not from the model's code.
"""

from __future__ import annotations

import itertools
import struct

import canopen
import pytest
from canopen.sdo import SdoAbortedError

from drivers.canopen import DRIVE_EDS, IO_EDS
from drivers.canopen.dictionary import load_dictionary
from drivers.canopen.sim import (AxisSwitches, DeviceHost, Drive402Model, DriveSetup, IoModule401Model, LampBank,
                                 MountMechanics, in_process_network)

from .conftest import vendor_eds

_names = itertools.count()


@pytest.fixture
def bus(sim_clock):
    """(master network, device host) on a fresh in-process channel."""
    name = f"devices-{next(_names)}"
    host = DeviceHost(name, sim_clock)
    master = in_process_network(name)
    yield master, host
    master.disconnect()
    host.close()


def _drive(bus, sim_clock, eds=DRIVE_EDS, **setup):
    master, host = bus
    mechanics = MountMechanics(sim_clock)
    drive = Drive402Model(11, "pan", mechanics, sim_clock, DriveSetup(**setup), eds=str(eds))
    host.add(drive)
    node = canopen.RemoteNode(11, str(eds))
    master.add_node(node)
    return node, drive, mechanics


def _abort(call) -> int:
    with pytest.raises(SdoAbortedError) as caught:
        call()
    return caught.value.code


def _u32(value: int) -> bytes:
    return struct.pack("<I", value)


# ---------------------------------------------------------------- CiA 301
def test_pdo_mapping_only_while_the_pdo_is_invalid_and_its_count_is_zero(bus, sim_clock):
    node, drive, _ = _drive(bus, sim_clock, vendor_eds("technosoft_iPOS.eds"))
    sdo = node.sdo
    assert not drive.value(0x1800, 1) & 0x80000000  # TPDO1 valid by its EDS default
    assert _abort(lambda: sdo.download(0x1A00, 1, _u32(0x60640020))) == 0x06010000  # valid: refused
    sdo.download(0x1800, 1, _u32(0x8000018B))
    assert _abort(lambda: sdo.download(0x1A00, 1, _u32(0x60640020))) == 0x06010000  # count 1: still refused
    sdo.download(0x1A00, 0, b"\x00")
    sdo.download(0x1A00, 1, _u32(0x60640020))
    assert _abort(lambda: sdo.download(0x1A00, 2, _u32(0x605A0010))) == 0x06040041  # not PDO-mappable
    assert _abort(lambda: sdo.download(0x1A00, 2, _u32(0x60640010))) == 0x06040041  # wrong length
    assert _abort(lambda: sdo.download(0x1A00, 2, _u32(0x60840020))) == 0x06020000  # no such object
    sdo.download(0x1A00, 2, _u32(0x60640020))
    sdo.download(0x1A00, 3, _u32(0x60640020))
    assert _abort(lambda: sdo.download(0x1A00, 0, b"\x03")) == 0x06040042  # 96 bits > 64
    sdo.download(0x1A00, 0, b"\x01")
    sdo.download(0x1800, 1, _u32(0x18B))  # valid again


def test_pdo_communication_parameters(bus, sim_clock):
    node, drive, _ = _drive(bus, sim_clock, vendor_eds("technosoft_iPOS.eds"))
    sdo = node.sdo
    assert _abort(lambda: sdo.download(0x1800, 1, _u32(0x18C))) == 0x06090030  # another CAN-ID while valid
    assert _abort(lambda: sdo.download(0x1400, 3, b"\x00\x00")) == 0x06090011  # an iPOS RPDO has no sub 3
    sdo.download(0x1800, 1, _u32(0x8000018B))
    assert _abort(lambda: sdo.download(0x1800, 1, _u32(0x70B))) == 0x06090030  # a heartbeat CAN-ID
    assert _abort(lambda: sdo.download(0x1800, 2, b"\xF5")) == 0x06090030  # transmission type 245: reserved
    sdo.download(0x1A00, 0, b"\x00")
    assert _abort(lambda: sdo.download(0x1800, 1, _u32(0x18B))) == 0x06090030  # valid with an empty mapping


def test_heartbeat_consumer_entries_must_name_different_nodes(bus, sim_clock):
    node, _, _ = _drive(bus, sim_clock)  # the shipped EDS: two consumer entries
    node.sdo.download(0x1016, 1, _u32(0x7F01F4))
    assert _abort(lambda: node.sdo.download(0x1016, 2, _u32(0x7F0100))) == 0x06040043


def test_a_synchronous_rpdo_takes_effect_at_the_next_sync(bus, sim_clock):
    master, _ = bus
    node, drive, _ = _drive(bus, sim_clock)
    sdo = node.sdo
    sdo.download(0x1400, 1, _u32(0x8000020B))
    sdo.download(0x1400, 2, b"\x01")  # synchronous
    sdo.download(0x1400, 1, _u32(0x20B))
    node.nmt.send_command(1)
    master.send_message(0x20B, struct.pack("<Hi", 0x06, 0))  # the default mapping: controlword + target
    sim_clock.advance(0.01)
    assert drive.state == "SWITCH ON DISABLED"  # not yet: it waits for the SYNC
    master.sync.transmit()
    sim_clock.advance(0.01)
    assert drive.state == "READY TO SWITCH ON"


def test_an_rpdo_of_the_wrong_length_is_not_processed(bus, sim_clock):
    master, _ = bus
    node, drive, _ = _drive(bus, sim_clock)
    node.nmt.send_command(1)
    sim_clock.advance(0.01)
    master.send_message(0x20B, struct.pack("<H", 0x06))  # 2 bytes where 6 are mapped
    sim_clock.advance(0.01)
    assert drive.state == "SWITCH ON DISABLED"
    assert {"event": "emcy", "code": 0x8210} in [{k: e[k] for k in ("event", "code")} for e in drive.events
                                                   if e["event"] == "emcy"]


def test_no_sdo_in_nmt_stopped(bus, sim_clock):
    node, _, _ = _drive(bus, sim_clock)
    node.sdo.RESPONSE_TIMEOUT = 0.05
    node.nmt.send_command(2)
    with pytest.raises(canopen.sdo.SdoCommunicationError):
        node.sdo.upload(0x1000, 0)


# ---------------------------------------------------------------- CiA 402
def _statusword(node) -> int:
    return int.from_bytes(node.sdo.upload(0x6041, 0), "little")


def _state(sw: int) -> str:
    # CiA 402 statusword table (bits 6, 5, 3, 2, 1, 0)
    for mask, bits, name in ((0x4F, 0x40, "SWITCH ON DISABLED"), (0x6F, 0x21, "READY TO SWITCH ON"),
                             (0x6F, 0x23, "SWITCHED ON"), (0x6F, 0x27, "OPERATION ENABLED"),
                             (0x6F, 0x07, "QUICK STOP ACTIVE"), (0x4F, 0x08, "FAULT"),
                             (0x4F, 0x0F, "FAULT REACTION ACTIVE"),
                             (0x4F, 0x00, "NOT READY TO SWITCH ON")):
        if sw & mask == bits:
            return name
    return "?"


def _cw(node, value: int) -> None:
    node.sdo.download(0x6040, 0, struct.pack("<H", value))


def _enable(node, sim_clock) -> None:
    sim_clock.advance(0.05)
    for cw in (0x06, 0x07, 0x0F):
        _cw(node, cw)
        sim_clock.advance(0.05)
    assert _state(_statusword(node)) == "OPERATION ENABLED"


def test_transitions_take_time_and_the_statusword_shows_the_old_state_meanwhile(bus, sim_clock):
    node, _, _ = _drive(bus, sim_clock, transition_time=0.004, power_time=0.02)
    sim_clock.advance(0.05)
    _cw(node, 0x06)
    assert _state(_statusword(node)) == "SWITCH ON DISABLED"
    sim_clock.advance(0.005)
    assert _state(_statusword(node)) == "READY TO SWITCH ON"
    _cw(node, 0x07)
    sim_clock.advance(0.01)
    assert _state(_statusword(node)) == "READY TO SWITCH ON"  # switch on (3) takes the power stage's 20 ms
    sim_clock.advance(0.015)
    assert _state(_statusword(node)) == "SWITCHED ON"


@pytest.mark.parametrize("cw, expected", [
    (0x86, "SWITCH ON DISABLED"),  # bit 7 set: no command (shutdown needs bit 7 = 0)
    (0x0E, "READY TO SWITCH ON"),  # shutdown: xxxx x110, bit 3 does not matter
    (0x0F, "SWITCH ON DISABLED"),  # switch on + enable is no transition from SWITCH ON DISABLED
    (0x02, "SWITCH ON DISABLED"),  # quick stop
])
def test_controlword_commands_are_decoded_with_the_profiles_masks(bus, sim_clock, cw, expected):
    node, _, _ = _drive(bus, sim_clock)
    sim_clock.advance(0.05)
    _cw(node, cw)
    sim_clock.advance(0.05)
    assert _state(_statusword(node)) == expected


def test_halt_stops_the_axis_and_sets_target_reached_at_standstill(bus, sim_clock):
    node, drive, mechanics = _drive(bus, sim_clock)
    _enable(node, sim_clock)
    node.sdo.download(0x6060, 0, b"\x01")
    node.sdo.download(0x6081, 0, _u32(16000))
    node.sdo.download(0x607A, 0, struct.pack("<i", 30000))
    _cw(node, 0x3F)
    _cw(node, 0x2F)
    sim_clock.advance(0.3)
    _cw(node, 0x12F)  # halt
    assert not _statusword(node) & (1 << 10)  # still braking
    sim_clock.advance(2.0)
    sw = _statusword(node)
    assert sw & (1 << 10) and _state(sw) == "OPERATION ENABLED"
    assert mechanics.position("pan") < 30000 / 32595.9
    _cw(node, 0x06)
    assert drive.violations == []  # standing: the power stage may go off


def test_unknown_homing_methods_and_modes_are_refused(bus, sim_clock):
    node, _, _ = _drive(bus, sim_clock)
    for reserved in (15, 16, 31, 32, 36):
        assert _abort(lambda m=reserved: node.sdo.download(0x6098, 0, struct.pack("<b", m))) == 0x06090030
    assert _abort(lambda: node.sdo.download(0x6060, 0, b"\x03")) == 0x06090030  # profile velocity: not in 0x6502


# Home positions by the method tables of CiA 402, for an axis with limit switches at -0.6 / +0.6 rad, a home
# cam from -0.1 to 0.2 rad and index pulses every 0.1 rad at 0.05 + k 0.1 (written out here, not computed).
SWITCHES = AxisSwitches(negative_limit=-0.6, positive_limit=0.6, home_switch=(-0.1, 0.2), index_period=0.1,
                        index_phase=0.05)
HOME = {
    1: -0.55, 2: 0.55, 17: -0.6, 18: 0.6,  # limit switch; with index: the first pulse back inside
    3: -0.15, 4: -0.05, 19: -0.1, 20: -0.1,  # positive home switch (its edge at -0.1)
    5: 0.25, 6: 0.15, 21: 0.2, 22: 0.2,  # negative home switch (its edge at 0.2)
    7: -0.15, 8: -0.05, 9: 0.15, 10: 0.25, 11: 0.25, 12: 0.15, 13: -0.05, 14: -0.15,
    23: -0.1, 24: -0.1, 25: 0.2, 26: 0.2, 27: 0.2, 28: 0.2, 29: -0.1, 30: -0.1,
}


@pytest.mark.parametrize("method", sorted(HOME))
@pytest.mark.parametrize("start", [-0.4, 0.05, 0.4])
def test_each_homing_method_homes_where_its_table_says(bus, sim_clock, method, start):
    node, drive, mechanics = _drive(bus, sim_clock, switches=SWITCHES)
    mechanics.command("pan", start, 2.0, 10.0)
    sim_clock.advance(1.0)
    _enable(node, sim_clock)
    node.sdo.download(0x6060, 0, b"\x06")
    node.sdo.download(0x6098, 0, struct.pack("<b", method))
    node.sdo.download(0x6099, 1, _u32(40000))
    node.sdo.download(0x6099, 2, _u32(8000))
    node.sdo.download(0x609A, 0, _u32(300000))
    node.sdo.download(0x607C, 0, struct.pack("<i", 1000))
    _cw(node, 0x0F)
    _cw(node, 0x1F)
    for _ in range(200):
        sim_clock.advance(0.05)
        if _statusword(node) & 0x3400 == 0x1400:
            break
    assert _statusword(node) & 0x3400 == 0x1400  # bits 13, 12, 10: homing attained
    assert mechanics.position("pan") == pytest.approx(HOME[method], abs=1e-6)
    position = struct.unpack("<i", node.sdo.upload(0x6064, 0))[0]
    assert position == -1000  # at home the position reads -(home offset)


def test_method_35_homes_without_moving_and_a_missing_switch_is_a_homing_error(bus, sim_clock):
    node, drive, mechanics = _drive(bus, sim_clock, switches=AxisSwitches(negative_limit=None))
    mechanics.command("pan", 0.3, 2.0, 10.0)
    sim_clock.advance(1.0)
    _enable(node, sim_clock)
    node.sdo.download(0x6060, 0, b"\x06")
    node.sdo.download(0x6098, 0, struct.pack("<b", 35))
    _cw(node, 0x1F)
    sim_clock.advance(0.01)
    assert _statusword(node) & 0x3400 == 0x1400 and mechanics.position("pan") == pytest.approx(0.3)
    assert struct.unpack("<i", node.sdo.upload(0x6064, 0))[0] == 0
    _cw(node, 0x0F)
    node.sdo.download(0x6098, 0, struct.pack("<b", 17))  # the negative limit switch this axis lacks
    _cw(node, 0x1F)
    sim_clock.advance(0.01)
    assert _statusword(node) & 0x3400 == 0x2400  # homing error, standing


def test_a_drive_without_optional_objects_answers_as_its_eds_says(bus, sim_clock):
    node, _, _ = _drive(bus, sim_clock, vendor_eds("technosoft_iPOS.eds"))
    assert _abort(lambda: node.sdo.upload(0x6084, 0)) == 0x06020000
    assert _abort(lambda: node.sdo.upload(0x603F, 0)) == 0x06020000
    prl, _, _ = _drive_at(bus, sim_clock, 12, vendor_eds("PRL120.eds"))
    assert _abort(lambda: prl.sdo.upload(0x6098, 0)) == 0x06020000


def _drive_at(bus, sim_clock, node_id, eds):
    master, host = bus
    drive = Drive402Model(node_id, "tilt", MountMechanics(sim_clock), sim_clock, DriveSetup(), eds=str(eds))
    host.add(drive)
    node = canopen.RemoteNode(node_id, str(eds))
    master.add_node(node)
    return node, drive, None


# ---------------------------------------------------------------- CiA 401
def _module(bus, sim_clock, eds=IO_EDS):
    master, host = bus
    lamps = LampBank()
    module = IoModule401Model(20, lamps, sim_clock, eds=str(eds))
    host.add(module)
    node = canopen.RemoteNode(20, load_dictionary(eds, 20))  # the tolerant reader: CANopenNode's lower-case key
    master.add_node(node)
    return node, module, lamps


@pytest.mark.parametrize("eds", ["shipped", "CANopenNode_IO.eds"])
def test_the_output_image_reads_back_as_written_and_the_inputs_carry_the_lamps(bus, sim_clock, eds):
    node, _, lamps = _module(bus, sim_clock, IO_EDS if eds == "shipped" else vendor_eds(eds))
    lamps.dead.add(2)
    node.sdo.download(0x6200, 1, b"\x03")
    assert node.sdo.upload(0x6200, 1) == b"\x03"  # CiA 401: 0x6200 is what the master wrote...
    assert (lamps.is_on(1), lamps.is_on(2)) == (True, True)
    assert node.sdo.upload(0x6000, 1) == b"\x01"  # ...the dead lamp shows on its input only


def test_a_lost_master_sets_the_outputs_to_their_error_values(bus, sim_clock):
    master, _ = bus
    node, module, lamps = _module(bus, sim_clock)
    node.sdo.download(0x1016, 1, _u32(0x7F0064))  # node 127, 100 ms
    node.sdo.download(0x6200, 1, b"\x01")
    master.send_message(0x77F, b"\x05")  # one heartbeat: monitoring starts
    sim_clock.advance(0.05)
    assert lamps.is_on(1)
    sim_clock.advance(0.1)
    assert not lamps.is_on(1)  # 0x6206 = 0xFF, 0x6207 = 0: off
    assert any(e["event"] == "communication error" for e in module.events)

