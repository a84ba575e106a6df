"""Getting a device back after a transient fault, before a retried step uses it again."""

from __future__ import annotations

from py_trees.common import Status

from drivers.errors import DeviceError, DeviceFault, DeviceTimeout
from drivers.lifecycle import State

from .base import Skill
from .ports import Port


class ResetMount(Skill):
    """Make sure the mount answers and has no fault, so a retried sweep can start.

    A device left in ERROR by a timeout or fault is recovered and brought up
    again; a drive in FAULT gets one fault reset; a drive that does not
    answer is asked again on every tick, up to ``timeout`` seconds on the
    executive's clock.

    A mount that was in ERROR must then answer for ``settle`` seconds in a
    row (a drive coming back may answer once and drop out again); a healthy
    one passes at once.

    - SUCCESS when the mount answers without a fault (at once, normally);
    - RUNNING while it does not answer yet, or is settling;
    - FAILURE after ``timeout``, or when the fault reset does not clear the
      fault (the device error is the feedback message).
    """

    PORTS = (
        Port("timeout", "param", float, 3.0, "seconds to wait for the mount to answer"),
        Port("settle", "param", float, 0.3, "seconds a recovered mount must keep answering"),
    )

    def setup(self, **kwargs):
        super().setup(**kwargs)
        self.mount = self.require("mount")

    def initialise(self) -> None:
        self._deadline = self.clock.now() + self.param("timeout")
        self._reset_tried = False
        self._healthy_since = None if self.mount.state is not State.ACTIVE else self.clock.now()
        self._settle = 0.0 if self._healthy_since is not None else self.param("settle")

    def update(self) -> Status:
        try:
            if self.mount.state is not State.ACTIVE:
                self._healthy_since, self._settle = None, self.param("settle")
                self.mount.bring_up()
            self.mount.poll()
        except DeviceFault:
            if self._reset_tried:
                raise
            self._reset_tried = True
            self.feedback_message = "fault: resetting the drive"
            self.mount.reset_fault()
            return Status.RUNNING
        except (DeviceTimeout, DeviceError) as e:
            if self.clock.now() >= self._deadline:
                raise
            self._healthy_since = None
            self.feedback_message = f"waiting for the mount: {e}"
            return Status.RUNNING
        now = self.clock.now()
        if self._healthy_since is None:
            self._healthy_since = now
        if now - self._healthy_since < self._settle:
            self.feedback_message = "mount answers again: settling"
            return Status.RUNNING
        self.feedback_message = "mount ready"
        return Status.SUCCESS
