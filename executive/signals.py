"""SIGINT and SIGTERM at any moment of a run, and SIGUSR1's pause.

A run goes through phases (:attr:`RunSignals.phase`), and what a signal does depends on it:

``setup``
    loading, building the world and the drivers, bringing them up, setting
    the tree up. Nothing moves yet, so a signal interrupts at once
    (:class:`Interrupted`); what was brought up is shut down.
``running``
    the tick loop. The first signal asks the loop to halt after the current
    tick; a further one *while a tick runs* interrupts that tick (a skill stuck
    in a driver call). Between ticks a signal is only recorded.
``stopping``
    halting the tree, letting the iron's lift finish, shutting the drivers
    down, writing the report. Signals are counted and never interrupt: the rig
    is made safe and the report written however often the user presses Ctrl-C.
``interactive``
    a prompt (the debugger's, or the one after an e-stop): a signal
    interrupts at once, as Ctrl-C at any prompt does.

The exit code of an interrupted run is 128 + the first signal's number: 130
for SIGINT, 143 for SIGTERM. SIGUSR1 toggles a pause (the tree is not ticked,
time goes on) until the next SIGUSR1.
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager
from typing import Iterator


class Interrupted(KeyboardInterrupt):
    """A signal interrupted setup or a tick; ``signal`` is its name (SIGINT, SIGTERM)."""

    def __init__(self, name: str):
        super().__init__(name)
        self.signal = name


def exit_code_of(signal_name: str | None) -> int:
    """128 + the signal's number (130 for SIGINT, 143 for SIGTERM); 130 when no signal is known (Ctrl-C)."""
    if signal_name is None:
        return 128 + signal.SIGINT
    return 128 + int(signal.Signals[signal_name])


class RunSignals:
    """The handlers of one run (see the module doc); installed only in the main thread."""

    def __init__(self) -> None:
        self.requested: str | None = None  # the first signal's name
        self.count = 0  # every SIGINT/SIGTERM received
        self.phase = "setup"
        self.in_tick = False
        self.paused = False
        self._old: dict = {}

    def _handler(self, signum, frame) -> None:
        self.count += 1
        name = signal.Signals(signum).name
        if self.requested is None:
            self.requested = name
        if self.phase in ("setup", "interactive") or (self.phase == "running" and self.in_tick and self.count > 1):
            if self.phase != "interactive":
                self.phase = "stopping"
            raise Interrupted(self.requested)

    def _toggle_pause(self, signum, frame) -> None:
        self.paused = not self.paused

    @property
    def ignored(self) -> int:
        """Signals that came after the first without interrupting anything (said in the run's output)."""
        return max(0, self.count - 1)

    @contextmanager
    def installed(self) -> Iterator["RunSignals"]:
        if threading.current_thread() is not threading.main_thread():
            yield self
            return
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._old[sig] = signal.signal(sig, self._handler)
        self._old[signal.SIGUSR1] = signal.signal(signal.SIGUSR1, self._toggle_pause)
        try:
            yield self
        finally:
            for sig, old in self._old.items():
                signal.signal(sig, old)
