"""CANopen drivers: CiA 402 mount drives and a CiA 401 lamp module.

The drivers talk to the bus through the ``canopen`` library (SDO, PDO, NMT,
heartbeat, SYNC); the same code drives real nodes on a real interface and
simulated nodes on python-can's in-process ``virtual`` interface. The EDS
files the package ships are in ``eds/`` (:func:`eds_path`).

- :mod:`.mount`: ``CiA402Mount`` (driver type ``cia402_mount``);
  :mod:`.axis`: the master side of one drive (``Axis402``);
- :mod:`.lights`: ``CiA401Lights`` (driver type ``cia401_lights``);
- :mod:`.bus`: one bus shared by the drivers of a rig, and the simulated bus;
- :mod:`.sim_node`, :mod:`.sim_drive`, :mod:`.sim_io`: simulated nodes
  (``SimulatedDrive402``, ``SimulatedOutputModule``) built from the same EDS;
- :mod:`.mechanics`: the axis/lamp protocols the simulated nodes act on
  (the world's ``mount`` and ``lamps``) and stand-ins for use without a world.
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
