"""The master side of one CiA 402 drive: configuration, state machine, set-points, status.

An :class:`Axis402` wraps a ``canopen.BaseNode402`` and uses its PDO
pointers (``controlword`` setter, ``tpdo_values``), its state tables
(``State402``) and its SDO client, but not its blocking helpers (``state =``,
``homing()``): those wait on the wall clock in busy loops, and here every
wait runs on the driver's clock, so that under a SimClock simulated time
moves while the driver waits.

Status comes from TPDO1 (statusword 0x6041, position 0x6064, mode display
0x6061), configured as *synchronous* (transmission type 1): the master sends
a SYNC and every drive answers with a fresh status. Reading status as a
request/answer keeps polls deterministic on the simulated bus and needs no
timer on the drive. Commands go out in RPDO1 (controlword 0x6040 + target
position 0x607A), event-driven (type 255): applied on reception.

Every error names the axis and node, e.g. ``mount/tilt (node 12)``.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass

import canopen
from canopen.profiles.p402 import State402
from canopen.sdo import SdoAbortedError, SdoCommunicationError

from ..errors import CommandRefused, DeviceFault, DeviceTimeout, DeviceUnavailable
from .bus import check_device_type

SW_TARGET_REACHED = 1 << 10
SW_INTERNAL_LIMIT = 1 << 11
SW_SETPOINT_ACK = 1 << 12  # homing attained, in homing mode
SW_HOMING_ERROR = 1 << 13
CW_ENABLE = State402.CW_OPERATION_ENABLED  # 0x0F
CW_NEW_SETPOINT = 1 << 4
CW_CHANGE_IMMEDIATELY = 1 << 5
CW_FAULT_RESET = 1 << 7
CW_HALT = 1 << 8
MODE_PROFILE_POSITION = 1
MODE_HOMING = 6

#: CiA 301/402 emergency error codes, for messages
ERROR_CODES = {
    0x2310: "continuous overcurrent", 0x3210: "DC link overvoltage", 0x4310: "drive temperature",
    0x5441: "enable input off", 0x7300: "sensor fault", 0x8611: "following error",
    0x8612: "reference limit", 0xFF00: "device specific",
}


@dataclass(frozen=True)
class AxisConfig:
    """One axis as the profile describes it. Angles in radians, speeds in rad/s, rad/s^2."""

    name: str
    node_id: int
    counts_per_rad: float
    lower: float
    upper: float
    velocity: float = 1.0
    acceleration: float = 2.0
    homing_method: int = 35
    homing_speed: float = 0.2
    position_window: float = 0.002  # rad: how close "there" is, on top of the drive's target-reached bit


@dataclass
class AxisStatus:
    statusword: int = 0
    position: int = 0  # counts
    mode: int = 0
    seq: int = 0  # how many TPDOs arrived


def describe_error(code: int) -> str:
    name = ERROR_CODES.get(code) or ERROR_CODES.get(code & 0xFF00)
    return f"error code 0x{code:04X}" + (f" ({name})" if name else "")


class Axis402:
    """One mount axis on the bus. ``device`` is its name in errors."""

    def __init__(self, config: AxisConfig, eds: str, clock, *, sdo_timeout: float = 0.3,
                 status_timeout: float = 0.1, state_timeout: float = 1.0, poll_period: float = 0.01) -> None:
        self.config = config
        self.device = f"mount/{config.name} (node {config.node_id})"
        self.clock = clock
        self.eds = str(eds)
        self.sdo_timeout = sdo_timeout
        self.status_timeout = status_timeout
        self.state_timeout = state_timeout
        self.poll_period = poll_period
        self.node: canopen.BaseNode402 | None = None
        self.status = AxisStatus()
        self.last_heartbeat: float | None = None
        self.last_emcy: int | None = None
        self.target: int = 0  # counts of the last set-point
        self._cw = 0
        self._cond = threading.Condition()

    # -- units ---------------------------------------------------------
    def to_counts(self, rad: float) -> int:
        return int(round(rad * self.config.counts_per_rad))

    def to_rad(self, counts: int) -> float:
        return counts / self.config.counts_per_rad

    def check_limits(self, rad: float) -> None:
        c = self.config
        if not c.lower <= rad <= c.upper:
            raise CommandRefused(self.device, f"{c.name} {rad:.4f} rad is outside the soft limits "
                                              f"[{c.lower:.4f}, {c.upper:.4f}] rad")

    # -- bus -----------------------------------------------------------
    def attach(self, network: canopen.Network) -> None:
        if self.config.node_id in network:
            raise DeviceUnavailable(self.device, f"node id {self.config.node_id} is used twice on the bus")
        self.node = canopen.BaseNode402(self.config.node_id, self.eds)
        self.node.sdo.RESPONSE_TIMEOUT = self.sdo_timeout
        network.add_node(self.node)
        self.node.nmt.add_heartbeat_callback(self._on_heartbeat)
        self.node.emcy.add_callback(self._on_emcy)

    def detach(self) -> None:
        if self.node is not None and self.node.network is not None:
            try:
                self.node.network.pop(self.config.node_id, None)
            except Exception:  # the network may already be closed
                pass
        self.node = None

    def _on_heartbeat(self, state: int) -> None:
        self.last_heartbeat = self.clock.now()

    def _on_emcy(self, emcy) -> None:
        self.last_emcy = emcy.code

    def _on_tpdo(self, pdo_map) -> None:
        with self._cond:
            for var in pdo_map:
                if var.index == 0x6041:
                    self.status.statusword = var.raw
                elif var.index == 0x6064:
                    self.status.position = var.raw
                elif var.index == 0x6061:
                    self.status.mode = var.raw
            self.status.seq += 1
            self._cond.notify_all()

    def wait_status(self, after_seq: int, deadline: float) -> bool:
        """Block (real time: the bus is asynchronous) until a TPDO newer than ``after_seq`` arrived."""
        with self._cond:
            while self.status.seq <= after_seq:
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._cond.wait(left)
        return True

    # -- SDO with named errors -----------------------------------------
    def sdo_read(self, index: int, subindex: int | None = None, what: str = ""):
        try:
            obj = self.node.sdo[index] if subindex is None else self.node.sdo[index][subindex]
            return obj.raw
        except SdoCommunicationError:
            raise DeviceTimeout(self.device, f"no SDO answer reading 0x{index:04X} {what}"
                                             f"within {self.sdo_timeout:.1f} s") from None
        except SdoAbortedError as e:
            raise DeviceFault(self.device, f"SDO read of 0x{index:04X} {what}refused: {e}") from None

    def sdo_write(self, index: int, value, subindex: int | None = None, what: str = "") -> None:
        try:
            obj = self.node.sdo[index] if subindex is None else self.node.sdo[index][subindex]
            obj.raw = value
        except SdoCommunicationError:
            raise DeviceTimeout(self.device, f"no SDO answer writing 0x{index:04X} {what}"
                                             f"within {self.sdo_timeout:.1f} s") from None
        except SdoAbortedError as e:
            raise DeviceFault(self.device, f"SDO write of 0x{index:04X} {what}refused: {e}") from None

    # -- configuration (NMT PRE-OPERATIONAL) ---------------------------
    def configure(self, heartbeat_period: float) -> None:
        """Check the drive is there and is a CiA 402 drive, then set PDOs, heartbeat, profile and limits.

        Raises DeviceUnavailable when nothing answers, DeviceFault for a wrong device or a refused object.
        """
        check_device_type(self.node, self.device, 402, "CiA 402 drive", self.sdo_timeout)
        modes = self.sdo_read(0x6502, what="(supported drive modes) ")
        if not modes & 0x01:
            raise DeviceFault(self.device, f"drive does not support profile position mode (0x6502 = 0x{modes:08X})")
        self.node.nmt.state = "PRE-OPERATIONAL"
        self.sdo_write(0x1017, int(round(heartbeat_period * 1000)), what="(heartbeat time) ")
        self._configure_pdos()
        c = self.config
        cpr = abs(c.counts_per_rad)
        lo, hi = sorted((self.to_counts(c.lower), self.to_counts(c.upper)))
        self.sdo_write(0x607D, lo, 1, "(software limit) ")
        self.sdo_write(0x607D, hi, 2, "(software limit) ")
        self.sdo_write(0x6081, int(round(c.velocity * cpr)), what="(profile velocity) ")
        self.sdo_write(0x6083, int(round(c.acceleration * cpr)), what="(profile acceleration) ")
        self.sdo_write(0x6084, int(round(c.acceleration * cpr)), what="(profile deceleration) ")
        self.sdo_write(0x6098, c.homing_method, what="(homing method) ")
        self.sdo_write(0x6099, int(round(c.homing_speed * cpr)), 1, "(homing speed) ")
        self.sdo_write(0x6099, max(1, int(round(c.homing_speed * cpr / 10))), 2, "(homing speed) ")
        self.sdo_write(0x609A, int(round(c.acceleration * cpr)), what="(homing acceleration) ")

    def _configure_pdos(self) -> None:
        node = self.node
        try:
            node.tpdo.read(from_od=True)
            node.rpdo.read(from_od=True)
            for maps in (node.tpdo.map, node.rpdo.map):
                for number, pdo_map in maps.items():
                    pdo_map.clear()
                    pdo_map.enabled = False
            tx, rx = node.tpdo[1], node.rpdo[1]
            tx.add_variable(0x6041)
            tx.add_variable(0x6064)
            tx.add_variable(0x6061)
            tx.trans_type = 1
            tx.enabled = True
            rx.add_variable(0x6040)
            rx.add_variable(0x607A)
            rx.trans_type = 255
            rx.enabled = True
            node.tpdo.save()
            node.rpdo.save()
        except SdoCommunicationError:
            raise DeviceTimeout(self.device, f"no SDO answer while mapping PDOs within {self.sdo_timeout:.1f} s") from None
        except SdoAbortedError as e:
            raise DeviceFault(self.device, f"drive refused the PDO mapping: {e}") from None
        # what BaseNode402.setup_pdos() records, without subscribing the maps a second time
        # (save() subscribed them); the controlword setter then goes through RPDO1
        for var in rx:
            node.rpdo_pointers[var.index] = var
        for var in tx:
            node.tpdo_pointers[var.index] = var
            node.tpdo_values[var.index] = 0
        tx.add_callback(node.on_TPDOs_update_callback)
        tx.add_callback(self._on_tpdo)

    # -- commands ------------------------------------------------------
    def write_controlword(self, cw: int) -> None:
        self._cw = cw
        self.node.controlword = cw

    def write_setpoint(self, counts: int, cw: int) -> None:
        self.target = counts
        self.node.rpdo_pointers[0x607A].raw = counts
        self.write_controlword(cw)

    @property
    def state(self) -> str:
        sw = self.status.statusword
        for name, (mask, bits) in State402.SW_MASK.items():
            if sw & mask == bits:
                return name
        return "UNKNOWN"

    def faulted(self) -> bool:
        return self.state in ("FAULT", "FAULT REACTION ACTIVE")

    def fault_message(self) -> str:
        """What the drive says about its fault: 0x603F by SDO, else the last EMCY code."""
        try:
            code = self.node.sdo[0x603F].raw
        except (SdoCommunicationError, SdoAbortedError):
            code = self.last_emcy
        return describe_error(code) if code else "no error code"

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
        window = abs(self.config.position_window * self.config.counts_per_rad)
        return bool(self.status.statusword & SW_TARGET_REACHED) and abs(self.status.position - self.target) <= window
