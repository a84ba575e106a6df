"""One CAN bus shared by the drivers of a rig, and the simulated nodes living on it.

The mount and the lights sit on the same bus (a simulated bus is private to
the rig: its virtual channel name carries the rig's identity). :func:`acquire_bus` returns
the :class:`CanBus` for ``(interface, channel)``, opening it on first use and
keeping it in ``context.shared`` so that both drivers use one
``canopen.Network``; :meth:`CanBus.release` closes it when the last user is
done.

With ``simulate``, a :class:`SimulatedBus` joins the same python-can
``virtual`` channel as a second network (python-can's virtual interface
connects the buses of one process) and hosts the simulated nodes; it ticks
them after every advance of the clock (SimClock.subscribe), or every 10 ms
on a background thread under a wall clock.
"""

from __future__ import annotations

import threading

import can
import canopen

from canopen.sdo import SdoCommunicationError

from ..errors import DeviceFault, DeviceUnavailable

# How long the receive thread blocks in one read: also how long closing a bus waits for it
# (the library's 1 s made every shutdown take a second per network).
NOTIFIER_CYCLE = 0.05


class SimulatedBus:
    """A second network on a virtual channel holding :class:`~.sim_node.SimulatedNode`\\ s."""

    TICK_PERIOD = 0.01  # wall-clock ticks, only without a SimClock

    def __init__(self, channel: str, clock) -> None:
        self.clock = clock
        self.channel = channel
        self.network = canopen.Network()
        self.network.NOTIFIER_CYCLE = NOTIFIER_CYCLE
        self.network.connect(interface="virtual", channel=channel, receive_own_messages=False)
        self.nodes: dict[int, object] = {}
        self._unsubscribe = None
        self._stop = threading.Event()
        self._thread = None
        if hasattr(clock, "subscribe"):
            self._unsubscribe = clock.subscribe(self._tick)
        else:
            self._thread = threading.Thread(target=self._run, name=f"sim-can-{channel}", daemon=True)
            self._thread.start()

    def add(self, node) -> None:
        """Put ``node`` on the bus and power it on (boot-up, PRE-OPERATIONAL)."""
        if node.id in self.nodes:
            raise ValueError(f"simulated node id {node.id} is already on the bus")
        self.network.add_node(node)
        self.nodes[node.id] = node
        node.boot()

    def remove(self, node_id: int) -> None:
        """Take a node off the bus (its driver shut down)."""
        node = self.nodes.pop(node_id, None)
        if node is not None:
            self.network.pop(node_id, None)

    def _tick(self, now: float) -> None:
        for node in list(self.nodes.values()):
            node.tick(now)

    def _run(self) -> None:
        while not self._stop.wait(self.TICK_PERIOD):
            self._tick(self.clock.now())

    def close(self) -> None:
        if self._unsubscribe:
            self._unsubscribe()
        self._stop.set()
        if self._thread:
            self._thread.join(1.0)
        self.network.disconnect()


class CanBus:
    """The driver-side ``canopen.Network`` of one channel, shared by reference count."""

    def __init__(self, key, channel: str, network: canopen.Network, shared: dict, sim: SimulatedBus | None) -> None:
        self.key = key
        self.channel = channel  # the python-can channel actually opened
        self.network = network
        self.sim = sim
        self._shared = shared
        self.users = 0

    def release(self) -> None:
        self.users -= 1
        if self.users > 0:
            return
        self._shared.pop(self.key, None)
        try:
            self.network.disconnect()
        finally:
            if self.sim is not None:
                self.sim.close()


def acquire_bus(context, device: str, interface: str, channel: str, bitrate: int | None,
                simulate: bool) -> CanBus:
    """The shared bus for ``(interface, channel)``; DeviceUnavailable naming ``device`` if it cannot be opened."""
    key = ("can", interface, str(channel))
    bus = context.shared.get(key)
    if bus is None:
        if simulate and interface != "virtual":
            raise DeviceUnavailable(device, f"simulated nodes need interface: virtual, not {interface!r}")
        if simulate:
            # a simulated bus is private to its rig: two rigs built in one process (tests, a
            # second mission) would otherwise hear each other's nodes on a same-named channel
            channel = f"{channel}@rig-{id(context.shared):x}"
        sim = SimulatedBus(str(channel), context.clock) if simulate else None
        network = canopen.Network()
        network.NOTIFIER_CYCLE = NOTIFIER_CYCLE
        kwargs = {"interface": interface, "channel": channel}
        if bitrate and interface != "virtual":
            kwargs["bitrate"] = bitrate
        try:
            network.connect(**kwargs)
        except (can.CanError, OSError, ValueError, ImportError, NotImplementedError) as e:
            if sim is not None:
                sim.close()
            reason = str(e).splitlines()[0] if str(e) else type(e).__name__
            hint = (f"; is {channel} up (ip link set {channel} up type can bitrate {bitrate or 1000000})?"
                    if interface == "socketcan" else "")
            raise DeviceUnavailable(device, f"cannot open CAN interface {interface!r} channel {channel!r}: "
                                            f"{reason}{hint}") from None
        bus = CanBus(key, str(channel), network, context.shared, sim)
        context.shared[key] = bus
    elif simulate and bus.sim is None:
        raise DeviceUnavailable(device, f"CAN channel {channel!r} is already open without simulated nodes")
    bus.users += 1
    return bus


def check_device_type(node, device: str, profile: int, what: str, sdo_timeout: float) -> None:
    """Read object 0x1000 and check the CiA profile number in its low 16 bits.

    DeviceUnavailable when nothing answers (naming what to check), DeviceFault for another kind of device.
    """
    try:
        device_type = node.sdo[0x1000].raw
    except SdoCommunicationError:
        raise DeviceUnavailable(device, f"no answer to SDO within {sdo_timeout:.1f} s: check power, cabling, "
                                        "node id and bitrate") from None
    if device_type & 0xFFFF != profile:
        raise DeviceFault(device, f"not a {what} (device type 0x{device_type:08X})")
