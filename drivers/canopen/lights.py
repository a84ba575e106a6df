"""The two table lamps on a CiA 401 digital-output module (driver type ``cia401_lights``).

Lamp ``k`` is output bit ``bits[k-1]`` of object 0x6200:01 ("write output
8-bit"). Every switch is an SDO download followed by an SDO upload of the
same object, and the lamp must read back as commanded: a lamp that does not
follow (a dead bulb, a stuck relay, an open circuit the module reports) is a
DeviceFault naming the lamp. The module shares the bus with the mount
(same ``interface``/``channel``: one ``canopen.Network``).

Lifecycle: ``configure`` checks that the node answers (DeviceUnavailable in
``sdo_timeout`` if not) and is a CiA 401 device; ``activate`` starts it
(NMT OPERATIONAL) and switches both lamps off; ``deactivate`` and
``shutdown`` switch them off (best effort) and shutdown leaves the bus.
With ``simulate: true`` a simulated module joins the virtual bus, bound to
``context.world.lamps`` or, without a world, to a
:class:`~.mechanics.LampBank` (shared in ``context.shared["sim_lamps"]``).
"""

from __future__ import annotations

from pathlib import Path

import canopen
from canopen.sdo import SdoAbortedError, SdoCommunicationError

from ..base import Lights
from ..cameras import LAMP_STATE_KEY
from ..errors import CommandRefused, DeviceFault, DeviceTimeout, DeviceUnavailable
from . import IO_EDS, eds_path
from .bus import acquire_bus, check_device_type
from .mechanics import LampBank
from .mount import BUS_PROPERTIES, WorldFaults, bus_answer_timeouts
from .sim_io import SimulatedOutputModule

OUTPUTS = (0x6200, 1)


class CiA401Lights(Lights):
    """Lamps 1 and 2 on the outputs of a CiA 401 module.

    Profile params: ``node_id`` (required), ``bits`` (the output bit of lamp 1
    and of lamp 2, default ``[0, 1]``), the bus params of the mount
    (``interface``, ``channel``, ``bitrate``, ``simulate``, ``eds``: default
    ``cia401_io``) and ``sdo_timeout`` (0.3 s; 1.0 s with ``simulate``).
    """

    PARAMS = {
        "type": "object",
        "additionalProperties": False,
        "required": ["node_id"],
        "properties": {
            **{k: v for k, v in BUS_PROPERTIES.items() if k not in ("status_timeout", "state_timeout",
                                                                     "heartbeat_period", "heartbeat_timeout")},
            "node_id": {"type": "integer", "minimum": 1, "maximum": 127},
            "bits": {"type": "array", "items": {"type": "integer", "minimum": 0, "maximum": 7},
                     "minItems": 2, "maxItems": 2, "uniqueItems": True},
        },
    }

    def __init__(self, name: str, node_id: int, context, *, interface: str = "virtual", channel: str = "ironing",
                 bitrate: int | None = 1000000, eds=IO_EDS, simulate: bool = False, sdo_timeout: float | None = None,
                 bits=(0, 1)) -> None:
        super().__init__(name, context.clock)
        sdo_timeout, _ = bus_answer_timeouts(simulate, sdo_timeout, None)
        self.node_id = node_id
        self.device = f"{name} (node {node_id})"
        self.context = context
        self.interface, self.channel, self.bitrate = interface, str(channel), bitrate
        self.eds = str(eds)
        self.simulate = simulate
        self.sdo_timeout = sdo_timeout
        self.bits = tuple(bits)
        self.bus = None
        self.node: canopen.RemoteNode | None = None
        self.sim_module: SimulatedOutputModule | None = None
        self._outputs = 0
        self._confirmed = (False, False)
        # cameras take the lamp state from here (drivers.cameras.LAMP_STATE_KEY)
        context.shared[LAMP_STATE_KEY] = lambda: self._confirmed

    @classmethod
    def from_params(cls, name: str, params: dict, context) -> "CiA401Lights":
        p = dict(params)
        eds = eds_path(p.pop("eds", None), IO_EDS)
        if not eds.is_absolute():  # a path in the profile is relative to the profile
            eds = context.resolve(eds)
        return cls(name, int(p.pop("node_id")), context, eds=str(eds), **p)

    # -- lifecycle -----------------------------------------------------
    def on_configure(self) -> None:
        if not Path(self.eds).is_file():
            raise DeviceUnavailable(self.device, f"EDS file {self.eds} not found")
        self.bus = acquire_bus(self.context, self.device, self.interface, self.channel, self.bitrate, self.simulate)
        try:
            if self.node_id in self.bus.network or (self.bus.sim is not None and self.node_id in self.bus.sim.nodes):
                raise DeviceUnavailable(self.device, f"node id {self.node_id} is used twice on the bus")
            if self.simulate:
                world = self.context.world
                lamps = getattr(world, "lamps", None)
                if lamps is None:
                    lamps = self.context.shared.setdefault("sim_lamps", LampBank(self.count))
                self.sim_module = SimulatedOutputModule(self.node_id, lamps, self.clock, count=self.count,
                                                        eds=self.eds, faults=WorldFaults(world, self.name))
                self.bus.sim.add(self.sim_module)
            self.node = canopen.RemoteNode(self.node_id, self.eds)
            self.node.sdo.RESPONSE_TIMEOUT = self.sdo_timeout
            self.bus.network.add_node(self.node)
            check_device_type(self.node, self.device, 401, "CiA 401 I/O module", self.sdo_timeout)
            self.node.nmt.state = "PRE-OPERATIONAL"
        except BaseException:
            self._leave_bus()
            raise

    def on_activate(self) -> None:
        self.node.nmt.state = "OPERATIONAL"
        self._write(0, "switching all lamps off")

    def on_deactivate(self) -> None:
        self._all_off_quietly()

    def on_shutdown(self) -> None:
        if self.state.value == "inactive":
            self._all_off_quietly()
        self._leave_bus()

    def on_error(self) -> bool:
        self._all_off_quietly()
        self._leave_bus()
        return True

    def _all_off_quietly(self) -> None:
        if self.node is None:
            return
        try:
            self._write(0, "switching all lamps off")
        except (DeviceTimeout, DeviceFault):
            pass  # a dead module cannot be switched; shutting down must go on

    def _leave_bus(self) -> None:
        if self.bus is None:
            return
        if self.node is not None:
            self.bus.network.pop(self.node_id, None)
            self.node = None
        if self.sim_module is not None and self.bus.sim is not None:
            self.bus.sim.remove(self.node_id)
            self.sim_module = None
        bus, self.bus = self.bus, None
        bus.release()

    # -- SDO -----------------------------------------------------------
    def _write(self, outputs: int, what: str) -> None:
        try:
            self.node.sdo[OUTPUTS[0]][OUTPUTS[1]].raw = outputs
        except SdoCommunicationError:
            raise DeviceTimeout(self.device, f"no SDO answer {what} within {self.sdo_timeout:.1f} s") from None
        except SdoAbortedError as e:
            raise DeviceFault(self.device, f"module refused {what}: {e}") from None
        self._outputs = outputs
        if outputs == 0:
            self._confirmed = (False, False)

    def _read(self) -> int:
        try:
            return int(self.node.sdo[OUTPUTS[0]][OUTPUTS[1]].raw)
        except SdoCommunicationError:
            raise DeviceTimeout(self.device, f"no SDO answer reading the outputs back within "
                                             f"{self.sdo_timeout:.1f} s") from None
        except SdoAbortedError as e:
            raise DeviceFault(self.device, f"module refused the output read-back: {e}") from None

    # -- Lights interface ----------------------------------------------
    def set(self, light: int, on: bool) -> None:
        """Switch lamp ``light`` and read it back; DeviceFault naming the lamp if it does not follow."""
        self.require_active("set light")
        if light not in range(1, self.count + 1):
            raise CommandRefused(self.device, f"no light {light}; lights are 1..{self.count}")
        mask = 1 << self.bits[light - 1]
        outputs = (self._outputs | mask) if on else (self._outputs & ~mask)
        self._write(outputs, f"switching light {light} {'on' if on else 'off'}")
        value = self._read()
        self._confirmed = tuple(bool(value & (1 << b)) for b in self.bits)
        read_back = bool(value & mask)
        if read_back != bool(on):
            raise DeviceFault(self.device, f"light {light} did not switch {'on' if on else 'off'} "
                                           f"(reads back {'on' if read_back else 'off'})")

    def states(self) -> tuple[bool, bool]:
        self.require_active("read lights")
        value = self._read()
        return tuple(bool(value & (1 << b)) for b in self.bits)
