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

    - SUCCESS as soon as the mount answers without a fault (at once, normally);
    - RUNNING while it does not answer yet;
    - FAILURE after ``timeout``, or when the fault reset does not clear the
      fault (the device error is the feedback message).
    """

    PORTS = (Port("timeout", "param", float, 3.0, "seconds to wait for the mount to answer"),)

    def setup(self, **kwargs):
        super().setup(**kwargs)
        self.mount = self.require("mount")

    def initialise(self) -> None:
        self._deadline = self.clock.now() + self.param("timeout")
        self._reset_tried = False

    def update(self) -> Status:
        try:
            if self.mount.state is not State.ACTIVE:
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
            self.feedback_message = f"waiting for the mount: {e}"
            return Status.RUNNING
        self.feedback_message = "mount ready"
        return Status.SUCCESS
