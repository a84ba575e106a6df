"""An in-process CAN channel that delivers every frame at once, and the host of the simulated devices on it.

python-can's ``virtual`` interface queues each frame and a receive thread per
bus hands it on later; a simulated device then acts on a command at whatever
simulated time the executive has reached by then, so the same scenario gave
different tick counts from run to run (512, 513, 513, 515: issue 12, item 10).
Here a frame is delivered while :meth:`InProcessBus.send` runs, in the
sender's thread: a device answers a SYNC, an SDO request or a set-point
before the master's send returns, at the simulated time it was sent. The
drivers above it use the same ``canopen.Network`` as on a real interface;
only the python-can bus under it differs (``canopen.Network(bus)``, no
receive thread).

:class:`DeviceHost` is the device side of one channel: a ``canopen.Network``
holding the simulated devices, ticked after every advance of a SimClock (or
every ``TICK_PERIOD`` s on a thread under a wall clock) so that heartbeats,
timers and motion follow the clock.
"""

from __future__ import annotations

import threading
import time
from typing import Callable

import can
import canopen


class InProcessChannel:
    """The buses of one channel name in this process."""

    _channels: dict[str, "InProcessChannel"] = {}
    _registry_lock = threading.Lock()

    def __init__(self, name: str) -> None:
        self.name = name
        self.buses: list[InProcessBus] = []
        self.taps: list[Callable[[can.Message], None]] = []  # see every frame (tests, benchmarks)

    @classmethod
    def join(cls, name: str, bus: "InProcessBus") -> "InProcessChannel":
        with cls._registry_lock:
            channel = cls._channels.setdefault(name, cls(name))
            channel.buses.append(bus)
            return channel

    @classmethod
    def named(cls, name: str) -> "InProcessChannel | None":
        return cls._channels.get(name)

    def leave(self, bus: "InProcessBus") -> None:
        with self._registry_lock:
            if bus in self.buses:
                self.buses.remove(bus)
            if not self.buses and self._channels.get(self.name) is self:
                del self._channels[self.name]

    def deliver(self, sender: "InProcessBus", msg: can.Message) -> None:
        for tap in list(self.taps):
            tap(msg)
        data = bytes(msg.data)
        for bus in list(self.buses):
            if bus is not sender and bus.network is not None:
                bus.network.notify(msg.arbitration_id, data, msg.timestamp)


class InProcessBus(can.BusABC):
    """A python-can bus on an :class:`InProcessChannel`; it feeds one ``canopen.Network`` directly."""

    def __init__(self, channel: str, **kwargs) -> None:
        self.network: canopen.Network | None = None
        self.channel_info = f"in-process CAN channel {channel!r}"
        self._channel = InProcessChannel.join(str(channel), self)
        super().__init__(channel=channel, **kwargs)

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        if not msg.timestamp:
            msg.timestamp = time.time()
        self._channel.deliver(self, msg)

    def _recv_internal(self, timeout):  # nothing is ever queued: delivery is synchronous
        return None, False

    def shutdown(self) -> None:
        self._channel.leave(self)
        self.network = None
        super().shutdown()


def in_process_network(channel: str) -> canopen.Network:
    """A ``canopen.Network`` on ``channel`` of the in-process bus (connected; no receive thread)."""
    bus = InProcessBus(channel)
    network = canopen.Network(bus)
    bus.network = network
    return network


class DeviceHost:
    """The simulated devices of one channel, stepped on ``clock``."""

    TICK_PERIOD = 0.005  # wall-clock ticks, only without a SimClock

    def __init__(self, channel: str, clock, step_itself: bool = True) -> None:
        self.channel = channel
        self.clock = clock
        self.network = in_process_network(channel)
        self.devices: dict[int, object] = {}
        self._unsubscribe = None
        self._stop = threading.Event()
        self._thread = None
        if not step_itself:
            pass  # whoever created it calls tick() (drivers.canopen.bus.CanBus, after the master's heartbeat)
        elif getattr(clock, "simulated", False) and hasattr(clock, "subscribe"):
            self._unsubscribe = clock.subscribe(self.tick)
        else:
            self._thread = threading.Thread(target=self._run, name=f"can-devices-{channel}", daemon=True)
            self._thread.start()

    def add(self, device) -> None:
        """Put ``device`` on the bus and power it on (boot-up message, PRE-OPERATIONAL)."""
        if device.id in self.devices:
            raise ValueError(f"simulated node id {device.id} is already on the bus")
        self.network.add_node(device)
        self.devices[device.id] = device
        device.power_on()

    def remove(self, node_id: int) -> None:
        device = self.devices.pop(node_id, None)
        if device is not None:
            self.network.pop(node_id, None)

    def tick(self, now: float) -> None:
        for device in list(self.devices.values()):
            device.tick(now)

    def _run(self) -> None:
        while not self._stop.wait(self.TICK_PERIOD):
            self.tick(self.clock.now())

    def close(self) -> None:
        if self._unsubscribe:
            self._unsubscribe()
            self._unsubscribe = None
        self._stop.set()
        if self._thread:
            self._thread.join(1.0)
        for node_id in list(self.devices):
            self.remove(node_id)
        self.network.disconnect()
