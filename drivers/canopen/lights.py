"""The two table lamps on a CiA 401 digital I/O module (driver type ``cia401_lights``).

Lamp ``k`` is output bit ``bits[k-1]`` of object 0x6200:``output_subindex``
("write output 8-bit"), switched by SDO. The module shares the bus with the
mount (same ``interface``/``channel``: one ``canopen.Network``).

What the driver can know about a lamp depends on the module, and the
profile says which:

- with ``feedback`` (``{subindex: 1, bits: [0, 1]}``): the lamps' current
  sensors (or any "lamp is lit" signal) on input bits of 0x6000:``subindex``
  ("read input 8-bit"); after every switch the input must follow within
  ``settle`` s (on the driver's clock), else DeviceFault naming the lamp (a
  dead bulb, an open circuit, a stuck relay). :meth:`states` reads them.
- without: the driver knows what it commanded, not what the lamps do.
  Reading 0x6200 back would not help: CiA 401 makes it the output image the
  master wrote. A dead lamp then shows only in the images (the discontinuity
  scan compares them with a dark image). :meth:`states` returns the
  commanded outputs.

Lifecycle: ``configure`` checks that the node answers (DeviceUnavailable in
``sdo_timeout`` if not) and is a CiA 401 module (or exactly the device its
EDS declares), that its EDS has the objects the profile uses, puts the
master in its heartbeat consumer list 0x1016 and makes the lamp outputs go
off if the master is lost (error mode 0x6206 / error value 0x6207), where
the module has them; ``activate`` starts it (NMT OPERATIONAL) and switches
both lamps off; ``deactivate`` switches them off; ``shutdown`` leaves the
bus. With ``simulate: true`` a simulated module (:mod:`.sim.io401`) joins the
in-process bus, bound to ``context.world.lamps`` or, without a world, to a
:class:`~.sim.mechanics.LampBank` (shared in ``context.shared["sim_lamps"]``),
its sensors wired as ``feedback`` says.
"""

from __future__ import annotations

from pathlib import Path

import canopen
from canopen.sdo import SdoAbortedError, SdoCommunicationError

from ..base import Lights
from ..cameras import LAMP_STATE_KEY
from ..errors import CommandRefused, DeviceFault, DeviceTimeout, DeviceUnavailable
from . import IO_EDS, pdo, resolve_eds_params
from .bus import acquire_bus, check_device_type
from .dictionary import EdsError, has, load_dictionary
from .params import BUS_PROPERTIES, bus_answer_timeouts, timing_problems
from .sim.params import IO_SIMULATION_SCHEMA

OUTPUTS, INPUTS, ERROR_MODE, ERROR_VALUE = 0x6200, 0x6000, 0x6206, 0x6207
_BIT = {"type": "integer", "minimum": 0, "maximum": 7}
_SUBINDEX = {"type": "integer", "minimum": 1, "maximum": 254}


class CiA401Lights(Lights):
    """Lamps 1 and 2 on the outputs of a CiA 401 module.

    Profile params: ``node_id`` (required), ``bits`` (the output bit of lamp 1
    and of lamp 2, default ``[0, 1]``) of ``output_subindex`` (1),
    ``feedback`` (see the module docstring: ``subindex``, ``bits``, ``settle``
    s; none by default), the bus params of the mount (``interface``,
    ``channel``, ``bitrate``, ``simulate``, ``eds``: default ``cia401_io``,
    ``master_node_id``, ``master_heartbeat_period``,
    ``master_heartbeat_timeout``), ``sdo_timeout`` (0.3 s) and ``simulation``
    (``eds``: the simulated module's dictionary).
    """

    PARAMS = {
        "type": "object",
        "additionalProperties": False,
        "required": ["node_id"],
        "properties": {
            **{k: v for k, v in BUS_PROPERTIES.items() if k not in ("status_timeout", "state_timeout",
                                                                     "heartbeat_period", "heartbeat_timeout")},
            "node_id": {"type": "integer", "minimum": 1, "maximum": 127},
            "bits": {"type": "array", "items": _BIT, "minItems": 2, "maxItems": 2, "uniqueItems": True},
            "output_subindex": _SUBINDEX,
            "feedback": {
                "type": "object", "additionalProperties": False, "required": ["bits"],
                "properties": {"subindex": _SUBINDEX,
                               "bits": {"type": "array", "items": _BIT, "minItems": 2, "maxItems": 2,
                                        "uniqueItems": True},
                               "settle": {"type": "number", "minimum": 0, "maximum": 5}},
            },
            "simulation": IO_SIMULATION_SCHEMA,
        },
    }

    def __init__(self, name: str, node_id: int, context, *, interface: str = "virtual", channel: str = "ironing",
                 bitrate: int | None = 1000000, eds=IO_EDS, simulate: bool = False, sdo_timeout: float | None = None,
                 bits=(0, 1), output_subindex: int = 1, feedback: dict | None = None, simulation: dict | None = None,
                 master_node_id: int = 127, master_heartbeat_period: float = 0.1,
                 master_heartbeat_timeout: float = 0.5) -> None:
        super().__init__(name, context.clock)
        sdo_timeout, _ = bus_answer_timeouts(simulate, sdo_timeout, None)
        self.node_id = node_id
        self.device = f"{name} (node {node_id})"
        self.context = context
        self.interface, self.channel, self.bitrate = interface, str(channel), bitrate
        self.eds = str(eds)
        self.simulate = simulate
        self.simulation = dict(simulation or {})
        self.sdo_timeout = sdo_timeout
        self.bits = tuple(bits)
        self.output_subindex = output_subindex
        self.feedback = dict(feedback) if feedback else None
        self.master_node_id = master_node_id
        self.master_heartbeat_period, self.master_heartbeat_timeout = master_heartbeat_period, master_heartbeat_timeout
        self.bus = None
        self.node: canopen.RemoteNode | None = None
        self.sim_module = None
        self.watches_master = False
        self._consumer_slot = None
        self._outputs = 0
        self._confirmed = (False, False)
        # cameras take the lamp state from here (drivers.cameras.LAMP_STATE_KEY)
        context.shared[LAMP_STATE_KEY] = lambda: self._confirmed

    @classmethod
    def from_params(cls, name: str, params: dict, context) -> "CiA401Lights":
        p = resolve_eds_params(params, IO_EDS, context)
        return cls(name, int(p.pop("node_id")), context, **p)

    @classmethod
    def param_problems(cls, params: dict) -> list[tuple[tuple, str]]:
        """Contradictions the schema cannot express, for drivers.profile."""
        return timing_problems(params)

    @property
    def feedback_bits(self) -> tuple[int, int] | None:
        return tuple(self.feedback["bits"]) if self.feedback else None

    # -- lifecycle -----------------------------------------------------
    def on_configure(self) -> None:
        if not Path(self.eds).is_file():
            raise DeviceUnavailable(self.device, f"EDS file {self.eds} not found")
        self.bus = acquire_bus(self.context, self.device, self.interface, self.channel, self.bitrate, self.simulate)
        try:
            on_bus = self.bus.network.nodes.keys() | (self.bus.host.devices.keys() if self.bus.host else set())
            if self.node_id in on_bus:
                raise DeviceUnavailable(self.device, f"node id {self.node_id} is used twice on the bus")
            if self.simulate:
                from .sim import add_io_module

                sensors = None
                if self.feedback:
                    sub = self.feedback.get("subindex", 1)
                    sensors = {k + 1: (sub, b) for k, b in enumerate(self.feedback["bits"])}
                outputs = {k + 1: (self.output_subindex, b) for k, b in enumerate(self.bits)}
                self.sim_module = add_io_module(self.bus.host, self.context, self.name, self.node_id,
                                                self.simulation.get("eds", self.eds), self.count, outputs, sensors)
            try:
                od = load_dictionary(self.eds, self.node_id)
            except EdsError as e:
                raise DeviceUnavailable(self.device, str(e)) from None
            self.node = canopen.RemoteNode(self.node_id, od)
            self.node.sdo.RESPONSE_TIMEOUT = self.sdo_timeout
            self.bus.network.add_node(self.node)
            self._require(OUTPUTS, self.output_subindex, "the lamp outputs")
            if self.feedback:
                self._require(INPUTS, self.feedback.get("subindex", 1), "the lamp feedback the profile names")
            self.bus.start_heartbeat(self.master_node_id, self.master_heartbeat_period)
            check_device_type(self.node, self.device, 401, "CiA 401 I/O module", self.sdo_timeout)
            self.node.nmt.state = "PRE-OPERATIONAL"
            self._watch_master()
        except BaseException:
            self._leave_bus()
            raise

    def _require(self, index: int, subindex: int, what: str) -> None:
        if not has(self.node.object_dictionary, index, subindex):
            raise DeviceFault(self.device, f"its EDS ({self.eds}) has no 0x{index:04X}:{subindex} for {what}")

    def _watch_master(self) -> None:
        od = self.node.object_dictionary
        for comm in [i for i in range(0x1400, 0x1404) if i in od] + [i for i in range(0x1800, 0x1804) if i in od]:
            self._sdo(lambda c=comm: pdo.disable(self.node.sdo, c), f"disabling the PDO 0x{comm:04X}")  # SDO only
        if 0x1016 in od:
            entries = [s for s in od[0x1016] if s > 0]
            values = {s: self._sdo(lambda s=s: self.node.sdo[0x1016][s].raw, "reading 0x1016") for s in entries}
            slot = next((s for s, v in values.items() if (v >> 16) & 0xFF == self.master_node_id), None)
            slot = slot or next((s for s, v in values.items() if not (v >> 16) & 0xFF or not v & 0xFFFF), None)
            if slot is not None:
                value = self.master_node_id << 16 | int(round(self.master_heartbeat_timeout * 1000))
                self._sdo(lambda: setattr(self.node.sdo[0x1016][slot], "raw", value), "writing 0x1016")
                self._consumer_slot, self.watches_master = slot, True
        sub = self.output_subindex
        if has(od, ERROR_MODE, sub) and has(od, ERROR_VALUE, sub):
            mask = sum(1 << b for b in self.bits)
            mode = self._sdo(lambda: self.node.sdo[ERROR_MODE][sub].raw, "reading 0x6206")
            error = self._sdo(lambda: self.node.sdo[ERROR_VALUE][sub].raw, "reading 0x6207")
            self._sdo(lambda: setattr(self.node.sdo[ERROR_MODE][sub], "raw", mode | mask), "writing 0x6206")
            self._sdo(lambda: setattr(self.node.sdo[ERROR_VALUE][sub], "raw", error & ~mask), "writing 0x6207")

    def on_activate(self) -> None:
        self.node.nmt.state = "OPERATIONAL"
        self._write(0, "switching all lamps off")

    def on_deactivate(self) -> None:
        self._write(0, "switching all lamps off")

    def on_shutdown(self) -> None:
        try:
            if self.state.value == "inactive" and self.node is not None:
                self._write(0, "switching all lamps off")
            if self.watches_master:
                self._sdo(lambda: setattr(self.node.sdo[0x1016][self._consumer_slot], "raw", 0), "writing 0x1016")
                self.watches_master = False
        finally:
            self._leave_bus()

    def on_error(self) -> bool:
        self._leave_bus()
        return True

    def _leave_bus(self) -> None:
        if self.bus is None:
            return
        if self.node is not None:
            self.bus.network.pop(self.node_id, None)
            self.node = None
        if self.sim_module is not None and self.bus.host is not None:
            self.bus.host.remove(self.node_id)
            self.sim_module = None
        bus, self.bus = self.bus, None
        bus.release()

    # -- SDO -----------------------------------------------------------
    def _sdo(self, call, what: str):
        try:
            return call()
        except SdoCommunicationError:
            raise DeviceTimeout(self.device, f"no SDO answer {what} within {self.sdo_timeout:.1f} s") from None
        except SdoAbortedError as e:
            raise DeviceFault(self.device, f"module refused {what}: {e}") from None

    def _write(self, outputs: int, what: str) -> None:
        sub = self.output_subindex
        self._sdo(lambda: setattr(self.node.sdo[OUTPUTS][sub], "raw", outputs), what)
        self._outputs = outputs
        self._confirmed = tuple(bool(outputs >> b & 1) for b in self.bits) if not self.feedback else (
            tuple(c and bool(outputs >> b & 1) for c, b in zip(self._confirmed, self.bits)))

    def _inputs(self) -> int:
        sub = self.feedback.get("subindex", 1)
        return int(self._sdo(lambda: self.node.sdo[INPUTS][sub].raw, f"reading the lamp feedback 0x6000:{sub}"))

    def _lit(self) -> tuple[bool, bool]:
        value = self._inputs()
        return tuple(bool(value >> b & 1) for b in self.feedback["bits"])

    # -- Lights interface ----------------------------------------------
    def set(self, light: int, on: bool) -> None:
        """Switch lamp ``light``; with feedback, DeviceFault naming the lamp if its input does not follow."""
        self.require_active("set light")
        if light not in range(1, self.count + 1):
            raise CommandRefused(self.device, f"no light {light}; lights are 1..{self.count}")
        mask = 1 << self.bits[light - 1]
        outputs = (self._outputs | mask) if on else (self._outputs & ~mask)
        self._write(outputs, f"switching light {light} {'on' if on else 'off'}")
        if not self.feedback:
            return
        settle = float(self.feedback.get("settle", 0.0))
        if settle > 0:
            self.clock.sleep(settle)
        lit = self._lit()
        self._confirmed = lit
        if lit[light - 1] != bool(on):
            sub, bit = self.feedback.get("subindex", 1), self.feedback["bits"][light - 1]
            raise DeviceFault(self.device, f"light {light} did not switch {'on' if on else 'off'}: its feedback "
                                           f"(input bit {bit} of 0x6000:{sub}) reads "
                                           f"{'on' if lit[light - 1] else 'off'}")

    def states(self) -> tuple[bool, bool]:
        """With feedback: the lamps as their inputs report them; without: the outputs as commanded."""
        self.require_active("read lights")
        if self.feedback:
            return self._lit()
        return tuple(bool(self._outputs >> b & 1) for b in self.bits)

