"""Surface analysis in the tree: the captured scan through perception, the result on the blackboard."""

from __future__ import annotations

from pathlib import Path

from py_trees.common import Status

from perception import analyze
from perception.config import AnalysisConfig
from perception.scan import DepthView, LightView, Scan

from .background import Background
from .base import Skill
from .ports import Port


def scan_from_frames(depth_frames, light_images, references, work_area) -> Scan:
    """A perception Scan from what the drivers captured (DepthFrame / ColorFrame lists) and the work area."""
    if len(light_images) != 2 or len(references) != 2:
        raise ValueError(f"a scan needs two light images and two references, got {len(light_images)} and "
                         f"{len(references)}")
    first = light_images[0]
    return Scan(
        depth_frames=[DepthView(f.depth, f.intrinsics.matrix(), f.T_table_camera, source=f"depth frame {i}")
                      for i, f in enumerate(depth_frames)],
        color_K=first.intrinsics.matrix(),
        T_table_color=first.T_table_camera,
        lights=[LightView(img.image, ref.image, source=f"light {i + 1} image", reference_source=f"reference {i + 1}")
                for i, (img, ref) in enumerate(zip(light_images, references))],
        work_area=tuple(work_area),
        source="captured scan",
    )


class AnalyzeSurface(Skill):
    """Analyse the captured scan (bumps, wrinkles, P = Q * R) and put the result on the blackboard.

    The whole perception pipeline (about a second of wall time) runs in one
    tick on the fast clock (no simulated time passes); in a real-time run on
    a thread of its own (:mod:`skills.background`), so the executive keeps
    ticking (and the safety guard watching) meanwhile.

    - RUNNING while the analysis runs (real time only; the feedback says for how long);
    - SUCCESS with ``analysis`` (a :class:`perception.analysis.Analysis`),
      ``clear``, and the counts of bumps to pull and wrinkles to iron;
    - FAILURE if the scan cannot be analysed (the reason is the feedback message).
    """

    PORTS = (
        Port("config", "param", str, "", "analysis config file (YAML), relative to the tree file; '' = defaults"),
        Port("depth_frames", "in", list, doc="depth frames of the curvature scan"),
        Port("light_images", "in", list, doc="images under lamp 1 and lamp 2"),
        Port("references", "in", list, doc="bare-table references under lamp 1 and lamp 2"),
        Port("analysis", "out", object, doc="the analysis"),
        Port("clear", "out", bool, doc="True when nothing is left to pull or iron"),
        Port("pull_count", "out", int, doc="bumps above the pulling threshold"),
        Port("iron_count", "out", int, doc="wrinkles at or above the ironing threshold"),
    )

    def setup(self, **kwargs):
        super().setup(**kwargs)
        path = self.param("config")
        tree_file = getattr(self, "tree_file", "")  # set by the tree builder
        base = Path(tree_file).parent if tree_file else Path(kwargs.get("tree_dir", "."))
        self._config = AnalysisConfig.from_file(base / path) if path else AnalysisConfig()
        rig = (self.drivers.extra or {}).get("rig") if self.drivers is not None else None
        self._work_area = (tuple(rig.work_area_min), tuple(rig.work_area_max)) if rig else \
            ((-0.3, -0.25), (0.3, 0.25))

    def __init__(self, name: str, **values):
        super().__init__(name, **values)
        self._analysis = Background(self, "analysis")

    def update(self) -> Status:
        if self._analysis.idle:
            scan = scan_from_frames(self.read("depth_frames"), self.read("light_images"), self.read("references"),
                                    self._work_area)
            config = self._config
            self._analysis.start(lambda: analyze(scan, config))
        if self._analysis.running:
            self.feedback_message = f"analysing the scan ({self._analysis.elapsed:.1f} s)"
            return Status.RUNNING
        result = self._analysis.take()
        pulls, irons = len(result.bumps_to_pull()), len(result.wrinkles_to_iron())
        self.write("analysis", result)
        self.write("clear", bool(result.clear))
        self.write("pull_count", pulls)
        self.write("iron_count", irons)
        self.feedback_message = (f"{len(result.bumps)} bumps ({pulls} to pull), {len(result.wrinkles)} wrinkles "
                                 f"({irons} to iron) in {result.timings.get('total', 0):.2f} s")
        return Status.SUCCESS

    def terminate(self, new_status: Status) -> None:
        self._analysis.abandon()  # halted mid-analysis: its result is not wanted


class IsClear(Skill):
    """SUCCESS when the analysis finds nothing to pull or iron, else FAILURE (a condition)."""

    PORTS = (Port("analysis", "in", object, doc="the analysis"),)

    def update(self) -> Status:
        result = self.read("analysis")
        self.feedback_message = "clear" if result.clear else "not clear"
        return Status.SUCCESS if result.clear else Status.FAILURE
