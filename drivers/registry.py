"""Driver types by name, after python-can's interface registry.

A hardware profile names a driver type per role (``driver: cia402``). The
built-in types are listed below as ``"module:Class"`` strings and imported
only when used; third-party packages add types through the entry-point group
``ironing.drivers`` (``name = "package.module:Class"``).

A driver class declares:

- ``role``: the interface it implements (``mount``, ``lights``, ``camera``, ``robot``);
- ``PARAMS``: a JSON Schema (object) for its ``params`` in the profile;
- ``from_params(name, params, context) -> instance`` (a classmethod), where
  ``context`` is a :class:`DriverContext`.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any

from .clock import Clock

ENTRY_POINT_GROUP = "ironing.drivers"

BUILTIN: dict[str, str] = {
    # simulated world (drivers/sim)
    "sim_mount": "drivers.sim.drivers:SimMount",
    "sim_lights": "drivers.sim.drivers:SimLights",
    "sim_camera": "drivers.sim.drivers:SimCamera",
    "sim_baxter": "drivers.sim.drivers:SimRobot",
    # CANopen: CiA 402 mount drives, CiA 401 light module (real bus or simulated nodes)
    "cia402_mount": "drivers.canopen.mount:CiA402Mount",
    "cia401_lights": "drivers.canopen.lights:CiA401Lights",
    # cameras
    "recorded": "drivers.cameras.recorded:RecordedCamera",
    "recorded_lights": "drivers.cameras.recorded:RecordedLights",  # lamps without hardware, for playback rigs
    "azure_kinect": "drivers.cameras.azure_kinect:AzureKinectCamera",
    # Baxter through rosbridge
    "baxter_rosbridge": "drivers.baxter.rosbridge:BaxterRosbridge",
}


@dataclass
class DriverContext:
    """What a driver may need beyond its params: the clock, the simulated world, where the profile is."""

    clock: Clock
    world: Any = None  # drivers.sim world, or None on hardware
    base_dir: Path = field(default_factory=Path.cwd)  # relative paths in params resolve here
    shared: dict = field(default_factory=dict)  # objects drivers of one rig share (e.g. one CAN bus)

    def resolve(self, path: str | Path) -> Path:
        p = Path(path)
        return p if p.is_absolute() else (self.base_dir / p)


class UnknownDriver(LookupError):
    pass


def _plugin_targets() -> dict[str, str]:
    return {ep.name: ep.value for ep in entry_points(group=ENTRY_POINT_GROUP)}


def names() -> list[str]:
    return sorted(set(BUILTIN) | set(_plugin_targets()))


def driver_class(name: str) -> type:
    """The class registered under ``name``; UnknownDriver (with the known names) if there is none."""
    target = BUILTIN.get(name) or _plugin_targets().get(name)
    if target is None:
        raise UnknownDriver(f"unknown driver type {name!r}; known: {', '.join(names())}")
    module_name, _, attr = target.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as e:
        raise UnknownDriver(f"driver type {name!r} ({target}) cannot be loaded: {e}") from None
    try:
        return getattr(module, attr)
    except AttributeError:
        raise UnknownDriver(f"driver type {name!r}: {module_name} has no {attr}") from None
