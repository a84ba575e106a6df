"""The master side of one CiA 402 drive: configuration from its EDS, status, commands.

An :class:`Axis402` works from the drive's own EDS (the master's object
dictionary): objects CiA 402 makes optional are used when the drive has them
and skipped when it does not (the EDS lacks them, or the drive aborts with
"object / sub-index does not exist"); a missing mandatory object is a
DeviceFault naming the axis, the node and the object.

- **Status** comes from TPDO1, synchronous (transmission type 1): the master
  sends a SYNC and every drive answers with a fresh statusword 0x6041,
  position 0x6064 and mode display 0x6061, as far as the drive can map them;
  what it cannot map is read by SDO.
- **Commands** go out in RPDO1 (controlword 0x6040 + target position 0x607A,
  event-driven: applied on reception); a target the drive cannot map is
  written by SDO before the controlword that commands it.
- **Units** are the drive's factor group (:mod:`.units`); **watching the
  master**: the master's heartbeat in the drive's consumer list 0x1016 and
  the abort connection option code 0x6007 (what the drive does when the
  master's heartbeat stops), where the drive has them.

Waits happen in the mount (:mod:`.mount`), on the driver's clock. Every
error names the axis and node, e.g. ``mount/tilt (node 12)``.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field

import canopen
from canopen.profiles.p402 import State402
from canopen.sdo import SdoAbortedError, SdoCommunicationError

from ..errors import CommandRefused, DeviceFault, DeviceTimeout, DeviceUnavailable
from . import pdo
from .bus import check_device_type
from .dictionary import EdsError, has, load_dictionary, pdo_mappable
from .units import AxisUnits, read_units, write_factors

SW_TARGET_REACHED = 1 << 10
SW_INTERNAL_LIMIT = 1 << 11
SW_SETPOINT_ACK = 1 << 12  # homing attained, in homing mode
SW_HOMING_ERROR = 1 << 13
CW_ENABLE = State402.CW_OPERATION_ENABLED  # 0x0F
CW_SHUTDOWN = 0x06
CW_NEW_SETPOINT = 1 << 4
CW_CHANGE_IMMEDIATELY = 1 << 5
CW_FAULT_RESET = 1 << 7
CW_HALT = 1 << 8
MODE_PROFILE_POSITION = 1
MODE_HOMING = 6
ABSENT = (0x06020000, 0x06090011)  # SDO aborts: object / sub-index does not exist
LOSS_REACTIONS = {"none": 0, "fault": 1, "disable_voltage": 2, "quick_stop": 3}  # 0x6007 (CiA 402)
CURRENT_POSITION_METHODS = (35, 37)

#: CiA 301/402 emergency error codes, for messages
ERROR_CODES = {
    0x2310: "continuous overcurrent", 0x3210: "DC link overvoltage", 0x4310: "drive temperature",
    0x5441: "enable input off", 0x7300: "sensor fault", 0x8130: "heartbeat or life guard error",
    0x8611: "following error", 0x8612: "reference limit", 0xFF00: "device specific",
}


@dataclass(frozen=True)
class AxisConfig:
    """One axis as the profile describes it. Angles in radians, speeds in rad/s, rad/s^2."""

    name: str
    node_id: int
    counts_per_rad: float  # encoder increments per radian of the axis; its sign is the direction
    lower: float
    upper: float
    velocity: float = 1.0
    acceleration: float = 2.0
    deceleration: float | None = None  # default: acceleration
    homing_method: int = 0  # 0x6098; 0: none (an absolute encoder: the drive's position is the axis')
    homing_speed: float = 0.2  # search for the switch (0x6099:1)
    homing_zero_speed: float | None = None  # search for the zero (0x6099:2); default homing_speed / 10
    home_offset: float = 0.0  # rad, 0x607C: the application's zero relative to the home position
    home: float = 0.0  # rad: the pose start_home() returns to
    position_window: float = 0.002  # rad: how close "there" is, on top of the drive's target-reached bit
    time_base: float = 1.0  # s: the drive's internal velocity time unit (drivers.canopen.units)
    factors: dict = field(default_factory=dict)  # factor group values to write (drivers.canopen.units)


@dataclass
class AxisStatus:
    statusword: int = 0
    position: int = 0  # drive position units
    mode: int = 0
    seq: int = 0  # how many status TPDOs arrived


def describe_error(code: int | None) -> str:
    if not code:
        return "no error code"
    name = ERROR_CODES.get(code) or ERROR_CODES.get(code & 0xFF00)
    return f"error code 0x{code:04X}" + (f" ({name})" if name else "")


class Axis402:
    """One mount axis on the bus. ``device`` is its name in errors."""

    def __init__(self, config: AxisConfig, eds: str, clock, *, sdo_timeout: float = 0.3,
                 status_timeout: float = 0.1, state_timeout: float = 1.0) -> None:
        self.config = config
        self.device = f"mount/{config.name} (node {config.node_id})"
        self.clock = clock
        self.eds = str(eds)
        self.sdo_timeout = sdo_timeout
        self.status_timeout = status_timeout
        self.state_timeout = state_timeout
        self.node: canopen.RemoteNode | None = None
        self.status = AxisStatus()
        self.units: AxisUnits | None = None
        self.last_heartbeat: float | None = None
        self.last_emcy: int | None = None  # the drive's emergency now (None once it sent "error reset")
        self.last_fault_emcy: int | None = None  # the last emergency it sent
        self.target: int = 0  # position units of the last set-point
        self.tpdo: pdo.PdoLayout | None = None
        self.rpdo: pdo.PdoLayout | None = None
        self.watches_master = False  # the drive consumes the master's heartbeat
        self.notes: list[str] = []  # what the drive lacks, for the device's description
        self._cw = 0
        self._cond = threading.Condition()
        self._network = None

    # -- units ---------------------------------------------------------
    def to_counts(self, rad: float) -> int:
        return int(round(rad * self.units.position))

    def to_rad(self, counts: int) -> float:
        return counts / self.units.position

    def check_limits(self, rad: float) -> None:
        c = self.config
        if not c.lower <= rad <= c.upper:
            raise CommandRefused(self.device, f"{c.name} {rad:.4f} rad is outside the soft limits "
                                              f"[{c.lower:.4f}, {c.upper:.4f}] rad")

    # -- bus -----------------------------------------------------------
    def attach(self, network: canopen.Network) -> None:
        if self.config.node_id in network:
            raise DeviceUnavailable(self.device, f"node id {self.config.node_id} is used twice on the bus")
        try:
            od = load_dictionary(self.eds, self.config.node_id)
        except EdsError as e:
            raise DeviceUnavailable(self.device, str(e)) from None
        self.node = canopen.RemoteNode(self.config.node_id, od)
        self.node.sdo.RESPONSE_TIMEOUT = self.sdo_timeout
        network.add_node(self.node)
        self._network = network
        self.node.nmt.add_heartbeat_callback(self._on_heartbeat)
        self.node.emcy.add_callback(self._on_emcy)

    def detach(self) -> None:
        network, self._network = self._network, None
        if network is not None and self.tpdo is not None:
            if self._on_tpdo in network.subscribers.get(self.tpdo.can_id, ()):
                network.unsubscribe(self.tpdo.can_id, self._on_tpdo)
        if self.node is not None and network is not None:
            try:
                network.pop(self.config.node_id, None)
            except Exception:  # the network may already be closed
                pass
        self.node = None

    def _on_heartbeat(self, state: int) -> None:
        self.last_heartbeat = self.clock.now()

    def _on_emcy(self, emcy) -> None:
        self.last_emcy = emcy.code or None  # code 0: the drive's "error reset"
        if emcy.code:
            self.last_fault_emcy = emcy.code

    def _on_tpdo(self, can_id, data, timestamp) -> None:
        values = self.tpdo.decode(data)
        if values is None:
            return
        with self._cond:
            if 0x6041 in values:
                self.status.statusword = values[0x6041]
            if 0x6064 in values:
                self.status.position = values[0x6064]
            if 0x6061 in values:
                self.status.mode = values[0x6061]
            self.status.seq += 1
            self._cond.notify_all()

    def wait_status(self, after_seq: int, deadline: float) -> bool:
        """Block (real time: a real bus is asynchronous) until a TPDO newer than ``after_seq`` arrived."""
        with self._cond:
            while self.status.seq <= after_seq:
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._cond.wait(left)
        return True

    def read_by_sdo(self) -> None:
        """Read what the status TPDO does not carry (all of it without one)."""
        carried = self.tpdo.objects() if self.tpdo is not None else ()
        if 0x6041 not in carried:
            self.status.statusword = self.sdo_read(0x6041, what="(statusword) ")
        if 0x6064 not in carried:
            self.status.position = self.sdo_read(0x6064, what="(position) ")

    def read_mode(self) -> int:
        if self.tpdo is None or 0x6061 not in self.tpdo.objects():
            self.status.mode = self.sdo_read(0x6061, what="(mode display) ")
        return self.status.mode

    # -- SDO with named errors -----------------------------------------
    def has(self, index: int, subindex: int | None = None) -> bool:
        return has(self.node.object_dictionary, index, subindex)

    def _missing(self, index: int, what: str) -> DeviceFault:
        return DeviceFault(self.device, f"its EDS ({self.eds}) has no 0x{index:04X} {what}, which the driver needs")

    def sdo_read(self, index: int, subindex: int | None = None, what: str = ""):
        if not self.has(index, subindex):
            raise self._missing(index, what.strip())
        try:
            obj = self.node.sdo[index] if subindex is None else self.node.sdo[index][subindex]
            return obj.raw
        except SdoCommunicationError:
            raise DeviceTimeout(self.device, f"no SDO answer reading 0x{index:04X} {what}"
                                             f"within {self.sdo_timeout:.1f} s") from None
        except SdoAbortedError as e:
            raise DeviceFault(self.device, f"SDO read of 0x{index:04X} {what}refused: {e}") from None

    def sdo_write(self, index: int, value, subindex: int | None = None, what: str = "",
                  optional: bool = False) -> bool:
        """Write an object; with ``optional``, False (nothing written) if the drive does not have it."""
        if not self.has(index, subindex):
            if optional:
                return False
            raise self._missing(index, what.strip())
        try:
            obj = self.node.sdo[index] if subindex is None else self.node.sdo[index][subindex]
            obj.raw = value
            return True
        except SdoCommunicationError:
            raise DeviceTimeout(self.device, f"no SDO answer writing 0x{index:04X} {what}"
                                             f"within {self.sdo_timeout:.1f} s") from None
        except SdoAbortedError as e:
            if optional and e.code in ABSENT:
                return False
            raise DeviceFault(self.device, f"SDO write of 0x{index:04X} {what}refused: {e}") from None

    def _raw(self, call, what: str):
        try:
            return call()
        except SdoCommunicationError:
            raise DeviceTimeout(self.device, f"no SDO answer {what} within {self.sdo_timeout:.1f} s") from None
        except SdoAbortedError as e:
            raise DeviceFault(self.device, f"{what} refused: {e}") from None

    def _optional_upload(self, index: int, subindex: int) -> bytes | None:
        """An object's data, or None if the drive does not have it (its EDS, or the drive, says so)."""
        if not self.has(index, subindex):
            return None
        try:
            return self.node.sdo.upload(index, subindex)
        except SdoAbortedError as e:
            if e.code in ABSENT:
                return None
            raise DeviceFault(self.device, f"SDO read of 0x{index:04X}:{subindex} refused: {e}") from None
        except SdoCommunicationError:
            raise DeviceTimeout(self.device, f"no SDO answer reading 0x{index:04X}:{subindex} within "
                                             f"{self.sdo_timeout:.1f} s") from None

    def _present(self, index: int) -> bool:
        """The drive has the object: its EDS says so and the drive does not deny it."""
        if not self.has(index):
            return False
        variable_only = isinstance(self.node.object_dictionary[index], canopen.objectdictionary.ODVariable)
        return self._optional_upload(index, 0 if variable_only else 1) is not None

    # -- configuration (NMT PRE-OPERATIONAL) ---------------------------
    def configure(self, heartbeat_period: float, master_node_id: int, master_timeout: float,
                  loss_reaction: str) -> None:
        """Check the drive, then heartbeats, loss-of-master reaction, units, limits, profile, homing and PDOs."""
        c = self.config
        self.notes = []
        check_device_type(self.node, self.device, 402, "CiA 402 drive", self.sdo_timeout)
        if self.has(0x6502):
            modes = self.sdo_read(0x6502, what="(supported drive modes) ")
            if not modes & 0x01:
                raise DeviceFault(self.device, f"drive does not support profile position mode (0x6502 = 0x{modes:08X})")
            if c.homing_method and not modes & 0x20:
                raise DeviceFault(self.device, f"drive does not support homing mode (0x6502 = 0x{modes:08X}); "
                                               "set homing_method: 0 if its encoder is absolute")
        self.node.nmt.state = "PRE-OPERATIONAL"
        self.sdo_write(0x1017, int(round(heartbeat_period * 1000)), what="(producer heartbeat time) ")
        self._watch_master(master_node_id, master_timeout, loss_reaction)
        self._configure_units()
        self._configure_profile()
        self._configure_homing()
        self._configure_pdos()

    def _watch_master(self, master: int, timeout: float, reaction: str) -> None:
        self.watches_master = False
        entries = [s for s in self.node.object_dictionary[0x1016] if s > 0] if self.has(0x1016) else []
        found = {s: self._optional_upload(0x1016, s) for s in entries}
        values = {s: int.from_bytes(v[:4], "little") for s, v in found.items() if v is not None}
        if values:
            mine = [s for s, v in values.items() if (v >> 16) & 0xFF == master]
            free = [s for s, v in values.items() if not (v >> 16) & 0xFF or not v & 0xFFFF]
            slot = (mine or free or [None])[0]
            if slot is None:
                raise DeviceFault(self.device, "no free entry in its heartbeat consumer list 0x1016 for the master "
                                               f"(node {master})")
            self.sdo_write(0x1016, master << 16 | int(round(timeout * 1000)), slot, "(consumer heartbeat time) ")
            self._consumer_slot = slot
            self.watches_master = True
        else:
            self.notes.append("no heartbeat consumer 0x1016: the drive cannot notice a dead master")
        if not self.sdo_write(0x6007, LOSS_REACTIONS[reaction], what="(abort connection option code) ", optional=True):
            self.notes.append("no abort connection option code 0x6007: the drive's own reaction to a lost master "
                              "applies")

    def forget_master(self) -> None:
        """Before the master stops its heartbeat on purpose: take it off the drive's consumer list."""
        if self.watches_master:
            self.sdo_write(0x1016, 0, self._consumer_slot, "(consumer heartbeat time) ")
            self.watches_master = False

    def _configure_units(self) -> None:
        c = self.config
        sdo = self.node.sdo
        try:
            write_factors(lambda i, s, d: self._raw(lambda: sdo.download(i, s, d), f"writing 0x{i:04X}:{s}"),
                          self._present, c.factors)
            self.units = read_units(lambda i, s: self._raw(lambda: sdo.upload(i, s), f"reading 0x{i:04X}:{s}"),
                                    self._present, c.counts_per_rad, c.time_base)
        except ValueError as e:
            raise DeviceFault(self.device, str(e)) from None

    def _drive_units(self, value: float, per_unit: float, what: str) -> int:
        """``value`` (SI) in drive units; DeviceFault if it rounds to nothing (units too coarse)."""
        units = int(round(value * per_unit))
        if units <= 0:
            raise DeviceFault(self.device, f"{what} {value:g} is {value * per_unit:.3g} drive units, which rounds to "
                                           f"{units} ({self.units.describe()}): give the drive finer units "
                                           "(factors: in the profile)")
        return units

    def _configure_profile(self) -> None:
        c, u = self.config, self.units
        lo, hi = sorted((self.to_counts(c.lower), self.to_counts(c.upper)))
        if self.sdo_write(0x607D, lo, 1, "(software position limit) ", optional=True):
            self.sdo_write(0x607D, hi, 2, "(software position limit) ")
        else:
            self.notes.append("no software position limits 0x607D: the driver's own limit check only")
        self.sdo_write(0x6081, self._drive_units(c.velocity, u.velocity, "velocity (rad/s)"),
                       what="(profile velocity) ")
        self.sdo_write(0x6083, self._drive_units(c.acceleration, u.acceleration, "acceleration (rad/s^2)"),
                       what="(profile acceleration) ")
        deceleration = c.deceleration if c.deceleration is not None else c.acceleration
        self.sdo_write(0x6084, self._drive_units(deceleration, u.acceleration, "deceleration (rad/s^2)"),
                       what="(profile deceleration) ", optional=True)

    def _configure_homing(self) -> None:
        c, u = self.config, self.units
        if not c.homing_method:
            return
        if not self.sdo_write(0x6098, c.homing_method, what="(homing method) ", optional=True):
            raise DeviceFault(self.device, f"has no homing method object 0x6098 (its EDS {self.eds}): "
                                           "set homing_method: 0 if its encoder is absolute")
        zero_speed = c.homing_zero_speed if c.homing_zero_speed is not None else c.homing_speed / 10
        if c.homing_method not in CURRENT_POSITION_METHODS:
            self.sdo_write(0x6099, self._drive_units(c.homing_speed, u.velocity, "homing speed (rad/s)"), 1,
                           "(homing speed) ")
            self.sdo_write(0x6099, self._drive_units(zero_speed, u.velocity, "homing zero speed (rad/s)"), 2,
                           "(homing speed) ")
            self.sdo_write(0x609A, self._drive_units(c.acceleration, u.acceleration, "acceleration (rad/s^2)"),
                           what="(homing acceleration) ", optional=True)
        offset = int(round(c.home_offset * u.position))
        if not self.sdo_write(0x607C, offset, what="(home offset) ", optional=True) and offset:
            raise DeviceFault(self.device, "has no home offset 0x607C for home_offset: "
                                           f"{c.home_offset} rad")

    def _configure_pdos(self) -> None:
        """TPDO1 with the status, RPDO1 with the commands; what the drive refuses goes by SDO instead."""
        node, od, nid = self.node, self.node.object_dictionary, self.config.node_id
        self.tpdo = self.rpdo = None
        try:
            for comm in [i for i in range(0x1800, 0x1804) if i in od] + [i for i in range(0x1400, 0x1404) if i in od]:
                pdo.disable(node.sdo, comm)
            if 0x1800 in od and 0x1A00 in od:
                self.tpdo = self._map(0x1800, 0x180 + nid, 1, [(0x6041, 0), (0x6064, 0), (0x6061, 0)])
            if 0x1400 in od and 0x1600 in od:
                self.rpdo = self._map(0x1400, 0x200 + nid, 255, [(0x6040, 0), (0x607A, 0)])
        except SdoCommunicationError:
            raise DeviceTimeout(self.device, f"no SDO answer while mapping PDOs within "
                                             f"{self.sdo_timeout:.1f} s") from None
        except SdoAbortedError as e:
            raise DeviceFault(self.device, f"drive refused the PDO configuration: {e}") from None
        if self.tpdo is not None:
            self._network.subscribe(self.tpdo.can_id, self._on_tpdo)
        by_sdo = [f"0x{i:04X}" for i in (0x6041, 0x6064, 0x6061) if self.tpdo is None or i not in self.tpdo.objects()]
        by_sdo += [f"0x{i:04X}" for i in (0x6040, 0x607A) if self.rpdo is None or i not in self.rpdo.objects()]
        if by_sdo:
            self.notes.append(f"not in PDOs (read/written by SDO): {', '.join(by_sdo)}")

    def _map(self, comm: int, can_id: int, transmission_type: int, wanted: list) -> pdo.PdoLayout | None:
        od = self.node.object_dictionary
        objects = [(i, s) for i, s in wanted if pdo_mappable(od, i, s)]
        while objects:
            layout = pdo.layout(od, can_id, objects)
            try:
                pdo.configure(self.node.sdo, comm, can_id, transmission_type, layout)
                return layout
            except pdo.EntryRefused as refused:  # the drive knows better than its EDS: without it
                objects = [(i, s) for i, s in objects if (i, s) != (refused.index, refused.subindex)]
        return None

    # -- commands ------------------------------------------------------
    def _send_rpdo(self) -> None:
        values = {0x6040: self._cw, 0x607A: self.target}
        self._network.send_message(self.rpdo.can_id, self.rpdo.encode(values))

    def write_controlword(self, cw: int) -> None:
        self._cw = cw
        if self.rpdo is not None and 0x6040 in self.rpdo.objects():
            self._send_rpdo()
        else:
            self.sdo_write(0x6040, cw, what="(controlword) ")

    def write_setpoint(self, counts: int, cw: int) -> None:
        self.target = counts
        if self.rpdo is None or 0x607A not in self.rpdo.objects():
            self.sdo_write(0x607A, counts, what="(target position) ")
        self.write_controlword(cw)

    def set_mode(self, mode: int) -> None:
        self.sdo_write(0x6060, mode, what="(mode of operation) ")

    # -- state ---------------------------------------------------------
    @property
    def state(self) -> str:
        sw = self.status.statusword
        for name, (mask, bits) in State402.SW_MASK.items():
            if sw & mask == bits:
                return name
        return "UNKNOWN"

    def faulted(self) -> bool:
        return self.state in ("FAULT", "FAULT REACTION ACTIVE")

    def standing(self) -> bool:
        """Bit 10: target reached, or (halted, homing) the axis stands."""
        return bool(self.status.statusword & SW_TARGET_REACHED)

    def fault_message(self) -> str:
        """What the drive says about its fault: 0x603F by SDO if it has one, else the last EMCY code."""
        code = self.last_emcy or self.last_fault_emcy
        if self.has(0x603F):
            try:
                code = self.node.sdo[0x603F].raw or code
            except (SdoCommunicationError, SdoAbortedError):
                pass
        return describe_error(code)

    def next_command(self, target_state: str = "OPERATION ENABLED") -> tuple[str, int]:
        """The next state on the way to ``target_state`` and the controlword that gets there."""
        state = self.state
        if (state, target_state) in State402.TRANSITIONTABLE:
            nxt = target_state
        else:
            nxt = State402.next_state_indirect(state) or "SWITCH ON DISABLED"
        if (state, nxt) not in State402.TRANSITIONTABLE:
            raise DeviceFault(self.device, f"cannot go from {state} towards {target_state}")
        return nxt, State402.TRANSITIONTABLE[(state, nxt)]

    def position_rad(self) -> float:
        return self.to_rad(self.status.position)

    def at_target(self) -> bool:
        """Target reached bit set and the measured position within the window of the set-point."""
        window = abs(self.config.position_window * self.units.position)
        return self.standing() and abs(self.status.position - self.target) <= window


