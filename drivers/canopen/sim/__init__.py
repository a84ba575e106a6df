"""Simulated CANopen devices: strict models of a CiA 402 drive and a CiA 401 I/O module, and their bus.

They are devices, not drivers: the drivers (:mod:`drivers.canopen.mount`,
:mod:`drivers.canopen.lights`) talk to them over CAN exactly as to real ones.
A profile's ``simulate: true`` puts them on an in-process bus
(:mod:`.bus`), bound to the simulated world's mount and lamps (or, without
a world, to :class:`~.mechanics.MountMechanics` / :class:`~.mechanics.LampBank`
shared in the rig's context).

- :mod:`.node`: CiA 301 rules every simulated device holds its master to;
- :mod:`.drive402`: :class:`Drive402Model`, the CiA 402 drive;
- :mod:`.homing`: where each homing method homes;
- :mod:`.io401`: :class:`IoModule401Model`, the CiA 401 module;
- :mod:`.mechanics`: axes and lamps for use without a world.
"""

from __future__ import annotations

from pathlib import Path

from .bus import DeviceHost, InProcessBus, InProcessChannel, in_process_network
from .drive402 import Drive402Model, DriveSetup
from .homing import AxisSwitches
from .io401 import IoModule401Model
from .mechanics import LampBank, MountMechanics
from .params import DRIVE_SIMULATION_SCHEMA, IO_SIMULATION_SCHEMA

class WorldFaults:
    """The simulated world's fault schedule as one device's simulated node sees it.

    ``active(kind)``: is a ``device/kind`` fault active now; ``clear(kind)``: try
    to clear a latched one (a drive's fault reset), True if none is left. The
    world schedules faults per device (``mount``, ``lights``), so both axes of
    the mount see a ``mount/fault`` together. Without a world nothing is ever active.
    """

    def __init__(self, world, device: str) -> None:
        self.faults = getattr(world, "faults", None)
        self.device = device

    def active(self, kind: str) -> bool:
        return self.faults is not None and self.faults.active(self.device, kind) is not None

    def clear(self, kind: str) -> bool:
        if self.faults is None:
            return True
        fault = self.faults.active(self.device, kind)
        return fault is None or bool(self.faults.clear(fault))


def _drive_setup(counts_per_rad: float, simulation: dict) -> DriveSetup:
    """The drive of a profile's ``simulation:``; its encoder is absolute unless the profile says otherwise (an
    incremental one reads 0 wherever the mount stood at power-up: only a homing method makes that right)."""
    kw = {k: simulation[k] for k in ("time_base", "transition_time", "power_time") if k in simulation}
    kw["absolute_encoder"] = simulation.get("absolute_encoder", True)
    switches = simulation.get("switches")
    if switches is not None:
        defaults = AxisSwitches()
        home = switches.get("home_switch", defaults.home_switch)
        kw["switches"] = AxisSwitches(
            negative_limit=switches.get("negative_limit", defaults.negative_limit),
            positive_limit=switches.get("positive_limit", defaults.positive_limit),
            home_switch=tuple(home) if home is not None else None,
            index_period=switches.get("index_period", defaults.index_period),
            index_phase=switches.get("index_phase", defaults.index_phase))
    return DriveSetup(counts_per_rad=counts_per_rad, **kw)


def add_drives(host: DeviceHost, context, device: str, axes, eds: str | Path,
               simulation: dict | None = None) -> dict[str, Drive402Model]:
    """Simulated drives for ``axes`` ((name, node id, counts per rad) each) on ``host``, bound to the world's mount."""
    simulation = simulation or {}
    world = context.world
    mechanics = getattr(world, "mount", None)
    if mechanics is None:
        mechanics = context.shared.setdefault("sim_mount_mechanics", MountMechanics(context.clock))
    drives = {}
    for name, node_id, counts_per_rad in axes:
        drive = Drive402Model(node_id, name, mechanics, context.clock, _drive_setup(abs(counts_per_rad), simulation),
                              eds=eds, faults=WorldFaults(world, device))
        host.add(drive)
        drives[name] = drive
    return drives


def add_io_module(host: DeviceHost, context, device: str, node_id: int, eds: str | Path, count: int,
                  outputs: dict[int, tuple[int, int]], sensors: dict[int, tuple[int, int]] | None) -> IoModule401Model:
    """A simulated CiA 401 module on ``host`` switching the world's lamps (or a shared LampBank)."""
    world = context.world
    lamps = getattr(world, "lamps", None)
    if lamps is None:
        lamps = context.shared.setdefault("sim_lamps", LampBank(count))
    module = IoModule401Model(node_id, lamps, context.clock, eds=eds, count=count, outputs=outputs, sensors=sensors,
                              faults=WorldFaults(world, device))
    host.add(module)
    return module


__all__ = ["DeviceHost", "InProcessBus", "InProcessChannel", "in_process_network", "Drive402Model", "DriveSetup",
           "AxisSwitches", "IoModule401Model", "LampBank", "MountMechanics", "WorldFaults", "add_drives",
           "add_io_module", "DRIVE_SIMULATION_SCHEMA", "IO_SIMULATION_SCHEMA"]
