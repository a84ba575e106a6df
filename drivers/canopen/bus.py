"""One CAN bus shared by the drivers of a rig: the master's ``canopen.Network``, its heartbeat, its devices' types.

The mount and the lights sit on the same bus. :func:`acquire_bus` returns the
:class:`CanBus` for ``(interface, channel)``, opening it on first use and
keeping it in ``context.shared`` so that both drivers use one network;
:meth:`CanBus.release` closes it when the last user is done.

A real interface is opened through python-can (``interface``, ``channel``,
``bitrate``). With ``simulate`` the bus is the in-process one of
:mod:`drivers.canopen.sim.bus` (private to the rig: the channel name carries
the rig's identity) with the simulated devices on its other side; frames are
delivered synchronously there, so a simulated mission is deterministic.

The master produces a heartbeat (COB-ID 0x700 + ``master_node_id``, state
OPERATIONAL) once a driver asks for it (:meth:`CanBus.start_heartbeat`): the
devices consume it (0x1016) to notice a dead master. Under a SimClock it is
sent on the clock (before the simulated devices are stepped, so a long clock
step never looks like a lost master), under a wall clock by python-can's
periodic send.
"""

from __future__ import annotations

import can
import canopen
from canopen.sdo import SdoAbortedError, SdoCommunicationError

from ..errors import DeviceFault, DeviceUnavailable

# How long the receive thread blocks in one read: also how long closing a bus waits for it
# (the library's 1 s made every shutdown take a second per network).
NOTIFIER_CYCLE = 0.05
NMT_OPERATIONAL = 0x05


class CanBus:
    """The master side of one channel, shared by reference count (``users``)."""

    def __init__(self, key, channel: str, network: canopen.Network, shared: dict, clock, host=None) -> None:
        self.key = key
        self.channel = channel  # the channel actually opened
        self.network = network
        self.host = host  # the simulated devices (drivers.canopen.sim.DeviceHost), or None on hardware
        self.clock = clock
        self._shared = shared
        self.users = 0
        self.master_node_id: int | None = None
        self._heartbeat_period = 0.0
        self._heartbeat_next = 0.0
        self._heartbeat_task = None
        self._unsubscribe = None
        self._on_sim_clock = bool(getattr(clock, "simulated", False) and hasattr(clock, "subscribe"))
        if host is not None and self._on_sim_clock:
            # one listener: the master's heartbeat first, then the devices step at the same instant
            self._unsubscribe = clock.subscribe(self._on_clock)

    @property
    def simulated(self) -> bool:
        return self.host is not None

    def start_heartbeat(self, node_id: int, period: float) -> None:
        """Produce the master's heartbeat (idempotent for the same node id; the shorter period wins)."""
        if self.master_node_id is not None and self.master_node_id != node_id:
            raise ValueError(f"the master of {self.channel} already uses node id {self.master_node_id}, not {node_id}")
        if self._heartbeat_period and self._heartbeat_period <= period:
            return
        self.master_node_id, self._heartbeat_period = node_id, period
        if self._on_sim_clock:
            if self._unsubscribe is None:
                self._unsubscribe = self.clock.subscribe(self._on_clock)
            self._heartbeat_next = self.clock.now()
            self._send_heartbeat()
            return
        if self._heartbeat_task is not None:
            self._heartbeat_task.stop()
        self._heartbeat_task = self.network.send_periodic(0x700 + node_id, bytes([NMT_OPERATIONAL]), period)

    def stop_heartbeat(self) -> None:
        """Stop the master's heartbeat (the devices that consume it react as if the master died)."""
        self._heartbeat_period = 0.0
        if self._heartbeat_task is not None:
            self._heartbeat_task.stop()
            self._heartbeat_task = None

    def _send_heartbeat(self) -> None:
        self.network.send_message(0x700 + self.master_node_id, bytes([NMT_OPERATIONAL]))
        self._heartbeat_next += self._heartbeat_period

    def _on_clock(self, now: float) -> None:
        if self._heartbeat_period and now + 1e-9 >= self._heartbeat_next:
            self._heartbeat_next = max(self._heartbeat_next, now)
            self._send_heartbeat()
        if self.host is not None:
            self.host.tick(now)

    def release(self) -> None:
        self.users -= 1
        if self.users > 0:
            return
        self._shared.pop(self.key, None)
        if self._unsubscribe is not None:
            self._unsubscribe()
            self._unsubscribe = None
        self.stop_heartbeat()
        try:
            self.network.disconnect()
        finally:
            if self.host is not None:
                self.host.close()


def acquire_bus(context, device: str, interface: str, channel: str, bitrate: int | None,
                simulate: bool) -> CanBus:
    """The shared bus for ``(interface, channel)``; DeviceUnavailable naming ``device`` if it cannot be opened."""
    key = ("can", interface, str(channel))
    bus = context.shared.get(key)
    if bus is None:
        if simulate and interface != "virtual":
            raise DeviceUnavailable(device, f"simulated devices need interface: virtual, not {interface!r}")
        if simulate:
            bus = _simulated_bus(context, key, str(channel))
        else:
            bus = CanBus(key, str(channel), _open(device, interface, channel, bitrate), context.shared, context.clock)
        context.shared[key] = bus
    elif simulate != bus.simulated:
        raise DeviceUnavailable(device, f"CAN channel {channel!r} is already open "
                                        f"{'without' if simulate else 'with'} simulated devices")
    bus.users += 1
    return bus


def _simulated_bus(context, key, channel: str) -> CanBus:
    from .sim.bus import DeviceHost, in_process_network

    # private to its rig: two rigs built in one process (tests, a second mission) must not hear each other
    name = f"{channel}@rig-{id(context.shared):x}"
    clock = context.clock
    on_sim_clock = bool(getattr(clock, "simulated", False) and hasattr(clock, "subscribe"))
    host = DeviceHost(name, clock, step_itself=not on_sim_clock)  # on a SimClock the CanBus steps it
    return CanBus(key, name, in_process_network(name), context.shared, clock, host)


def _open(device: str, interface: str, channel, bitrate: int | None) -> canopen.Network:
    network = canopen.Network()
    network.NOTIFIER_CYCLE = NOTIFIER_CYCLE
    kwargs = {"interface": interface, "channel": channel}
    if bitrate and interface != "virtual":
        kwargs["bitrate"] = bitrate
    try:
        network.connect(**kwargs)
    except (can.CanError, OSError, ValueError, ImportError, NotImplementedError) as e:
        reason = str(e).splitlines()[0] if str(e) else type(e).__name__
        hint = (f"; is {channel} up (ip link set {channel} up type can bitrate {bitrate or 1000000})?"
                if interface == "socketcan" else "")
        raise DeviceUnavailable(device, f"cannot open CAN interface {interface!r} channel {channel!r}: "
                                        f"{reason}{hint}") from None
    return network


def check_device_type(node, device: str, profile: int, what: str, sdo_timeout: float) -> int:
    """Read 0x1000 and check it is the device the profile names; returns the device type.

    The device passes if its profile number (low 16 bits) is ``profile``, or
    if it reports exactly the device type its own EDS declares (the master's
    EDS is the device's: CANopenNode's example I/O module declares 0). Raises
    DeviceUnavailable when nothing answers (naming what to check), DeviceFault
    for another kind of device.
    """
    try:
        device_type = int.from_bytes(node.sdo.upload(0x1000, 0)[:4], "little")
    except SdoCommunicationError:
        raise DeviceUnavailable(device, f"no answer to SDO within {sdo_timeout:.1f} s: check power, cabling, "
                                        "node id and bitrate") from None
    except SdoAbortedError as e:
        raise DeviceFault(device, f"reading the device type (0x1000) was refused: {e}") from None
    if device_type & 0xFFFF == profile:
        return device_type
    from .dictionary import declared_value

    declared = declared_value(node.object_dictionary, 0x1000)
    if declared is not None and int(declared) == device_type:
        return device_type
    raise DeviceFault(device, f"not a {what} (device type 0x{device_type:08X}, profile {device_type & 0xFFFF}); "
                              "if it is the device you mean, name its own EDS in the profile (eds:)")
