"""The camera mount as two CiA 402 servo drives in profile position mode (driver type ``cia402_mount``).

Lifecycle:

- ``configure``: open (or share) the CAN bus; with ``simulate: true`` put two
  simulated drives on the virtual channel, bound to the simulated world's
  mount (``context.world.mount``) or, without a world, to a
  :class:`~.mechanics.TrapezoidalMount` on the driver's clock. Then, per
  axis: check the node answers (DeviceUnavailable in ``sdo_timeout`` if
  not) and is a CiA 402 drive, NMT PRE-OPERATIONAL, heartbeat producer time,
  PDO mapping, software limits (counts), profile velocity/acceleration,
  homing method and speeds.
- ``activate``: NMT OPERATIONAL, mode profile position, CiA 402 state
  machine up to OPERATION ENABLED (each step waited for on the driver's
  clock, DeviceTimeout after ``state_timeout``); a drive found in FAULT gets
  one fault reset first when ``fault_reset`` allows it.
- ``deactivate``: halt, back to READY TO SWITCH ON (power stage off), NMT
  PRE-OPERATIONAL. ``shutdown`` also leaves the bus.

Moves: :meth:`start_move` refuses angles outside the soft limits
(CommandRefused, nothing is sent), writes both set-points with the
new-set-point bit and waits for the drives' set-point acknowledge (bit 12)
before clearing the bit again; :meth:`poll` reads both drives (one SYNC,
both answer) and reports ``moving`` until both have the target-reached bit
and stand within ``position_window`` of their set-point.

Errors, each naming the axis and node (``mount/tilt (node 12)``):

- DeviceTimeout: no status answer to SYNC (twice), no heartbeat for
  ``heartbeat_timeout`` s, an SDO without answer, a set-point not
  acknowledged within ``ack_timeout`` s, a target not reached within the
  move's timeout (the axes are halted first). A lost link moves the device to
  ERROR (``recover()`` and ``bring_up()`` again reconnect); a late move does not.
- DeviceFault: a drive in FAULT (with its error code from 0x603F). With
  ``fault_reset: true`` (the default) :meth:`poll` tries one fault reset per
  move and, if the drive comes back, re-sends the set-point; a fault that stays
  is raised. The device stays ACTIVE so the tree can call :meth:`reset_fault`.

Timeouts named ``*_timeout`` for the bus answer itself (``status_timeout``,
``sdo_timeout``) are real seconds, the others run on the driver's clock.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from ..base import Mount, MountState
from ..errors import DeviceError, DeviceFault, DeviceTimeout, DeviceUnavailable
from . import DRIVE_EDS, eds_path
from .axis import (CW_CHANGE_IMMEDIATELY, CW_ENABLE, CW_FAULT_RESET, CW_HALT, CW_NEW_SETPOINT, MODE_HOMING,
                   MODE_PROFILE_POSITION, SW_HOMING_ERROR, SW_SETPOINT_ACK, SW_TARGET_REACHED, Axis402, AxisConfig)
from .bus import acquire_bus
from .mechanics import TrapezoidalMount
from .sim_drive import SimulatedDrive402

_NUMBER = {"type": "number"}
_POSITIVE = {"type": "number", "exclusiveMinimum": 0}
_AXIS_SCHEMA = {
    "type": "object",
    "additionalProperties": False,
    "required": ["node_id", "counts_per_rad", "min", "max"],
    "properties": {
        "node_id": {"type": "integer", "minimum": 1, "maximum": 127},
        "counts_per_rad": {"type": "number", "not": {"const": 0}},
        "min": _NUMBER,
        "max": _NUMBER,
        "velocity": _POSITIVE,
        "acceleration": _POSITIVE,
        "homing_method": {"type": "integer", "minimum": -128, "maximum": 127},
        "homing_speed": _POSITIVE,
        "position_window": _POSITIVE,
    },
}
BUS_PROPERTIES = {
    "interface": {"type": "string", "minLength": 1},
    "channel": {"type": ["string", "integer"]},
    "bitrate": {"type": "integer", "minimum": 10000, "maximum": 1000000},
    "simulate": {"type": "boolean"},
    "eds": {"type": "string", "minLength": 1},
    "heartbeat_period": _POSITIVE,
    "heartbeat_timeout": _POSITIVE,
    "sdo_timeout": {"type": "number", "exclusiveMinimum": 0, "maximum": 2},
    "status_timeout": {"type": "number", "exclusiveMinimum": 0, "maximum": 1},
    "state_timeout": _POSITIVE,
}


def bus_answer_timeouts(simulate: bool, sdo: float | None, status: float | None) -> tuple[float, float]:
    """Real-time waits for an answer on the bus: (SDO, status PDO), unless the profile sets them.

    A real bus answers within a millisecond, so 0.3 s / 0.1 s catch a dead node
    quickly. Simulated nodes answer from a thread of this process, which a
    loaded machine may not schedule for a while: 1.0 s / 0.5 s keep a busy
    computer from looking like a dead drive (only a truly silent node waits that long).
    """
    if simulate:
        return (1.0 if sdo is None else sdo), (0.5 if status is None else status)
    return (0.3 if sdo is None else sdo), (0.1 if status is None else status)


@dataclass
class _Move:
    kind: str  # "move" or "home"
    targets: tuple[float, float]
    timeout: float
    deadline: float
    reset_tried: bool = False
    sent: bool = False


class WorldFaults:
    """The simulated world's fault schedule as one device's simulated node sees it.

    ``active(kind)``: is a ``device/kind`` fault active now; ``clear(kind)``: try
    to clear a latched one (a drive's fault reset), True if none is left. The
    world schedules faults per device (``mount``, ``lights``), so both axes of
    the mount see a ``mount/fault`` together. Without a world nothing is ever active.
    """

    def __init__(self, world, device: str) -> None:
        self.faults = getattr(world, "faults", None)
        self.device = device

    def active(self, kind: str) -> bool:
        return self.faults is not None and self.faults.active(self.device, kind) is not None

    def clear(self, kind: str) -> bool:
        if self.faults is None:
            return True
        fault = self.faults.active(self.device, kind)
        return fault is None or bool(self.faults.clear(fault))


class CiA402Mount(Mount):
    """Pan and tilt as two CiA 402 drives on one CAN bus.

    Profile params (``PARAMS``): ``interface`` / ``channel`` / ``bitrate``
    (python-can; default ``virtual`` / ``ironing`` / 1 Mbit/s), ``simulate``
    (start simulated drives on the virtual bus), ``eds`` (a shipped EDS by
    name or a path; default ``cia402_servo``), ``axes.pan`` / ``axes.tilt``
    with ``node_id``, ``counts_per_rad`` (encoder counts per radian of the
    axis, sign = direction), ``min`` / ``max`` (soft limits, rad),
    ``velocity`` (rad/s), ``acceleration`` (rad/s^2), ``homing_method``
    (CiA 402 0x6098, default 35: current position), ``homing_speed`` (rad/s),
    ``position_window`` (rad). Timing: ``heartbeat_period`` (written to the
    drives, default 0.1 s), ``heartbeat_timeout`` (0.5 s), ``sdo_timeout``
    (0.3 s), ``status_timeout`` (0.1 s per SYNC answer, real time), ``state_timeout``
    (1 s per state-machine step), ``ack_timeout`` (0.2 s), ``fault_reset``
    (true), ``poll_period`` (0.01 s). With ``simulate`` the two real-time
    answer waits default to 1.0 s (SDO) and 0.5 s (status): see
    :func:`bus_answer_timeouts`.
    """

    PARAMS = {
        "type": "object",
        "additionalProperties": False,
        "required": ["axes"],
        "properties": {
            **BUS_PROPERTIES,
            "ack_timeout": _POSITIVE,
            "fault_reset": {"type": "boolean"},
            "poll_period": _POSITIVE,
            "axes": {
                "type": "object",
                "additionalProperties": False,
                "required": ["pan", "tilt"],
                "properties": {"pan": _AXIS_SCHEMA, "tilt": _AXIS_SCHEMA},
            },
        },
    }

    def __init__(self, name: str, axes: list[AxisConfig], context, *, interface: str = "virtual",
                 channel: str = "ironing", bitrate: int | None = 1000000, eds=DRIVE_EDS, simulate: bool = False,
                 heartbeat_period: float = 0.1, heartbeat_timeout: float = 0.5, sdo_timeout: float | None = None,
                 status_timeout: float | None = None, state_timeout: float = 1.0, ack_timeout: float = 0.2,
                 fault_reset: bool = True, poll_period: float = 0.01) -> None:
        super().__init__(name, context.clock)
        sdo_timeout, status_timeout = bus_answer_timeouts(simulate, sdo_timeout, status_timeout)
        ids = [a.node_id for a in axes]
        if len(set(ids)) != len(ids):
            raise ValueError(f"{name}: the pan and tilt drives need different node ids, got {ids}")
        for a in axes:
            if not a.lower < a.upper:
                raise ValueError(f"{name}/{a.name}: min ({a.lower}) must be below max ({a.upper})")
        self.context = context
        self.interface, self.channel, self.bitrate = interface, str(channel), bitrate
        self.eds = eds
        self.simulate = simulate
        self.heartbeat_period, self.heartbeat_timeout = heartbeat_period, heartbeat_timeout
        self.status_timeout, self.ack_timeout = status_timeout, ack_timeout
        self.fault_reset = fault_reset
        self.poll_period = poll_period
        self.axes = [Axis402(a, eds, context.clock, sdo_timeout=sdo_timeout, status_timeout=status_timeout,
                             state_timeout=state_timeout, poll_period=poll_period) for a in axes]
        self.bus = None
        self.sim_drives: dict[str, SimulatedDrive402] = {}
        self._move: _Move | None = None

    @classmethod
    def from_params(cls, name: str, params: dict, context) -> "CiA402Mount":
        p = dict(params)
        axes = []
        for axis in ("pan", "tilt"):
            a = p["axes"][axis]
            axes.append(AxisConfig(
                name=axis, node_id=int(a["node_id"]), counts_per_rad=float(a["counts_per_rad"]),
                lower=float(a["min"]), upper=float(a["max"]), velocity=float(a.get("velocity", 1.0)),
                acceleration=float(a.get("acceleration", 2.0)), homing_method=int(a.get("homing_method", 35)),
                homing_speed=float(a.get("homing_speed", 0.2)),
                position_window=float(a.get("position_window", 0.002))))
        del p["axes"]
        eds = eds_path(p.pop("eds", None), DRIVE_EDS)
        if not eds.is_absolute():  # a path in the profile is relative to the profile
            eds = context.resolve(eds)
        return cls(name, axes, context, eds=str(eds), **p)

    # -- lifecycle -----------------------------------------------------
    def on_configure(self) -> None:
        if not Path(self.eds).is_file():
            raise DeviceUnavailable(self.name, f"EDS file {self.eds} not found")
        self.bus = acquire_bus(self.context, self.name, self.interface, self.channel, self.bitrate, self.simulate)
        try:
            for axis in self.axes:
                used = self.bus.network.nodes.keys() | (self.bus.sim.nodes.keys() if self.bus.sim else set())
                if axis.config.node_id in used:
                    raise DeviceUnavailable(axis.device, f"node id {axis.config.node_id} is used twice on the bus")
            if self.simulate:
                self._start_simulated_drives()
            for axis in self.axes:
                axis.attach(self.bus.network)
            for axis in self.axes:
                axis.configure(self.heartbeat_period)
        except BaseException:
            self._leave_bus()
            raise

    def _start_simulated_drives(self) -> None:
        world = self.context.world
        mechanics = getattr(world, "mount", None)
        if mechanics is None:
            mechanics = self.context.shared.setdefault("sim_mount_mechanics", TrapezoidalMount(self.clock))
        for axis in self.axes:
            c = axis.config
            drive = SimulatedDrive402(c.node_id, c.name, mechanics, self.clock, c.counts_per_rad, eds=self.eds,
                                      faults=WorldFaults(world, self.name))
            self.bus.sim.add(drive)
            self.sim_drives[c.name] = drive

    def on_activate(self) -> None:
        for axis in self.axes:
            axis.node.nmt.state = "OPERATIONAL"
        for axis in self.axes:
            axis.sdo_write(0x6060, MODE_PROFILE_POSITION, what="(mode of operation) ")
            axis.last_heartbeat = self.clock.now()  # the heartbeat watch starts now
        self._read_status()
        for axis in self.axes:
            if axis.faulted():
                message = axis.fault_message()
                if not (self.fault_reset and self._try_reset(axis)):
                    tried = "; one fault reset tried, still in FAULT" if self.fault_reset else ""
                    raise DeviceFault(axis.device, f"drive in FAULT ({message}) at activation{tried}")
            self._enable(axis)
            axis.target = axis.status.position
        self._move = None

    def on_deactivate(self) -> None:
        self._move = None
        for axis in self.axes:
            try:
                axis.write_controlword(CW_ENABLE | CW_HALT)
                axis.write_controlword(0x06)  # shutdown: READY TO SWITCH ON, power stage off
                axis.node.nmt.state = "PRE-OPERATIONAL"
            except Exception:  # a dead bus must not stop the other axis from being switched off
                pass

    def on_shutdown(self) -> None:
        self._leave_bus()

    def on_error(self) -> bool:
        self._leave_bus()
        return True

    def _leave_bus(self) -> None:
        for axis in self.axes:
            axis.detach()
        if self.bus is not None:
            if self.bus.sim is not None:
                for drive in self.sim_drives.values():
                    self.bus.sim.remove(drive.id)
            self.sim_drives = {}
            bus, self.bus = self.bus, None
            bus.release()

    # -- status --------------------------------------------------------
    def _read_status(self) -> None:
        """One SYNC, a fresh status from every axis (one retry); then the heartbeat watch."""
        missing = self.axes
        for _ in range(2):
            seqs = {id(a): a.status.seq for a in self.axes}
            self.bus.network.sync.transmit()
            deadline = time.monotonic() + self.status_timeout
            missing = [a for a in self.axes if not a.wait_status(seqs[id(a)], deadline)]
            if not missing:
                break
        if missing:
            raise self.enter_error(DeviceTimeout(
                missing[0].device, f"no status PDO in answer to SYNC (2 tries of {self.status_timeout:.2f} s)"))
        now = self.clock.now()
        for axis in self.axes:
            age = now - (axis.last_heartbeat if axis.last_heartbeat is not None else now)
            if age > self.heartbeat_timeout:
                raise self.enter_error(DeviceTimeout(axis.device, f"no heartbeat for {age:.2f} s "
                                                                  f"(limit {self.heartbeat_timeout:.2f} s)"))

    def _wait_for(self, axis: Axis402, done, what: str, timeout: float) -> None:
        """Read status on the driver's clock until ``done()``; DeviceTimeout naming ``axis`` after ``timeout``."""
        start = self.clock.now()
        while True:
            self._read_status()
            if done():
                return
            if axis.faulted():
                raise DeviceFault(axis.device, f"drive in FAULT ({axis.fault_message()}) while {what}")
            if self.clock.now() - start > timeout:
                raise DeviceTimeout(axis.device, f"{what}: no confirmation within {timeout:.2f} s "
                                                 f"(state {axis.state}, statusword 0x{axis.status.statusword:04X})")
            self.clock.sleep(self.poll_period)

    def _enable(self, axis: Axis402) -> None:
        """Walk the CiA 402 state machine to OPERATION ENABLED, one confirmed transition at a time."""
        for _ in range(6):  # the longest path (FAULT -> ... -> OPERATION ENABLED) has 4 steps
            if axis.state == "OPERATION ENABLED":
                return
            nxt, cw = axis.next_command()
            axis.write_controlword(cw)
            self._wait_for(axis, lambda: axis.state == nxt, f"switching to {nxt}", axis.state_timeout)
        raise DeviceTimeout(axis.device, f"did not reach OPERATION ENABLED (state {axis.state})")

    def _check_faults(self) -> None:
        """DeviceFault for a drive in FAULT, after the one reset (of every faulted drive) the profile allows per move."""
        faulted = [a for a in self.axes if a.faulted()]
        if not faulted:
            return
        messages = {id(a): a.fault_message() for a in faulted}
        move = self._move
        if self.fault_reset and move is not None and not move.reset_tried:
            move.reset_tried = True
            still = [a for a in faulted if not self._try_reset(a)]
            if not still:
                self._send(move)  # the drives dropped the set-point when they faulted
                return
            self._move = None
            raise DeviceFault(still[0].device, f"drive in FAULT ({messages[id(still[0])]}); "
                                               "one fault reset tried, still in FAULT")
        self._move = None
        raise DeviceFault(faulted[0].device, f"drive in FAULT ({messages[id(faulted[0])]})")

    def _try_reset(self, axis: Axis402) -> bool:
        """Rising edge of the fault-reset bit, then back to OPERATION ENABLED; False if the fault stays."""
        axis.write_controlword(0x00)
        axis.write_controlword(CW_FAULT_RESET)
        try:
            self._wait_for_state_change(axis)
            if axis.faulted():
                return False
            self._enable(axis)
        except DeviceFault:
            return False
        return True

    def _wait_for_state_change(self, axis: Axis402) -> None:
        start = self.clock.now()
        while True:
            self._read_status()
            if not axis.faulted() or self.clock.now() - start > axis.state_timeout:
                return
            self.clock.sleep(self.poll_period)

    # -- Mount interface -----------------------------------------------
    def start_move(self, pan: float, tilt: float, timeout: float) -> None:
        """Send both set-points and wait for their acknowledge; see the module docstring for errors."""
        self.require_active("move")
        for axis, target in zip(self.axes, (pan, tilt)):
            axis.check_limits(target)
        now = self.clock.now()
        self._start(_Move("move", (float(pan), float(tilt)), float(timeout), now + float(timeout)))

    def start_home(self, timeout: float) -> None:
        """Switch both drives to homing mode and start their homing method."""
        self.require_active("home")
        now = self.clock.now()
        self._start(_Move("home", (0.0, 0.0), float(timeout), now + float(timeout)))

    def _start(self, move: _Move) -> None:
        """Make ``move`` current: a drive found in FAULT gets its one reset first (which sends it)."""
        self._move = move
        self._read_status()
        self._check_faults()
        if not move.sent:
            self._send(move)

    def _send(self, move: _Move) -> None:
        move.sent = True
        if move.kind == "home":
            self._set_mode(MODE_HOMING)
            for axis in self.axes:
                axis.target = 0
                axis.write_controlword(CW_ENABLE)
            for axis in self.axes:
                axis.write_controlword(CW_ENABLE | CW_NEW_SETPOINT)  # bit 4 rising: start homing
            return
        self._set_mode(MODE_PROFILE_POSITION)
        for axis, target in zip(self.axes, move.targets):
            axis.write_setpoint(axis.to_counts(target), CW_ENABLE | CW_CHANGE_IMMEDIATELY | CW_NEW_SETPOINT)
        for axis in self.axes:
            self._wait_for(axis, lambda a=axis: bool(a.status.statusword & SW_SETPOINT_ACK),
                           "set-point acknowledge", self.ack_timeout)
        for axis in self.axes:
            axis.write_controlword(CW_ENABLE | CW_CHANGE_IMMEDIATELY)
        # the drive drops its acknowledge once bit 4 is low again: the handshake is complete
        # (and the drive has seen the lowered bit, so the next set-point is a clean rising edge)
        for axis in self.axes:
            self._wait_for(axis, lambda a=axis: not a.status.statusword & SW_SETPOINT_ACK,
                           "set-point acknowledge release", self.ack_timeout)

    def _set_mode(self, mode: int) -> None:
        for axis in self.axes:
            if axis.status.mode != mode:
                axis.sdo_write(0x6060, mode, what="(mode of operation) ")
        for axis in self.axes:
            self._wait_for(axis, lambda a=axis: a.status.mode == mode, f"switching to mode {mode}", axis.state_timeout)

    def poll(self) -> MountState:
        """Both axes' state; raises as described in the module docstring."""
        self.require_active("poll")
        self._read_status()
        self._check_faults()
        pan, tilt = (a.position_rad() for a in self.axes)
        move = self._move
        if move is None:
            return MountState(pan, tilt, moving=False)
        if move.kind == "home":
            for axis in self.axes:
                if axis.status.statusword & SW_HOMING_ERROR:
                    self._move = None
                    raise DeviceFault(axis.device, "homing error reported by the drive")
            lagging = [a for a in self.axes
                       if a.status.statusword & (SW_SETPOINT_ACK | SW_TARGET_REACHED) != SW_SETPOINT_ACK | SW_TARGET_REACHED]
        else:
            lagging = [a for a in self.axes if not a.at_target()]
        if not lagging:
            self._move = None
            if move.kind == "home":
                for axis in self.axes:
                    axis.write_controlword(CW_ENABLE)
                    axis.target = axis.status.position
                self._set_mode(MODE_PROFILE_POSITION)
            return MountState(pan, tilt, moving=False)
        if self.clock.now() > move.deadline:
            self._move = None
            self._halt()
            a = lagging[0]
            what = "homing" if move.kind == "home" else f"target {a.to_rad(a.target):.4f} rad"
            raise DeviceTimeout(a.device, f"{what} not reached within {move.timeout:.1f} s "
                                          f"(at {a.position_rad():.4f} rad)")
        return MountState(pan, tilt, moving=True)

    def _halt(self) -> None:
        for axis in self.axes:
            try:
                axis.write_controlword(CW_ENABLE | CW_HALT)
            except DeviceError:
                pass

    def positions(self) -> tuple[float, float]:
        self.require_active("positions")
        self._read_status()
        return tuple(a.position_rad() for a in self.axes)

    def reset_fault(self) -> None:
        """One fault reset of every drive in FAULT; DeviceFault naming the first that stays faulted."""
        self.require_active("reset fault")
        self._read_status()
        for axis in self.axes:
            if axis.faulted():
                message = axis.fault_message()
                if not self._try_reset(axis):
                    raise DeviceFault(axis.device, f"still in FAULT after a fault reset ({message})")
        self._move = None
