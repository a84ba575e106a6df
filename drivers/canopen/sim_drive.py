"""A simulated CiA 402 servo drive: one mount axis in profile position and homing mode.

It answers the statusword bits a real drive sets, from the same EDS the
driver reads:

- the state machine of CiA 402 (controlword commands shutdown, switch on,
  enable operation, disable voltage, quick stop, fault reset on a rising
  edge of bit 7);
- profile position: a rising edge of bit 4 (new set-point) takes the target
  (0x607A, clamped to the software limits 0x607D with bit 11 "internal limit
  active"), acknowledges it with bit 12 until bit 4 falls, and moves the axis
  with the profile velocity/acceleration (0x6081/0x6083); bit 10 (target
  reached) is set once the axis stands within ``window`` counts of it;
- homing (mode 6): bit 4 starts it, bit 12 + bit 10 say it is attained. The
  simulated axis has its home switch at 0 rad, so every homing method drives
  there at the search speed 0x6099:1;
- faults: :meth:`inject_fault` (or an active ``fault`` of ``faults``, the
  world's schedule for the mount: :class:`~.mount.WorldFaults`) puts the drive
  in FAULT, stops the axis, sets 0x603F and sends an EMCY; a fault reset
  clears it unless the cause stays (the world refuses to clear it, or
  :meth:`inject_lasting_fault`). An active ``timeout`` mutes the node.
  :meth:`stall` makes the axis stop short of every target.

Positions are in counts: ``counts = radians * counts_per_rad``.
"""

from __future__ import annotations

from canopen.profiles.p402 import State402

from . import DRIVE_EDS
from .mechanics import AxisMechanics
from .sim_node import NoFaults, SimulatedNode

# statusword bits
SW_VOLTAGE_ENABLED = 1 << 4
SW_REMOTE = 1 << 9
SW_TARGET_REACHED = 1 << 10
SW_INTERNAL_LIMIT = 1 << 11
SW_SETPOINT_ACK = 1 << 12  # homing attained in homing mode
SW_HOMING_ERROR = 1 << 13

CW_NEW_SETPOINT = 1 << 4
CW_FAULT_RESET = 1 << 7
CW_HALT = 1 << 8

MODE_PROFILE_POSITION = 1
MODE_HOMING = 6

FOLLOWING_ERROR = 0x8611

_STATE_BITS = {name: bits for name, (_, bits) in State402.SW_MASK.items()}
_POWERED = ("READY TO SWITCH ON", "SWITCHED ON", "OPERATION ENABLED", "QUICK STOP ACTIVE")


class SimulatedDrive402(SimulatedNode):
    """One axis of the mount as a CiA 402 node bound to ``mechanics`` (see :mod:`.mechanics`)."""

    def __init__(self, node_id: int, axis: str, mechanics: AxisMechanics, clock,
                 counts_per_rad: float, eds=DRIVE_EDS,
                 faults=None, window: int = 2) -> None:
        super().__init__(node_id, eds, clock)
        self.axis = axis
        self.mechanics = mechanics
        self.counts_per_rad = float(counts_per_rad)
        self.faults = faults or NoFaults()
        self.window = window
        self.state = "SWITCH ON DISABLED"
        self.mode = 0
        self.error_code = 0
        self.target = 0  # counts
        self.setpoint_ack = False
        self.limit_active = False
        self.homing = None  # None, "running", "attained"
        self.stalled = False
        self._fault_from_world = False
        self._lasting = False
        self._last_cw = 0
        self.add_read_callback(self._on_read)

    # -- fault injection -----------------------------------------------
    def inject_fault(self, code: int = FOLLOWING_ERROR) -> None:
        """Enter FAULT now (as a real drive does on a following error or overcurrent)."""
        with self.lock:
            self._enter_fault(code)

    def inject_lasting_fault(self, code: int = FOLLOWING_ERROR) -> None:
        """Enter FAULT with a cause that stays: resets fail until :meth:`clear_injected_fault`."""
        with self.lock:
            self._lasting = True
            self._enter_fault(code)

    def clear_injected_fault(self) -> None:
        """Remove the cause of a lasting fault (a reset is still needed to leave FAULT)."""
        self._lasting = False

    def _fault_cleared(self) -> bool:
        """Can a reset clear the fault now: no lasting cause, and the world lets its fault go."""
        if self._lasting:
            return False
        if self._fault_from_world and not self.faults.clear("fault"):
            return False
        self._fault_from_world = False
        return True

    def stall(self, stalled: bool = True) -> None:
        """The axis gets blocked: it stops where it is and never reaches a target."""
        with self.lock:
            self.stalled = stalled
            if stalled:
                self.mechanics.stop(self.axis)

    def _enter_fault(self, code: int) -> None:
        if self.state == "FAULT":
            return
        self.mechanics.stop(self.axis)
        self.state = "FAULT"
        self.error_code = code
        self.setpoint_ack = False
        if self.network is not None and not self.muted:
            self.emcy.send(code, register=0x01)

    # -- time ----------------------------------------------------------
    def on_tick(self, now: float) -> None:
        self.muted = self.faults.active("timeout")
        if self.faults.active("fault"):
            self._fault_from_world = True
            with self.lock:
                self._enter_fault(FOLLOWING_ERROR)
        if self.stalled:
            self.mechanics.stop(self.axis)

    # -- objects -------------------------------------------------------
    def position_counts(self) -> int:
        return int(round(self.mechanics.position(self.axis) * self.counts_per_rad))

    def statusword(self) -> int:
        sw = _STATE_BITS[self.state] | SW_REMOTE
        if self.state in _POWERED:
            sw |= SW_VOLTAGE_ENABLED
        standing = self.mechanics.at_target(self.axis)
        if self.mode == MODE_HOMING:
            if self.homing == "attained" or (self.homing == "running" and standing and not self.stalled
                                             and abs(self.position_counts()) <= self.window):
                self.homing = "attained"
                sw |= SW_SETPOINT_ACK | SW_TARGET_REACHED
        else:
            if self.setpoint_ack:
                sw |= SW_SETPOINT_ACK
            if standing and abs(self.position_counts() - self.target) <= self.window:
                sw |= SW_TARGET_REACHED
            if self.limit_active:
                sw |= SW_INTERNAL_LIMIT
        return sw

    def fill_tpdo(self) -> dict[int, int]:
        return {0x6041: self.statusword(), 0x6064: self.position_counts(), 0x6061: self.mode,
                0x606C: int(round(self.mechanics.velocity(self.axis) * self.counts_per_rad)),
                0x603F: self.error_code}

    def _on_read(self, index, subindex, od):
        if index in (0x6041, 0x6064, 0x6061, 0x606C, 0x603F):
            with self.lock:
                return self.fill_tpdo()[index]
        return None

    def on_object_written(self, index: int, subindex: int, value) -> None:
        if index == 0x6060:
            self.mode = int(value)
            self.homing = None
        elif index == 0x6040:
            self._controlword(int(value))

    # -- the CiA 402 state machine -------------------------------------
    def _controlword(self, cw: int) -> None:
        rising = cw & ~self._last_cw
        falling = self._last_cw & ~cw
        self._last_cw = cw
        if self.state == "FAULT":
            if rising & CW_FAULT_RESET and self._fault_cleared():
                self.state = "SWITCH ON DISABLED"
                self.error_code = 0
                self.emcy.reset()
            return
        low = cw & 0x0F
        old = self.state
        if not cw & 0x02:  # disable voltage
            self.state = "SWITCH ON DISABLED"
        elif cw & 0x06 == 0x02:  # quick stop
            self.state = "QUICK STOP ACTIVE" if old == "OPERATION ENABLED" else "SWITCH ON DISABLED"
        elif low & 0x07 == 0x06:  # shutdown
            if old in ("SWITCH ON DISABLED", "SWITCHED ON", "OPERATION ENABLED"):
                self.state = "READY TO SWITCH ON"
        elif low == 0x07:  # switch on
            if old in ("READY TO SWITCH ON", "OPERATION ENABLED"):
                self.state = "SWITCHED ON"
        elif low == 0x0F:  # enable operation (from READY TO SWITCH ON: transitions 3 + 4)
            if old in ("READY TO SWITCH ON", "SWITCHED ON", "QUICK STOP ACTIVE"):
                self.state = "OPERATION ENABLED"
        if old == "OPERATION ENABLED" and self.state != old:
            self.mechanics.stop(self.axis)
        if self.state != "OPERATION ENABLED":
            self.setpoint_ack = False
            return
        if cw & CW_HALT:
            self.mechanics.stop(self.axis)
        if rising & CW_NEW_SETPOINT:
            if self.mode == MODE_PROFILE_POSITION:
                self._accept_setpoint()
            elif self.mode == MODE_HOMING:
                self._start_homing()
        if falling & CW_NEW_SETPOINT:
            self.setpoint_ack = False

    def _accept_setpoint(self) -> None:
        target = int(self.sdo[0x607A].raw)
        low, high = self.sdo[0x607D][1].raw, self.sdo[0x607D][2].raw
        self.limit_active = not low <= target <= high
        self.target = min(max(target, low), high)
        self.setpoint_ack = True
        if not self.stalled:
            cpr = self.counts_per_rad
            self.mechanics.command(self.axis, self.target / cpr, self.sdo[0x6081].raw / cpr,
                                   self.sdo[0x6083].raw / cpr)

    def _start_homing(self) -> None:
        self.homing = "running"
        self.target = 0
        if not self.stalled:
            cpr = self.counts_per_rad
            self.mechanics.command(self.axis, 0.0, self.sdo[0x6099][1].raw / cpr, self.sdo[0x609A].raw / cpr)
