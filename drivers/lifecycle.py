"""A device lifecycle after ros2_control's hardware components.

::

    UNCONFIGURED --configure--> INACTIVE --activate--> ACTIVE
         ^                        ^  <--deactivate--      |
         |                        |                       | (an error in any hook
         +------recover------- ERROR <--------------------+  or a reported fault)
    any state --shutdown--> FINALIZED

Commands are accepted only while ACTIVE (:meth:`Device.require_active`).
Subclasses override the ``on_*`` hooks; a hook that raises moves the device
to ERROR and the error propagates. :meth:`Device.recover` calls ``on_error``
and, if it returns True, the device is UNCONFIGURED again and can be
configured afresh.
"""

from __future__ import annotations

import enum
from typing import ClassVar

from .clock import Clock, WallClock
from .errors import CommandRefused, DeviceError, DeviceFault


class State(enum.Enum):
    UNCONFIGURED = "unconfigured"
    INACTIVE = "inactive"
    ACTIVE = "active"
    ERROR = "error"
    FINALIZED = "finalized"


_TRANSITIONS = {
    "configure": ({State.UNCONFIGURED}, State.INACTIVE),
    "activate": ({State.INACTIVE}, State.ACTIVE),
    "deactivate": ({State.ACTIVE}, State.INACTIVE),
}


class Device:
    """Base of every driver: a name, a clock, a lifecycle state.

    ``role`` is the interface's role name (``mount``, ``lights``, ``camera``,
    ``robot``); ``name`` is this device's name in messages.
    """

    role: ClassVar[str] = "device"

    def __init__(self, name: str | None = None, clock: Clock | None = None) -> None:
        self.name = name or self.role
        self.clock: Clock = clock or WallClock()
        self.state = State.UNCONFIGURED
        self.last_error: DeviceError | None = None

    # -- lifecycle -----------------------------------------------------
    def configure(self) -> None:
        self._transition("configure", self.on_configure)

    def activate(self) -> None:
        self._transition("activate", self.on_activate)

    def deactivate(self) -> None:
        self._transition("deactivate", self.on_deactivate)

    def shutdown(self) -> None:
        """Release the device from any state: ``on_deactivate`` (if ACTIVE), then ``on_shutdown``.

        Both stages run even if the first fails, and the device is FINALIZED
        in any case (shutting down twice does nothing). A stage that failed is
        raised afterwards as one DeviceFault naming the device and every
        failed stage, so nothing on the failure path is swallowed.
        """
        if self.state is State.FINALIZED:
            return
        stages = ([("deactivate", self.on_deactivate)] if self.state is State.ACTIVE else []) + \
            [("shutdown", self.on_shutdown)]
        failed = []
        try:
            for stage, hook in stages:
                try:
                    hook()
                except Exception as e:  # the next stage still runs
                    failed.append(f"{stage} failed: {e}")
        finally:
            self.state = State.FINALIZED
        if failed:
            raise DeviceFault(self.name, "; ".join(failed))

    def recover(self) -> bool:
        """From ERROR: True (and UNCONFIGURED) if ``on_error`` could clean up."""
        if self.state is not State.ERROR:
            return self.state is not State.FINALIZED
        if self.on_error():
            self.state = State.UNCONFIGURED
            self.last_error = None
            return True
        return False

    def bring_up(self) -> None:
        """configure + activate, from UNCONFIGURED (or after a successful recover)."""
        if self.state is State.ERROR and not self.recover():
            raise self.last_error or DeviceFault(self.name, "cannot recover from error")
        if self.state is State.UNCONFIGURED:
            self.configure()
        if self.state is State.INACTIVE:
            self.activate()

    def enter_error(self, error: DeviceError) -> DeviceError:
        """Record ``error`` and move to ERROR; returns it so callers can ``raise dev.enter_error(e)``."""
        self.last_error = error
        if self.state is not State.FINALIZED:
            self.state = State.ERROR
        return error

    def health(self) -> str | None:
        """What is wrong with the device now, or None if nothing is known to be.

        The executive's safety guard (:mod:`executive.guard`) asks every
        device on every tick, whatever the tree is doing with it, so a fault
        is seen while the iron is down even if no skill uses the device then.
        It must be quick and change nothing: no command, no bus transaction
        that a skill's own poll would have to answer for (read what the
        device already reported: a heartbeat, a status word, a latched
        fault). The default knows only the lifecycle: the last error while
        in ERROR. Drivers that see more override it.
        """
        if self.state is State.ERROR:
            return str(self.last_error or f"{self.name}: in error")
        return None

    def require_active(self, command: str) -> None:
        if self.state is not State.ACTIVE:
            raise CommandRefused(self.name, f"{command} refused: device is {self.state.value}, not active")

    def _transition(self, name: str, hook) -> None:
        allowed, target = _TRANSITIONS[name]
        if self.state not in allowed:
            raise CommandRefused(self.name, f"cannot {name} from state {self.state.value}")
        try:
            hook()
        except DeviceError as e:
            raise self.enter_error(e)
        except Exception as e:  # a library error inside a hook still names the device
            raise self.enter_error(DeviceFault(self.name, f"{name} failed: {e}")) from e
        self.state = target

    # -- hooks ---------------------------------------------------------
    def on_configure(self) -> None:
        """Open connections, check the device is there. Raise DeviceUnavailable if not."""

    def on_activate(self) -> None:
        """Make the device accept commands (enable drives, start streams)."""

    def on_deactivate(self) -> None:
        """Stop motion and streams; the device stays connected."""

    def on_shutdown(self) -> None:
        """Close connections and free resources."""

    def on_error(self) -> bool:
        """Clean up after an error; True if the device can be configured again."""
        return True

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name} {self.state.value}>"
