"""A CiA 402 servo drive, as strict as the profile: one axis in profile position and homing mode.

Built from a real EDS (:class:`~.node.StrictNode`: CiA 301 rules, absent
objects absent) and bound to an axis of some mechanics (the simulated
world's mount, or :class:`~.mechanics.MountMechanics`). CiA 402
(IEC 61800-7-201) as the drive implements it here:

- **Controlword commands** decoded with the profile's masks on bits 7, 3, 2,
  1, 0: shutdown ``0xxx x110``, switch on ``0xxx 0111``, switch on + enable
  operation ``0xxx 1111``, disable voltage ``0xxx xx0x``, quick stop
  ``0xxx x01x``, disable operation = switch on, fault reset on the rising edge
  of bit 7. The controlword is a level: the state machine acts on what it
  holds whenever it is free, one transition at a time; a command that is not
  a transition of the present state does nothing.
- **Transition timing**: a transition takes ``transition_time`` (switch on,
  3, and enable operation, 4: ``power_time``, the power stage and brake);
  meanwhile the statusword shows the old state. A master that does not wait
  for the statusword sees its next command ignored.
- **Power stage**: shutdown (8) or disable voltage (9) from OPERATION
  ENABLED cuts it at once (shutdown option code 0x605B = 0, the default):
  done while the axis moves, the motor coasts; the model stops it and records
  a violation. 0x605B = 1 ramps down first.
- **Halt** (bit 8): the axis decelerates and holds; bit 10 (target reached)
  is set once it stands; releasing halt resumes the set-point.
- **Quick stop** (11): decelerate, then SWITCH ON DISABLED (quick stop option
  code 0x605A 0..4, default 2) or stay in QUICK STOP ACTIVE (5..8, where
  enable operation, 16, resumes).
- **Profile position**: a rising edge of bit 4 takes 0x607A (bit 6: relative
  to the last target) at once when bit 5 (change set immediately) is set or
  the axis stands, otherwise after the running move (one buffered set-point);
  bit 12 acknowledges it until bit 4 falls. The target is limited to the
  software limits 0x607D (bit 11, internal limit active). Bit 10: standing
  within the position window (0x6067 if the EDS has it) of the target.
- **Homing** (mode 6): a rising edge of bit 4 starts the method in 0x6098 at
  the speeds 0x6099:1 / :2 and acceleration 0x609A (:mod:`.homing` says where
  each method homes); bit 4 falling or halt interrupts it. Status bits 13, 12,
  10: 000 in progress, 001 interrupted or not started, 011 attained, 1x0 /
  1x1 error while moving / standing. At the home position the position reads
  ``-home offset`` (0x607C: the zero is the home position plus the offset).
  Method 35 (37) homes where the axis stands, without moving.
- **Units**: positions are encoder increments scaled by the position factor
  (0x6093, or 0x608F x 0x6091 / 0x6092), velocities by 0x6094 / 0x6096,
  accelerations by 0x6097 (internal = user x numerator / divisor); the drive's
  internal velocity unit is increments per ``time_base`` seconds.
- **Loss of the master**: a heartbeat the drive consumes (0x1016) missing, or
  NMT STOPPED, triggers the abort connection option code 0x6007 (1: fault
  0x8130, 2: disable voltage, 3: quick stop; 0: none) and the CiA 301 error
  behaviour (0x1029:1, default: to PRE-OPERATIONAL).
- **Faults**: :meth:`inject_fault` (or the world's ``mount/fault``) enters
  FAULT REACTION ACTIVE (the axis stops) and then FAULT, with the code in
  0x603F (if the EDS has it) and an EMCY; a fault reset clears it unless the
  cause stays. An encoder is incremental (position 0 where the axis is at
  power-up) unless ``absolute_encoder``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from canopen.sdo import SdoAbortedError

from .. import DRIVE_EDS
from .homing import AxisSwitches, HomingImpossible, plan
from .node import ABORT_INVALID_VALUE, OPERATIONAL, PRE_OPERATIONAL, STOPPED, StrictNode

NOT_READY, DISABLED = "NOT READY TO SWITCH ON", "SWITCH ON DISABLED"
READY, SWITCHED_ON = "READY TO SWITCH ON", "SWITCHED ON"
ENABLED, QUICK_STOP, REACTION, FAULT = "OPERATION ENABLED", "QUICK STOP ACTIVE", "FAULT REACTION ACTIVE", "FAULT"
STATE_BITS = {NOT_READY: 0x0000, DISABLED: 0x0040, READY: 0x0021, SWITCHED_ON: 0x0023, ENABLED: 0x0027,
              QUICK_STOP: 0x0007, REACTION: 0x000F, FAULT: 0x0008}
POWERED = (READY, SWITCHED_ON, ENABLED, QUICK_STOP, REACTION)

SW_VOLTAGE_ENABLED, SW_QUICK_STOP, SW_REMOTE = 1 << 4, 1 << 5, 1 << 9
SW_TARGET_REACHED, SW_INTERNAL_LIMIT, SW_BIT12, SW_BIT13 = 1 << 10, 1 << 11, 1 << 12, 1 << 13
CW_NEW_SETPOINT, CW_IMMEDIATELY, CW_RELATIVE, CW_FAULT_RESET, CW_HALT = 1 << 4, 1 << 5, 1 << 6, 1 << 7, 1 << 8

MODE_PROFILE_POSITION, MODE_HOMING = 1, 6
MODE_BITS = {1: 0, 2: 1, 3: 2, 4: 3, 6: 5, 7: 6, 8: 7, 9: 8, 10: 9}  # 0x6502 bit of each mode
FOLLOWING_ERROR, HEARTBEAT_ERROR = 0x8611, 0x8130
FACTORS = (0x608F, 0x6091, 0x6092, 0x6093, 0x6094, 0x6095, 0x6096, 0x6097)

# (state, command) -> (next state, transition number)
TRANSITIONS = {
    (DISABLED, "shutdown"): (READY, 2),
    (READY, "switch on"): (SWITCHED_ON, 3), (READY, "enable operation"): (ENABLED, 34),
    (READY, "disable voltage"): (DISABLED, 7), (READY, "quick stop"): (DISABLED, 7),
    (SWITCHED_ON, "enable operation"): (ENABLED, 4), (SWITCHED_ON, "shutdown"): (READY, 6),
    (SWITCHED_ON, "disable voltage"): (DISABLED, 10), (SWITCHED_ON, "quick stop"): (DISABLED, 10),
    (ENABLED, "switch on"): (SWITCHED_ON, 5), (ENABLED, "shutdown"): (READY, 8),
    (ENABLED, "disable voltage"): (DISABLED, 9), (ENABLED, "quick stop"): (QUICK_STOP, 11),
    (QUICK_STOP, "disable voltage"): (DISABLED, 12), (QUICK_STOP, "enable operation"): (ENABLED, 16),
}


def command_of(cw: int) -> str | None:
    """The device-control command a controlword holds (CiA 402 masks), or None (bit 7 set: none)."""
    if cw & 0x82 == 0x00:
        return "disable voltage"
    if cw & 0x86 == 0x02:
        return "quick stop"
    if cw & 0x87 == 0x06:
        return "shutdown"
    if cw & 0x8F == 0x07:
        return "switch on"
    if cw & 0x8F == 0x0F:
        return "enable operation"
    return None


@dataclass
class DriveSetup:
    """What the EDS does not say about a drive: its encoder, time base, switches and timing."""

    counts_per_rad: float = 32595.9  # encoder increments per radian of the axis
    time_base: float = 1.0  # s: internal velocity unit = increments per time_base (acceleration: per time_base^2)
    switches: AxisSwitches = field(default_factory=AxisSwitches)
    absolute_encoder: bool = False
    window: int = 2  # increments, when the EDS has no position window 0x6067
    transition_time: float = 0.002
    power_time: float = 0.008
    homing_method: int | None = None  # the drive's own method when its EDS has no 0x6098
    supported_modes: int | None = None  # 0x6502 when the EDS gives no value


@dataclass
class _Homing:
    legs: list
    home: float
    state: str = "running"  # running | attained | interrupted | error


class Drive402Model(StrictNode):
    """One axis (``axis`` of ``mechanics``) behind a CiA 402 drive; see the module docstring."""

    def __init__(self, node_id: int, axis: str, mechanics, clock, setup: DriveSetup | None = None,
                 eds=DRIVE_EDS, faults=None, device_type: int | None = None) -> None:
        self.axis = axis
        self.mechanics = mechanics
        self.setup = setup or DriveSetup()
        self.faults = faults
        self._factors: tuple[float, float, float] | None = None
        super().__init__(node_id, eds, clock, device_type=device_type)
        if self.device_type is None and not (self._declared(0x1000) or 0) & 0xFFFF:
            self.device_type = 0x00020192  # a servo drive (CiA 402); used when the EDS gives no value
        self.state = NOT_READY
        self._pending: tuple[str, int, float] | None = None
        self._cw = 0
        self._zero = 0.0  # true angle where the position reads 0
        self._target = 0.0  # true angle of the set-point
        self._buffered: float | None = None
        self._ack = False
        self._limit = False
        self._halted = False
        self._homing: _Homing | None = None
        self._mode = 0
        self.error_code = 0
        self._lasting = False
        self._fault_from_world = False
        self.stalled = False

    def _declared(self, index: int, subindex: int = 0):
        from ..dictionary import declared_value

        return declared_value(self.object_dictionary, index, subindex)

    # ------------------------------------------------------------ power and resets
    def on_reset(self, communication_only: bool) -> None:
        self._factors = None
        if communication_only:
            return
        for index in FACTORS:  # an unset factor is 1/1 (a drive's factory setting), not 0/0
            if self.has(index):
                for sub in (1, 2):
                    if self.has(index, sub) and self._declared(index, sub) is None:
                        self.data_store.setdefault(index, {})[sub] = self.object_dictionary[index][sub].encode_raw(1)
        self.state = NOT_READY
        self._pending = (DISABLED, 1, self.clock.now() + self.setup.power_time)  # self-test, then transition 1
        here = self.mechanics.position(self.axis)
        self._zero = 0.0 if self.setup.absolute_encoder else here
        self._target = here
        self._mode, self._homing, self._ack, self._buffered = 0, None, False, None

    # ------------------------------------------------------------ fault injection
    def inject_fault(self, code: int = FOLLOWING_ERROR) -> None:
        """Enter FAULT now (as a real drive does on a following error or an overcurrent)."""
        with self.lock:
            self._enter_fault(code)

    def inject_lasting_fault(self, code: int = FOLLOWING_ERROR) -> None:
        """Enter FAULT with a cause that stays: resets fail until :meth:`clear_injected_fault`."""
        with self.lock:
            self._lasting = True
            self._enter_fault(code)

    def clear_injected_fault(self) -> None:
        self._lasting = False

    def stall(self, stalled: bool = True) -> None:
        """The axis gets blocked: it stops where it is and never reaches a target."""
        with self.lock:
            self.stalled = stalled
            if stalled:
                self.mechanics.stop(self.axis)

    def _enter_fault(self, code: int) -> None:
        if self.state in (FAULT, REACTION):
            return
        self.mechanics.stop(self.axis)
        self.state, self._pending = REACTION, None
        self.error_code = code
        self._ack, self._homing, self._buffered = False, None, None
        if self.has(0x603F):
            self.data_store.setdefault(0x603F, {})[0] = self.object_dictionary[0x603F].encode_raw(code)
        self.emergency(code)

    def _fault_cleared(self) -> bool:
        if self._lasting:
            return False
        if self._fault_from_world and self.faults is not None and not self.faults.clear("fault"):
            return False
        self._fault_from_world = False
        return True

    # ------------------------------------------------------------ units
    def _ratio(self, index: int) -> float:
        return float(self.value(index, 1)) / float(self.value(index, 2))

    def _factor_group(self) -> tuple[float, float, float]:
        """(position, velocity, acceleration) factors, recomputed after a write to the factor group."""
        if self._factors is None:
            self._factors = (self._position_factor(), self._velocity_factor(), self._acceleration_factor())
        return self._factors

    def position_factor(self) -> float:
        return self._factor_group()[0]

    def velocity_factor(self) -> float:
        return self._factor_group()[1]

    def acceleration_factor(self) -> float:
        return self._factor_group()[2]

    def _position_factor(self) -> float:
        if self.has(0x6093):
            return self._ratio(0x6093)
        f = 1.0
        if self.has(0x608F):
            f *= self._ratio(0x608F)
        if self.has(0x6091):
            f *= self._ratio(0x6091)
        if self.has(0x6092):
            f /= self._ratio(0x6092)
        return f

    def _velocity_factor(self) -> float:
        for index in (0x6094, 0x6096):
            if self.has(index):
                return self._ratio(index)
        return self._position_factor()

    def _acceleration_factor(self) -> float:
        return self._ratio(0x6097) if self.has(0x6097) else self._velocity_factor()

    def _true(self, user_position: float) -> float:
        return self._zero + user_position * self.position_factor() / self.setup.counts_per_rad

    def _user(self, true: float) -> int:
        return int(round((true - self._zero) * self.setup.counts_per_rad / self.position_factor()))

    def _rad_s(self, user_velocity: float) -> float:
        return user_velocity * self.velocity_factor() / (self.setup.counts_per_rad * self.setup.time_base)

    def _rad_s2(self, user_acceleration: float) -> float:
        return user_acceleration * self.acceleration_factor() / (self.setup.counts_per_rad * self.setup.time_base ** 2)

    def _stored(self, index: int, subindex: int = 0, default=0):
        return self.value(index, subindex) if self.has(index, subindex) else default

    # ------------------------------------------------------------ motion helpers
    def _moving(self) -> bool:
        return abs(self.mechanics.velocity(self.axis)) > 1e-9 or not self.mechanics.at_target(self.axis)

    def _standing(self) -> bool:
        return not self._moving()

    def _move(self, target: float, velocity_user: float, acceleration_user: float) -> bool:
        v, a = self._rad_s(velocity_user), self._rad_s2(acceleration_user)
        if self.stalled or v <= 0 or a <= 0:
            self.mechanics.stop(self.axis)
            return False
        self.mechanics.command(self.axis, target, v, a)
        return True

    def _profile(self) -> tuple[float, float]:
        v = float(self._stored(0x6081))
        vmax = float(self._stored(0x607F, default=0))
        if vmax > 0:
            v = min(v, vmax)
        a = float(self._stored(0x6083))
        if self.has(0x6084):
            a = min(a, float(self.value(0x6084)))
        return v, a

    def _start_setpoint(self, target: float) -> None:
        lo, hi = float(self._stored(0x607D, 1, 0)), float(self._stored(0x607D, 2, 0))
        user = (target - self._zero) * self.setup.counts_per_rad / self.position_factor()
        self._limit = False
        if self.has(0x607D) and lo < hi and not lo <= user <= hi:
            self._limit = True
            target = self._true(min(max(user, lo), hi))
        self._target = target
        if not self._halted:
            self._move(target, *self._profile())

    # ------------------------------------------------------------ the state machine
    def advance(self, now: float) -> None:
        for _ in range(8):  # a few transitions at most per call: each waits for its own time
            if self._pending is not None:
                to, number, done_at = self._pending
                if now + 1e-12 < done_at:
                    return
                self._pending = None
                self._complete(to, number)
                continue
            if self.state == REACTION and self._standing():
                self.state = FAULT
                continue
            if self.state == QUICK_STOP and self._standing() and self._quick_stop_code() <= 4:
                self.state = DISABLED
                continue
            step = TRANSITIONS.get((self.state, command_of(self._cw)))
            if step is None or (step[1] == 16 and self._quick_stop_code() <= 4):
                break
            to, number = step
            self._begin(number)
            delay = {3: self.setup.power_time, 4: self.setup.power_time, 34: 2 * self.setup.power_time}.get(
                number, self.setup.transition_time)
            self._pending = (to, number, now + delay)
        self._run_operation(now)

    def _quick_stop_code(self) -> int:
        return int(self._stored(0x605A, default=2))

    def _begin(self, number: int) -> None:
        """What happens the moment a transition is commanded (before the statusword shows it)."""
        moving = self._moving()
        if number in (8, 9):
            if number == 8 and int(self._stored(0x605B, default=0)) == 1:
                self.mechanics.stop(self.axis)
            elif moving:
                self.violation(f"transition {number} ({'shutdown' if number == 8 else 'disable voltage'}) "
                               f"switched the power stage off while the axis moved at "
                               f"{self.mechanics.velocity(self.axis):+.4f} rad/s")
                self.mechanics.stop(self.axis)
        elif number in (5, 11):
            self.mechanics.stop(self.axis)

    def _complete(self, to: str, number: int) -> None:
        self.state = to
        if to == ENABLED:
            self._target = self.mechanics.position(self.axis)
            self._ack, self._buffered, self._homing, self._halted = False, None, None, bool(self._cw & CW_HALT)
        if number == 15:
            self.error_code = 0
            if self.has(0x603F):
                self.data_store.setdefault(0x603F, {})[0] = self.object_dictionary[0x603F].encode_raw(0)
            self.emergency(0x0000, register=0)

    def _run_operation(self, now: float) -> None:
        if self.state != ENABLED or self._pending is not None:
            return
        if self._mode == MODE_PROFILE_POSITION and self._buffered is not None and self._standing() and not self._halted:
            target, self._buffered = self._buffered, None
            self._start_setpoint(target)
        homing = self._homing
        if self._mode == MODE_HOMING and homing is not None and homing.state == "running" and self._standing():
            if homing.legs:
                target, speed = homing.legs.pop(0)
                ok = self._move(target, float(self._stored(0x6099, 1 if speed == "search" else 2)),
                                float(self._stored(0x609A, default=self._stored(0x6083))))
                if not ok:
                    homing.state = "error"
            else:
                offset = float(self._stored(0x607C, default=0))
                self._zero = homing.home + offset * self.position_factor() / self.setup.counts_per_rad
                self._target = homing.home
                homing.state = "attained"

    # ------------------------------------------------------------ objects written
    def check_write(self, index: int, subindex: int, value) -> None:
        if index == 0x6060 and value != 0:
            if value not in MODE_BITS or not self._supported_modes() >> MODE_BITS[value] & 1:
                raise SdoAbortedError(ABORT_INVALID_VALUE)
        elif index == 0x6098:
            try:
                plan(int(value), 0.0, AxisSwitches(-1.0, 1.0, (0.0, 0.5), 0.1, 0.05))
            except HomingImpossible:
                raise SdoAbortedError(ABORT_INVALID_VALUE) from None
        elif index in FACTORS and subindex in (1, 2) and value == 0:
            raise SdoAbortedError(ABORT_INVALID_VALUE)

    def _supported_modes(self) -> int:
        if self.has(0x6502):
            declared = self._declared(0x6502)
            if declared is not None:
                return int(declared)
        if self.setup.supported_modes is not None:
            return self.setup.supported_modes
        return 0x21 if self.has(0x6098) or self.setup.homing_method is not None else 0x01

    def on_written(self, index: int, subindex: int, value) -> None:
        if index in FACTORS:
            self._factors = None
        if index == 0x6040:
            self._controlword(int(value))
        elif index == 0x6060:
            if int(value) != self._mode:
                if self._homing is not None and self._homing.state == "running":
                    self.mechanics.stop(self.axis)
                self._homing, self._buffered = None, None
                self._mode = int(value)

    def _controlword(self, cw: int) -> None:
        now = self.clock.now()
        rising, falling = cw & ~self._cw, self._cw & ~cw
        self._cw = cw
        if self.state == FAULT and rising & CW_FAULT_RESET and self._pending is None and self._fault_cleared():
            self._pending = (DISABLED, 15, now + self.setup.transition_time)
        self.advance(now)
        if self.state != ENABLED or self._pending is not None:
            return
        halted = bool(cw & CW_HALT)
        if halted and not self._halted:
            self.mechanics.stop(self.axis)
            if self._homing is not None and self._homing.state == "running":
                self._homing.state = "interrupted"
        elif self._halted and not halted and self._mode == MODE_PROFILE_POSITION:
            self._halted = False
            self._start_setpoint(self._target)
        self._halted = halted
        if self._mode == MODE_PROFILE_POSITION:
            if rising & CW_NEW_SETPOINT:
                target = float(self.value(0x607A))
                true = (self._target + target * self.position_factor() / self.setup.counts_per_rad
                        if cw & CW_RELATIVE else self._true(target))
                if cw & CW_IMMEDIATELY or self._standing():
                    self._buffered = None
                    self._start_setpoint(true)
                else:
                    self._buffered = true
                self._ack = True
            elif falling & CW_NEW_SETPOINT:
                self._ack = False
        elif self._mode == MODE_HOMING:
            if rising & CW_NEW_SETPOINT and not halted:
                self._start_homing()
            elif falling & CW_NEW_SETPOINT and self._homing is not None and self._homing.state == "running":
                self.mechanics.stop(self.axis)
                self._homing.state = "interrupted"

    def _start_homing(self) -> None:
        method = int(self.value(0x6098)) if self.has(0x6098) else self.setup.homing_method
        here = self.mechanics.position(self.axis)
        try:
            if method is None:
                raise HomingImpossible("no homing method")
            p = plan(method, here, self.setup.switches)
        except HomingImpossible:
            self._homing = _Homing([], here, "error")
            return
        self._homing = _Homing(list(p.legs), p.home)
        self._run_operation(self.clock.now())

    # ------------------------------------------------------------ objects read
    def statusword(self) -> int:
        sw = STATE_BITS[self.state] | SW_REMOTE
        if self.state in POWERED:
            sw |= SW_VOLTAGE_ENABLED
        if self.state != QUICK_STOP:
            sw |= SW_QUICK_STOP
        if self.state != ENABLED:
            return sw
        standing = self._standing()
        if self._mode == MODE_HOMING:
            h = self._homing
            if h is None or h.state == "interrupted":
                sw |= SW_TARGET_REACHED if standing else 0
            elif h.state == "attained":
                sw |= SW_BIT12 | (SW_TARGET_REACHED if standing else 0)
            elif h.state == "error":
                sw |= SW_BIT13 | (SW_TARGET_REACHED if standing else 0)
        elif self._mode == MODE_PROFILE_POSITION:
            if self._ack:
                sw |= SW_BIT12
            if self._limit:
                sw |= SW_INTERNAL_LIMIT
            if standing and (self._halted or self._within_window()):
                sw |= SW_TARGET_REACHED
        return sw

    def _within_window(self) -> bool:
        here = self.mechanics.position(self.axis)
        if self.has(0x6067):
            window_rad = float(self.value(0x6067)) * self.position_factor() / self.setup.counts_per_rad
        else:
            window_rad = self.setup.window / self.setup.counts_per_rad
        return abs(here - self._target) <= window_rad + 1e-12

    def read_object(self, index: int, subindex: int):
        if index == 0x6041:
            return self.statusword()
        if index == 0x6064:
            return self._user(self.mechanics.position(self.axis))
        if index == 0x6063:
            return int(round((self.mechanics.position(self.axis) - self._zero) * self.setup.counts_per_rad))
        if index == 0x6061:
            return self._mode
        if index == 0x606C:
            v = self.mechanics.velocity(self.axis) * self.setup.counts_per_rad * self.setup.time_base
            return int(round(v / self.velocity_factor()))
        if index == 0x603F:
            return self.error_code
        if index == 0x60FD:
            return self._digital_inputs()
        if index == 0x6502:
            return self._supported_modes()
        return None

    def _digital_inputs(self) -> int:
        """0x60FD: bit 0 negative limit switch, bit 1 positive limit switch, bit 2 home switch (CiA 402)."""
        x, sw = self.mechanics.position(self.axis), self.setup.switches
        bits = 0
        if sw.negative_limit is not None and x <= sw.negative_limit:
            bits |= 1
        if sw.positive_limit is not None and x >= sw.positive_limit:
            bits |= 2
        if sw.home_switch is not None and sw.home_switch[0] <= x <= sw.home_switch[1]:
            bits |= 4
        return bits

    # ------------------------------------------------------------ time and the master
    def on_tick(self, now: float) -> None:
        if self.faults is not None:
            self.muted = self.faults.active("timeout")
            if self.faults.active("fault"):
                self._fault_from_world = True
                self._enter_fault(FOLLOWING_ERROR)
        if self.stalled:
            self.mechanics.stop(self.axis)

    def on_nmt_state(self, old: int, new: int) -> None:
        if new == STOPPED:
            self._abort_connection("NMT STOPPED")

    def on_heartbeat_lost(self, node: int) -> None:
        self._abort_connection(f"heartbeat of node {node} lost")
        behaviour = int(self._stored(0x1029, 1, default=0))
        if behaviour == 0 and self.nmt_state == OPERATIONAL:
            self.nmt_state = PRE_OPERATIONAL
        elif behaviour == 2:
            self.nmt_state = STOPPED

    def _abort_connection(self, why: str) -> None:
        code = int(self._stored(0x6007, default=0))
        self.events.append({"t": self.clock.now(), "event": "abort connection", "why": why, "option": code})
        if code == 1:
            self._enter_fault(HEARTBEAT_ERROR)
        elif code == 2 and self.state in POWERED:
            self._begin(9 if self.state == ENABLED else 7)
            self.state, self._pending = DISABLED, None
        elif code == 3:
            if self.state == ENABLED:
                self._begin(11)
                self.state, self._pending = QUICK_STOP, None
            elif self.state in (READY, SWITCHED_ON):
                self.state, self._pending = DISABLED, None
