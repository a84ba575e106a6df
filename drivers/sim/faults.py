"""The scenario's fault schedule, evaluated at the clock's now.

Each fault is active over a window of simulated time, by kind:

- ``mount/timeout``: the drives stop answering during ``[at_s, at_s + for_s)``;
- ``mount/fault``: the drives enter FAULT at ``at_s`` and stop; the fault is
  latched until :meth:`FaultSchedule.clear` succeeds, which it does once
  ``for_s`` has passed (or at once when no ``for_s`` is given: a transient
  fault that a reset clears);
- ``lights/dead``: lamp ``light`` gives no light from ``at_s`` (for ``for_s``
  or for good); it still reads back ON;
- ``camera/drop_frames``: from ``at_s`` the next ``count`` frames are lost
  (each lost frame calls :meth:`Fault.consume`);
- ``robot/estop``: the e-stop is engaged from ``at_s`` (released after
  ``for_s`` if given).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .scenario import FaultSpec


@dataclass
class Fault:
    device: str
    kind: str
    at_s: float
    for_s: float | None = None
    light: int | None = None
    count: int | None = None
    remaining: int | None = None  # frames still to drop (drop_frames)
    cleared_at: float | None = None  # when a latched fault was cleared
    first_dropped_s: float | None = None  # when the first frame was lost (drop_frames)
    log: list = field(default_factory=list)

    @property
    def until(self) -> float:
        return float("inf") if self.for_s is None else self.at_s + self.for_s

    def active_at(self, t: float) -> bool:
        if t < self.at_s:
            return False
        if self.kind == "drop_frames":
            return (self.remaining or 0) > 0
        if self.kind == "fault":  # latched until cleared
            return self.cleared_at is None
        return t < self.until

    @property
    def effective_s(self) -> float | None:
        """When the fault took effect: ``at_s``, but for lost frames the first frame lost (None: none yet, no
        frame was asked for while it lasted; until then nothing has failed)."""
        return self.first_dropped_s if self.kind == "drop_frames" else self.at_s

    def consume(self, now: float) -> bool:
        """Use up one dropped frame at ``now``; True if a frame was dropped (False once the count is spent)."""
        if not self.remaining:
            return False
        if self.first_dropped_s is None:
            self.first_dropped_s = now
        self.remaining -= 1
        return True

    def as_truth(self) -> dict:
        d = {"device": self.device, "kind": self.kind, "at_s": self.at_s, "for_s": self.for_s,
             "effective_s": self.effective_s}
        if self.light is not None:
            d["light"] = self.light
        if self.count is not None:
            d["count"] = self.count
            d["dropped"] = self.count - (self.remaining or 0)
        if self.cleared_at is not None:
            d["cleared_at"] = self.cleared_at
        return d


class FaultSchedule:
    """All the scenario's faults on one clock."""

    def __init__(self, specs: tuple[FaultSpec, ...] | list[FaultSpec], clock) -> None:
        self.clock = clock
        self.faults = [Fault(s.device, s.kind, s.at_s, s.for_s, s.light, s.count, s.count) for s in specs]

    def active(self, device: str, kind: str | None = None, light: int | None = None,
               at: float | None = None) -> Fault | None:
        """The first fault of ``device`` (and ``kind``, and for lights ``light``) active now (or ``at``), or None."""
        t = self.clock.now() if at is None else at
        for f in self.faults:
            if f.device != device or (kind is not None and f.kind != kind):
                continue
            if light is not None and f.light != light:
                continue
            if f.active_at(t):
                return f
        return None

    def clear(self, fault: Fault) -> bool:
        """Try to clear a latched drive fault now: True once its ``for_s`` has passed (or if it has none)."""
        t = self.clock.now()
        if fault.cleared_at is not None:
            return True
        if fault.for_s is None or t >= fault.until:
            fault.cleared_at = t
            return True
        return False

    def fired(self) -> list[dict]:
        t = self.clock.now()
        return [f.as_truth() for f in self.faults if f.at_s <= t]
