"""The planners' inputs, read from an analysis (``ironing-analysis/1``, spec/scan-format.md)."""

from __future__ import annotations

import math
from dataclasses import dataclass

ANALYSIS_FORMAT = "ironing-analysis/1"


class AnalysisError(ValueError):
    """An analysis that cannot be planned from; the message names the offending key."""


@dataclass(frozen=True)
class WrinkleTarget:
    """A permanent wrinkle: a segment from p0 to p1 on the table, with P(d in W)."""

    p0: tuple[float, float]
    p1: tuple[float, float]
    probability: float = 1.0

    @property
    def length(self) -> float:
        return math.hypot(self.p1[0] - self.p0[0], self.p1[1] - self.p0[1])

    @classmethod
    def from_analysis(cls, analysis: dict) -> list["WrinkleTarget"]:
        """All wrinkles of an analysis mapping (see :func:`wrinkles_from_analysis`)."""
        return wrinkles_from_analysis(analysis)


@dataclass(frozen=True)
class BumpTarget:
    """A smooth height bump: Gaussian with std ``axes`` along its principal axes, the first at ``angle``."""

    center: tuple[float, float]
    axes: tuple[float, float]
    angle: float
    height: float
    volume: float

    @classmethod
    def from_analysis(cls, analysis: dict) -> list["BumpTarget"]:
        """All bumps of an analysis mapping (see :func:`bumps_from_analysis`)."""
        return bumps_from_analysis(analysis)

    @property
    def long_axis(self) -> tuple[float, float]:
        """Unit vector of the longer principal axis (the first one on a tie)."""
        a = self.angle if self.axes[0] >= self.axes[1] else self.angle + math.pi / 2
        return (math.cos(a), math.sin(a))

    @property
    def sigma_long(self) -> float:
        return max(self.axes)

    @property
    def sigma_short(self) -> float:
        return min(self.axes)


def _xy(value, where: str) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise AnalysisError(f"{where}: expected [x, y], got {value!r}")
    return (_num(value[0], where), _num(value[1], where))


def _num(value, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise AnalysisError(f"{where}: expected a finite number, got {value!r}")
    return float(value)


def wrinkles_from_analysis(analysis: dict) -> list[WrinkleTarget]:
    """The wrinkles of an analysis mapping, in its order. Raises AnalysisError naming the key."""
    _check_format(analysis)
    out = []
    for i, w in enumerate(analysis.get("wrinkles", []) or []):
        where = f"wrinkles[{i}]"
        if not isinstance(w, dict):
            raise AnalysisError(f"{where}: expected a mapping")
        for key in ("p0", "p1", "probability"):
            if key not in w:
                raise AnalysisError(f"{where}: missing {key!r}")
        p = _num(w["probability"], f"{where}.probability")
        if not 0.0 <= p <= 1.0:
            raise AnalysisError(f"{where}.probability: {p} is not in [0, 1]")
        out.append(WrinkleTarget(_xy(w["p0"], f"{where}.p0"), _xy(w["p1"], f"{where}.p1"), p))
    return out


def bumps_from_analysis(analysis: dict) -> list[BumpTarget]:
    """The bumps of an analysis mapping, in its order. Raises AnalysisError naming the key."""
    _check_format(analysis)
    out = []
    for i, b in enumerate(analysis.get("bumps", []) or []):
        where = f"bumps[{i}]"
        if not isinstance(b, dict):
            raise AnalysisError(f"{where}: expected a mapping")
        for key in ("center", "axes", "angle", "height", "volume"):
            if key not in b:
                raise AnalysisError(f"{where}: missing {key!r}")
        axes = _xy(b["axes"], f"{where}.axes")
        if min(axes) <= 0:
            raise AnalysisError(f"{where}.axes: standard deviations must be positive, got {list(axes)}")
        out.append(BumpTarget(_xy(b["center"], f"{where}.center"), axes, _num(b["angle"], f"{where}.angle"),
                              _num(b["height"], f"{where}.height"), _num(b["volume"], f"{where}.volume")))
    return out


def _check_format(analysis) -> None:
    if not isinstance(analysis, dict):
        raise AnalysisError("analysis: expected a mapping")
    fmt = analysis.get("format")
    if fmt != ANALYSIS_FORMAT:
        raise AnalysisError(f"format: expected {ANALYSIS_FORMAT!r}, got {fmt!r}")
