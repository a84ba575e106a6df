"""A CiA 401 digital I/O module switching the table lamps, with a current sensor per lamp on its inputs.

Built from a real EDS (:class:`~.node.StrictNode`). CiA 401 as the module
implements it here:

- **Outputs**: 0x6200:n ("write output 8-bit", sub-index n = outputs
  8n-7..8n) drive the lamps as wired (``outputs``: lamp -> (sub-index, bit));
  reading 0x6200 returns what the master wrote, as the specification says: it
  is the output image, not the lamp. With an output polarity 0x6202 in the
  EDS the written bit is inverted where its polarity bit is set.
- **Inputs**: 0x6000:n ("read input 8-bit") carry the lamps' current sensors
  as wired (``sensors``: lamp -> (sub-index, bit)): set while the lamp draws
  current, i.e. really gives light (a dead bulb is switched but dark). Input
  polarity 0x6002 inverts where set. A module whose EDS has no 0x6000 has no
  sensors.
- **Loss of the master**: a heartbeat the module consumes (0x1016) missing, or
  NMT STOPPED, sets every output whose error mode bit (0x6206) is set to its
  error value (0x6207); without those objects the outputs stay as they are.
- A ``timeout`` fault of ``faults`` (the world's ``lights/timeout``) mutes the
  module.
"""

from __future__ import annotations

from .. import IO_EDS
from .node import STOPPED, StrictNode


class IoModule401Model(StrictNode):
    def __init__(self, node_id: int, lamps, clock, eds=IO_EDS, *, count: int = 2,
                 outputs: dict[int, tuple[int, int]] | None = None,
                 sensors: dict[int, tuple[int, int]] | None = None, faults=None,
                 device_type: int | None = None) -> None:
        super().__init__(node_id, eds, clock, device_type=device_type)
        self.lamps = lamps
        self.count = count
        self.outputs = outputs or {k: (1, k - 1) for k in range(1, count + 1)}
        self.sensors = (sensors or {k: (1, k - 1) for k in range(1, count + 1)}) if self.has(0x6000) else {}
        self.faults = faults

    def _polarity(self, index: int, subindex: int) -> int:
        return int(self.value(index, subindex)) if self.has(index, subindex) else 0

    def _apply_outputs(self, subindex: int) -> None:
        raw = int(self.value(0x6200, subindex)) ^ self._polarity(0x6202, subindex)
        for lamp, (sub, bit) in self.outputs.items():
            if sub == subindex:
                self.lamps.set(lamp, bool(raw >> bit & 1))

    def on_reset(self, communication_only: bool) -> None:
        if not communication_only and self.has(0x6200):
            for sub in self.object_dictionary[0x6200]:
                if sub > 0:
                    self._apply_outputs(sub)

    def on_written(self, index: int, subindex: int, value) -> None:
        if index in (0x6200, 0x6202) and subindex > 0 and self.has(0x6200, subindex):
            self._apply_outputs(subindex)

    def read_object(self, index: int, subindex: int):
        if index == 0x6000 and subindex > 0:
            bits = 0
            for lamp, (sub, bit) in self.sensors.items():
                lit = self.lamps.lit(lamp) if hasattr(self.lamps, "lit") else self.lamps.is_on(lamp)
                if sub == subindex and lit:
                    bits |= 1 << bit
            return bits ^ self._polarity(0x6002, subindex)
        return None

    def on_tick(self, now: float) -> None:
        if self.faults is not None:
            self.muted = self.faults.active("timeout")

    def on_nmt_state(self, old: int, new: int) -> None:
        if new == STOPPED:
            self._outputs_to_error_values("NMT STOPPED")

    def on_heartbeat_lost(self, node: int) -> None:
        self._outputs_to_error_values(f"heartbeat of node {node} lost")

    def _outputs_to_error_values(self, why: str) -> None:
        self.events.append({"t": self.clock.now(), "event": "communication error", "why": why})
        if not (self.has(0x6206) and self.has(0x6207)):
            return
        for sub in self.object_dictionary[0x6200]:
            if sub == 0 or not (self.has(0x6206, sub) and self.has(0x6207, sub)):
                continue
            mode, error = int(self.value(0x6206, sub)), int(self.value(0x6207, sub))
            old = int(self.value(0x6200, sub))
            new = (old & ~mode) | (error & mode)
            self.data_store.setdefault(0x6200, {})[sub] = self.object_dictionary[0x6200][sub].encode_raw(new)
            self._apply_outputs(sub)
