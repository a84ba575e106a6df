"""CANopen drivers: CiA 402 mount drives and a CiA 401 lamp module, from the devices' own EDS files.

The drivers talk to the bus through the ``canopen`` library (SDO, NMT,
heartbeat, SYNC, EMCY) and map their PDOs themselves (:mod:`.pdo`). The same
code drives real devices on a python-can interface and the simulated devices
of :mod:`.sim` (strict models of a CiA 402 drive and a CiA 401 module built
from an EDS) on an in-process bus. The EDS files the package ships are in
``eds/`` (:func:`eds_path`); docs/hardware.md says what the drivers need
from a device and how to bring up a new one from its EDS.

- :mod:`.mount`: ``CiA402Mount`` (driver type ``cia402_mount``);
  :mod:`.axis`: the master side of one drive (``Axis402``); :mod:`.units`:
  its factor group;
- :mod:`.lights`: ``CiA401Lights`` (driver type ``cia401_lights``);
- :mod:`.bus`: one bus shared by the drivers of a rig, the master's heartbeat;
- :mod:`.dictionary`: reading an EDS; :mod:`.params`: profile parameters;
- :mod:`.sim`: the simulated devices (not drivers).
"""

from __future__ import annotations

import logging
from pathlib import Path

# The library logs SDO aborts and timeouts itself; the drivers raise them as one-line errors
# naming the device. Without this, Python's last-resort handler would print each a second time
# to stderr when the application has not configured logging (an application that has still sees them).
logging.getLogger("canopen").addHandler(logging.NullHandler())

EDS_DIR = Path(__file__).resolve().parent / "eds"
DRIVE_EDS = EDS_DIR / "cia402_servo.eds"
IO_EDS = EDS_DIR / "cia401_io.eds"


def eds_path(name_or_path: str | None, default: Path) -> Path:
    """The EDS to use: ``default`` for None, a shipped file by bare name (``cia402_servo``), else the path itself."""
    if not name_or_path:
        return default
    shipped = EDS_DIR / (name_or_path if name_or_path.endswith(".eds") else f"{name_or_path}.eds")
    if "/" not in name_or_path and shipped.exists():
        return shipped
    return Path(name_or_path)


def resolve_eds_params(params: dict, default: Path, context) -> dict:
    """``params`` with ``eds`` (and ``simulation.eds``) as paths: a shipped EDS by name, else profile-relative."""
    def resolve(name_or_path) -> str:
        eds = eds_path(name_or_path, default)
        return str(eds if eds.is_absolute() else context.resolve(eds))

    p = dict(params)
    p["eds"] = resolve(p.pop("eds", None))
    if "eds" in (p.get("simulation") or {}):
        p["simulation"] = dict(p["simulation"], eds=resolve(p["simulation"]["eds"]))
    return p
