"""An emulated Baxter behind a rosbridge v2 protocol server: the device the ``baxter_rosbridge`` driver talks to.

Not a driver: the driver connects to it over a real WebSocket as to the
robot. :func:`emulated_baxter` starts one per rig (shared through the
rig's ``context.shared``, bound to ``context.world`` if there is one) and
returns a handle with its ``port``; the last ``release()`` stops it.

- :mod:`.server`: :class:`RosbridgeServer`, the protocol (ROSBRIDGE_PROTOCOL.md);
- :mod:`.messages`: the message types it knows;
- :mod:`.robot`: :class:`EmulatedBaxter`, the robot on its ROS side.
"""

from __future__ import annotations

from .robot import EmulatedBaxter
from .server import RosbridgeServer

_KEY = "emulated_baxter"


class EmulatorHandle:
    def __init__(self, server: RosbridgeServer, robot: EmulatedBaxter, shared: dict) -> None:
        self.server, self.robot = server, robot
        self.port = server.port
        self.users = 0
        self._shared = shared

    def release(self) -> None:
        self.users -= 1
        if self.users > 0:
            return
        self._shared.pop(_KEY, None)
        self.robot.close()
        self.server.close()


def emulated_baxter(context, **robot_options) -> EmulatorHandle:
    """The rig's emulated Baxter (started on first use) behind a rosbridge server on 127.0.0.1."""
    handle = context.shared.get(_KEY)
    if handle is None:
        server = RosbridgeServer()
        robot = EmulatedBaxter(server, context.clock, context.world, **robot_options)
        handle = EmulatorHandle(server, robot, context.shared)
        context.shared[_KEY] = handle
    handle.users += 1
    return handle


__all__ = ["EmulatedBaxter", "RosbridgeServer", "EmulatorHandle", "emulated_baxter"]
