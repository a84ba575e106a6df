"""Thresholds and tunables of the analysis, with ``AnalysisConfig.from_file`` for ``ironing analyze --config``.

A config file is YAML (or JSON) mapping any of the field names below to a number; unknown keys and values
of the wrong type or range are rejected with a one-line ConfigFileError naming the file, line and key.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

from .errors import ConfigFileError
from .thresholds import Thresholds
from .yamldoc import YamlDoc


@dataclass
class AnalysisConfig:
    """What the analysis uses; defaults are the shipped behaviour.

    - ``threshold``: the ironing threshold on P = Q * R (a wrinkle at or above it is ironed).
    - ``pull_height`` / ``pull_volume``: a bump needs pulling when its height is above ``pull_height`` (m) or,
      if ``pull_volume`` is set (m^3, > 0), its volume is above it. ``clear`` is false while one does.
    - ``cell``: height-map cell (m, 1-2 mm); ``voxel``: TSDF voxel (m).
    - ``bump_scale``, ``bump_min_height``, ``bump_min_curvedness``, ``bump_min_volume``: see
      :class:`perception.bumps.BumpParams`.
    - ``wrinkle_pixel``: S above which a cell is a wrinkle pixel for the Hough transform;
      ``min_wrinkle_length`` (m) shorter segments are dropped; ``boundary_band`` (m): segments mostly this
      close to a seen edge of the cloth's outline and parallel to it (within 20 degrees), over a surface that
      does not stand ``min_ridge_height`` above its sides, are the edge, not wrinkles (1 cm: the outline lies
      within about 2 mm of the true edge, the edge's own shading within about 5 mm of it; the edge's shadow
      on the table lies off the cloth mask, and so do segments along it). A wrinkle that stands up is kept
      however close to the edge it runs (the 2 cm band around the mask used before dropped the 1.4 mm
      wrinkle 1 cm inside the edge of ``ironing sim random 4``).
    - ``band_close`` (m): the score map is closed across this width before the Hough transform (both edges
      of a wide fold become one band; see :func:`perception.analysis.close_bands`).
    - ``max_shadow_step``: a segment whose two sides differ by more than this in the median of
      ``log I'_1 - log I'_2`` is the edge of a cast shadow (0.5: one side 40% darker under one light only);
      see :func:`perception.analysis.shadow_step`, unless the fused surface along it stands
      ``min_ridge_height`` (m) above both sides: then it is a wrinkle casting its own shadow.
    - ``min_standing`` (m): a segment away from every bump (Q above 0.5 all along it) over a surface that
      does not stand this far above both of its sides (:func:`perception.analysis.standing_height` on the
      height blurred at 2 mm, the crest sought within 4.5 mm of the segment) is printed or woven albedo, not
      a wrinkle, and is dropped
      before the suppression (so it cannot suppress the wrinkle beside it); 0 turns the test off. Segments
      near a bump are kept for Q, which holds a fold riding on the bump off the iron.
    - ``q_mode``: "worst" (Q is the minimum over the segment's points: a segment touching a bump is
      suppressed) or "mean" (Q averaged over its points). Worst case is the default: ironing a bump makes new
      wrinkles, so one end on a bump is enough to hold off.
    - ``bump_reach``: Q(d | k) is the bump's Gaussian with its axes scaled by this factor. The fused bump's
      axes are the standard deviations of its height profile; a fold riding on the bump's flank at 1-1.5
      sigma must still be held off (1.0 let such folds through at P ~ 0.45 on the simulator's scenes), while
      a permanent wrinkle 3 sigma away keeps Q > 0.86.
    - ``standing_sigmas``: a cell's wrinkle score is the larger of the classifier's S and the height
      evidence of :func:`perception.standing.height_score` (what stands above a 2 cm disc rolled under the
      fused surface, scored from this many robust sigmas of the scan's own noise above its median); 0 turns
      the height evidence off.
    - ``stride``: classify every stride-th candidate cell in each direction (1 = all candidates; 2, the
      default, measured in ``bench/perception.py``: same F1 within noise at about a third of the time);
      ``model``: classifier file
      ("" = the shipped one).
    """

    threshold: float = 0.5
    pull_height: float = 0.005
    pull_volume: float = 0.0
    cell: float = 0.0015
    voxel: float = 0.004
    bump_scale: float = 0.008
    bump_min_height: float = 0.003
    bump_min_curvedness: float = 2.0
    bump_min_volume: float = 1.0e-5
    wrinkle_pixel: float = 0.5
    min_wrinkle_length: float = 0.03
    boundary_band: float = 0.01
    band_close: float = 0.012
    max_shadow_step: float = 0.5
    min_ridge_height: float = 0.0005
    min_standing: float = 0.0002
    q_mode: str = "worst"
    bump_reach: float = 1.5
    standing_sigmas: float = 4.5
    stride: int = 2
    model: str = ""

    def __post_init__(self):
        problems = self.problems()
        if problems:
            key, msg = problems[0]
            raise ConfigFileError("<AnalysisConfig>", f"{key}: {msg}")

    @property
    def thresholds(self) -> Thresholds:
        """``threshold`` / ``pull_height`` / ``pull_volume`` as the one acting rule (:mod:`perception.thresholds`)."""
        return Thresholds(self.threshold, self.pull_height, self.pull_volume)

    def problems(self) -> list[tuple[str, str]]:
        out = []
        if not 0.0 <= self.threshold <= 1.0:
            out.append(("threshold", f"must be in [0, 1], got {self.threshold}"))
        if self.band_close < 0:
            out.append(("band_close", f"must not be negative, got {self.band_close}"))
        if self.standing_sigmas < 0:
            out.append(("standing_sigmas", f"must not be negative, got {self.standing_sigmas}"))
        if self.min_standing < 0:
            out.append(("min_standing", f"must not be negative, got {self.min_standing}"))
        for k in ("pull_height", "bump_reach", "bump_scale", "bump_min_height", "min_wrinkle_length", "boundary_band"):
            if getattr(self, k) <= 0:
                out.append((k, f"must be positive, got {getattr(self, k)}"))
        if not 0.0005 <= self.cell <= 0.005:
            out.append(("cell", f"must be in [0.0005, 0.005] m, got {self.cell}"))
        if not 0.001 <= self.voxel <= 0.02:
            out.append(("voxel", f"must be in [0.001, 0.02] m, got {self.voxel}"))
        if self.pull_volume < 0 or self.bump_min_volume < 0 or self.bump_min_curvedness < 0:
            out.append(("pull_volume", "volumes and curvedness must not be negative"))
        if not 0.0 < self.wrinkle_pixel < 1.0:
            out.append(("wrinkle_pixel", f"must be in (0, 1), got {self.wrinkle_pixel}"))
        if self.q_mode not in ("worst", "mean"):
            out.append(("q_mode", f"must be 'worst' or 'mean', got {self.q_mode!r}"))
        if not isinstance(self.stride, int) or not 1 <= self.stride <= 8:
            out.append(("stride", f"must be an integer in [1, 8], got {self.stride!r}"))
        return out

    @classmethod
    def from_file(cls, path: str | Path) -> "AnalysisConfig":
        """Read a YAML/JSON mapping of field names to values; raises ConfigFileError naming file:line."""
        p = Path(path)
        doc = YamlDoc(p, ConfigFileError, "config file missing")
        data = doc.data
        if data is None:
            return cls()
        if not isinstance(data, dict):
            raise ConfigFileError(p, "expected a mapping of setting names to values")
        lines = {key: doc.marks[(key,)] for key in data}
        fields = {f.name: f for f in dataclasses.fields(cls)}
        kwargs = {}
        for key, value in data.items():
            where = f"{p}:{lines[str(key)][0]}:{lines[str(key)][1]}" if str(key) in lines else str(p)
            if key not in fields:
                raise ConfigFileError(where, f"{key}: unknown setting (known: {', '.join(sorted(fields))})")
            ftype = type(fields[key].default)
            if ftype is float and isinstance(value, int) and not isinstance(value, bool):
                value = float(value)
            if not isinstance(value, ftype) or isinstance(value, bool):
                raise ConfigFileError(where, f"{key}: expected {ftype.__name__}, got {value!r}")
            kwargs[key] = value
        cfg = object.__new__(cls)
        for f in dataclasses.fields(cls):
            setattr(cfg, f.name, kwargs.get(f.name, f.default))
        for key, msg in cfg.problems():
            line = lines.get(key)
            raise ConfigFileError(f"{p}:{line[0]}:{line[1]}" if line else p, f"{key}: {msg}")
        return cfg
