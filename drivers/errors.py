"""Errors raised by drivers. Every one names the device it comes from."""

from __future__ import annotations


class DeviceError(Exception):
    """A device could not do what was asked. ``device`` names it (e.g. ``mount/pan (node 11)``)."""

    def __init__(self, device: str, message: str):
        self.device = device
        self.message = message
        super().__init__(f"{device}: {message}")


class DeviceTimeout(DeviceError):
    """The device did not answer, or did not finish, within the allowed time."""


class DeviceFault(DeviceError):
    """The device reports a fault (a drive in FAULT, an e-stop, a dead lamp)."""


class DeviceUnavailable(DeviceError):
    """The device, its SDK or its connection is missing."""


class CommandRefused(DeviceError):
    """A command was refused before it was sent: wrong lifecycle state, or it breaks a limit.

    Commands are refused with a reason, never clipped.
    """


class ShutdownError(DeviceError):
    """Shutting the drivers down failed on one or more devices.

    ``errors`` holds (device name, exception) for each; the message lists them all.
    """

    def __init__(self, errors: list[tuple[str, Exception]]):
        self.errors = list(errors)
        names = ", ".join(name for name, _ in self.errors)
        super().__init__(names, "; ".join(str(e) for _, e in self.errors))

    def __str__(self) -> str:
        return "shutdown failed: " + self.message
