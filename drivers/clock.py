"""Clocks. The executive owns the clock; drivers and the simulated world read it.

``WallClock`` follows real time (hardware). ``SimClock`` only moves when it is
advanced, so a mission in simulation runs faster than real time and every
timeout, dwell and fault time is measured in simulated seconds.
"""

from __future__ import annotations

import threading
import time
from typing import Callable, Protocol


class Clock(Protocol):
    def now(self) -> float:
        """Seconds since the clock started."""

    def sleep(self, seconds: float) -> None:
        """Let ``seconds`` pass (really, or by advancing simulated time)."""


class WallClock:
    """Monotonic real time, zero at construction."""

    simulated = False

    def __init__(self) -> None:
        self._t0 = time.monotonic()

    def now(self) -> float:
        return time.monotonic() - self._t0

    def sleep(self, seconds: float) -> None:
        if seconds > 0:
            time.sleep(seconds)


class SimClock:
    """Simulated time that moves only by :meth:`advance` (or :meth:`sleep`).

    Listeners registered with :meth:`subscribe` are called with the new time
    after each advance, in registration order; the simulated world integrates
    its physics there. Thread-safe: CAN simulators read it from bus threads.
    """

    simulated = True

    def __init__(self, start: float = 0.0) -> None:
        self._t = float(start)
        self._lock = threading.RLock()
        self._listeners: list[Callable[[float], None]] = []

    def now(self) -> float:
        with self._lock:
            return self._t

    def advance(self, seconds: float) -> float:
        if seconds < 0:
            raise ValueError(f"cannot move a clock backwards ({seconds} s)")
        with self._lock:
            self._t += seconds
            t = self._t
            listeners = list(self._listeners)
        for listener in listeners:
            listener(t)
        return t

    def sleep(self, seconds: float) -> None:
        if seconds > 0:
            self.advance(seconds)

    def subscribe(self, listener: Callable[[float], None]) -> Callable[[], None]:
        """Call ``listener(t)`` after every advance; returns a function that unsubscribes."""
        with self._lock:
            self._listeners.append(listener)

        def unsubscribe() -> None:
            with self._lock:
                if listener in self._listeners:
                    self._listeners.remove(listener)

        return unsubscribe
