"""Recording what the sensors saw: the scan directory of spec/scan-format.md, for offline debugging."""

from __future__ import annotations

from pathlib import Path

from py_trees.common import Status

from drivers.scanfile import write_scan

from .base import Skill
from .ports import Port
from .resources import rig_of


class RecordScan(Skill):
    """Write the captured scan as a scan directory (``ironing analyze DIR`` reads it back).

    With ``directory`` empty it does nothing. Each call writes
    ``<directory>/scan-<NNN>`` (NNN = ``iteration``).

    - SUCCESS when written (or when disabled), with ``scan_dir`` set;
    - FAILURE if the directory cannot be written (the path is in the message).
    """

    PORTS = (
        Port("directory", "param", str, "", "where to write scans; '' = do not record"),
        Port("iteration", "in", int, 0, "number used in the directory name"),
        Port("depth_frames", "in", list, doc="depth frames"),
        Port("light_images", "in", list, doc="images under lamp 1 and lamp 2"),
        Port("references", "in", list, doc="bare-table references"),
        Port("scan_dir", "out", str, doc="the directory written ('' when disabled)"),
    )

    def update(self) -> Status:
        base = self.param("directory")
        if not base:
            self.write("scan_dir", "")
            return Status.SUCCESS
        out = Path(base) / f"scan-{int(self.read('iteration') or 0):03d}"
        images, refs = self.read("light_images"), self.read("references")
        rig = rig_of(self.drivers)
        write_scan(out, depth_frames=self.read("depth_frames"), color_intrinsics=images[0].intrinsics,
                   T_table_color=images[0].T_table_camera,
                   lights=[(img.image, ref.image, None) for img, ref in zip(images, refs)],
                   work_area=(rig.work_area_min, rig.work_area_max))
        self.write("scan_dir", str(out))
        self.feedback_message = f"written to {out}"
        return Status.SUCCESS
