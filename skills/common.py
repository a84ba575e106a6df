"""Generic utility skills: waiting on the executive's clock, setting and counting blackboard values, logging.

They need no hardware, so trees/demo.yaml and tests run them anywhere.
"""

from __future__ import annotations

import typing

from py_trees.common import Status

from .base import Skill
from .ports import Port


class Wait(Skill):
    """Stay RUNNING for a number of seconds on the executive's clock, then SUCCESS.

    py_trees' own ``Timer`` reads the wall clock; this one reads ``self.clock``
    (simulated under ``--fast``), so a 2 s wait takes 2 simulated seconds.
    Halting it (INVALID) just forgets the start time.
    """

    PORTS = (Port("seconds", "param", float, 1.0, "how long to wait, s (>= 0)"),)

    def initialise(self) -> None:
        seconds = self.param("seconds")
        if seconds < 0:
            raise ValueError(f"seconds must be >= 0, got {seconds}")
        self._end = self.clock.now() + seconds

    def update(self) -> Status:
        remaining = self._end - self.clock.now()
        if remaining > 1e-9:
            self.feedback_message = f"{remaining:.2f} s left"
            return Status.RUNNING
        self.feedback_message = "done"
        return Status.SUCCESS


class SetValue(Skill):
    """Write a constant to a blackboard key and succeed."""

    PORTS = (
        Port("value", "param", typing.Any, doc="the value to write"),
        Port("key", "out", typing.Any, doc="where to write it"),
    )

    def update(self) -> Status:
        self.write("key", self.param("value"))
        return Status.SUCCESS


class Increment(Skill):
    """Add ``step`` to a number read from ``value`` and write the sum to ``result``; SUCCESS.

    Remap both ports to one key (``value: "{n}"``, ``result: "{n}"``) to count in place.
    """

    PORTS = (
        Port("step", "param", (int, float), 1, "what to add (may be negative)"),
        Port("value", "in", (int, float), 0, "the number to start from (0 while unset)"),
        Port("result", "out", (int, float), doc="value + step"),
    )

    def update(self) -> Status:
        total = self.read("value") + self.param("step")
        self.write("result", total)
        self.feedback_message = f"{total}"
        return Status.SUCCESS


class Log(Skill):
    """Show a message as this node's feedback and succeed (the runner prints it on the status line)."""

    PORTS = (Port("message", "param", str, doc="the text to show"),)

    def update(self) -> Status:
        self.feedback_message = self.param("message")
        return Status.SUCCESS


class Succeed(Skill):
    """SUCCESS at once, with ``message`` as feedback (a stand-in, e.g. to substitute a node in a test run)."""

    PORTS = (Port("message", "param", str, "", "the feedback message"),)

    def update(self) -> Status:
        self.feedback_message = self.param("message")
        return Status.SUCCESS


class Running(Skill):
    """RUNNING on every tick, until halted (a stand-in for a behaviour that never ends by itself)."""

    PORTS = (Port("message", "param", str, "", "the feedback message"),)

    def update(self) -> Status:
        self.feedback_message = self.param("message")
        return Status.RUNNING


class Fail(Skill):
    """FAILURE at once, with ``message`` as feedback (a placeholder for a behaviour that is not written yet)."""

    PORTS = (Port("message", "param", str, "failed on purpose", "the feedback message"),)

    def update(self) -> Status:
        self.feedback_message = self.param("message")
        return Status.FAILURE


class FailTimes(Skill):
    """FAILURE on the first ``times`` runs, SUCCESS afterwards: a stand-in for a flaky device under ``retry``.

    Each run takes ``ticks`` ticks (RUNNING in between). The count of runs lives
    in the node, not on the blackboard, and restarts with each new tree.
    """

    PORTS = (
        Port("times", "param", int, 1, "how many runs fail before one succeeds"),
        Port("ticks", "param", int, 1, "ticks per run (>= 1)"),
    )

    def setup(self, **kwargs: typing.Any) -> None:
        super().setup(**kwargs)
        self._runs = 0

    def initialise(self) -> None:
        self._runs = getattr(self, "_runs", 0) + 1
        self._left = max(1, self.param("ticks"))

    def update(self) -> Status:
        self._left -= 1
        if self._left > 0:
            self.feedback_message = f"run {self._runs}: working"
            return Status.RUNNING
        if self._runs <= self.param("times"):
            self.feedback_message = f"run {self._runs} of {self.param('times') + 1}: failed on purpose"
            return Status.FAILURE
        self.feedback_message = f"run {self._runs}: ok"
        return Status.SUCCESS
