"""A simulated CiA 401 digital-output module switching the table lamps.

Output bit ``k`` of object 0x6200:01 switches lamp ``k + 1``. Writing the
object switches the lamps of ``lamps`` (the world's, or a
:class:`~.mechanics.LampBank`); reading it returns what the lamps really do,
so a lamp that does not follow its output (burnt bulb, stuck relay) shows up
in the read-back. A ``timeout`` fault of ``faults`` (see
:class:`~.sim_node.NoFaults`) mutes the node.
"""

from __future__ import annotations

from . import IO_EDS
from .mechanics import Lamps
from .sim_node import NoFaults, SimulatedNode


class SimulatedOutputModule(SimulatedNode):
    def __init__(self, node_id: int, lamps: Lamps, clock, count: int = 2, eds=IO_EDS,
                 faults=None) -> None:
        super().__init__(node_id, eds, clock)
        self.lamps = lamps
        self.count = count
        self.faults = faults or NoFaults()
        self.add_read_callback(self._on_read)

    def on_tick(self, now: float) -> None:
        self.muted = self.faults.active("timeout")

    def on_object_written(self, index: int, subindex: int, value) -> None:
        if index == 0x6200 and subindex == 1:
            for k in range(self.count):
                self.lamps.set(k + 1, bool(int(value) >> k & 1))

    def _on_read(self, index, subindex, od):
        if index == 0x6200 and subindex == 1:
            return sum(1 << k for k in range(self.count) if self.lamps.is_on(k + 1))
        return None
