"""The planners' inputs, from a typed analysis (``perception.Analysis``) or its ``ironing-analysis/1`` file.

Inside a process the planners take the analysis object as it is (:meth:`Targets.of` reads its
attributes: no JSON round trip); ``ironing plan`` reads the file format into the same
:class:`Targets` (:meth:`Targets.from_json`, which names a bad key).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from perception.outline import ClothOutline
from perception.thresholds import Thresholds

ANALYSIS_FORMAT = "ironing-analysis/1"


class AnalysisError(ValueError):
    """An analysis that cannot be planned from; the message names the offending key."""


@dataclass(frozen=True)
class WrinkleTarget:
    """A permanent wrinkle: a segment from p0 to p1 on the table, with P(d in W), and ``height``: how far it
    stands above its sides in the scan's fused height map (m), as perception measured it
    (``perception.Wrinkle.height``, the analysis file's optional ``height``); None when the analysis carries
    none (a file written before it)."""

    p0: tuple[float, float]
    p1: tuple[float, float]
    probability: float = 1.0
    height: float | None = None

    @property
    def length(self) -> float:
        return math.hypot(self.p1[0] - self.p0[0], self.p1[1] - self.p0[1])

    @classmethod
    def from_analysis(cls, analysis: dict) -> list["WrinkleTarget"]:
        """All wrinkles of an analysis mapping (see :func:`wrinkles_from_analysis`)."""
        return wrinkles_from_analysis(analysis)

    @classmethod
    def of(cls, wrinkle) -> "WrinkleTarget":
        """From any object with ``p0``, ``p1`` and ``probability`` (a ``perception.Wrinkle``), and its
        ``height`` when it has one."""
        p0, p1 = tuple(float(v) for v in wrinkle.p0[:2]), tuple(float(v) for v in wrinkle.p1[:2])
        height = getattr(wrinkle, "height", None)
        return cls(p0, p1, float(wrinkle.probability), None if height is None else float(height))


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

    @classmethod
    def of(cls, bump) -> "BumpTarget":
        """From any object with ``center``, ``axes``, ``angle``, ``height``, ``volume`` (a ``perception.Bump``)."""
        return cls(tuple(float(v) for v in bump.center[:2]), tuple(float(v) for v in bump.axes[:2]),
                   float(bump.angle), float(bump.height), float(bump.volume))

    def mahalanobis(self, point, grow: float = 0.0) -> float:
        """Distance of ``point`` from the centre in units of the axes (each grown by ``grow`` metres)."""
        c, s = math.cos(self.angle), math.sin(self.angle)
        dx, dy = point[0] - self.center[0], point[1] - self.center[1]
        return math.hypot((c * dx + s * dy) / (self.axes[0] + grow), (-s * dx + c * dy) / (self.axes[1] + grow))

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
        height = w.get("height")
        out.append(WrinkleTarget(_xy(w["p0"], f"{where}.p0"), _xy(w["p1"], f"{where}.p1"), p,
                                 None if height is None else _num(height, f"{where}.height")))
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


def outline_exit(outline: ClothOutline, p, u) -> tuple[float, int] | None:
    """Where the ray from ``p`` (inside ``outline``) along unit ``u`` leaves it: (distance, edge index) of the
    farthest crossing (a ray may leave and re-enter a concave outline), None if it never crosses."""
    pts = np.asarray(outline.polygon, float)
    px, py, ux, uy = float(p[0]), float(p[1]), float(u[0]), float(u[1])
    best = None
    for k, (a, b) in enumerate(zip(pts, np.roll(pts, -1, axis=0))):
        ex, ey = b[0] - a[0], b[1] - a[1]
        den = ux * ey - uy * ex
        if abs(den) < 1e-12:
            continue
        t = ((a[0] - px) * ey - (a[1] - py) * ex) / den
        s = ((a[0] - px) * uy - (a[1] - py) * ux) / den
        if t > 1e-9 and -1e-9 <= s <= 1 + 1e-9 and (best is None or t > best[0]):
            best = (float(t), k)
    return best


def rectangle_outline(lo, hi) -> ClothOutline:
    """A rectangular cloth from ``lo`` to ``hi`` (its every edge seen)."""
    return ClothOutline(((lo[0], lo[1]), (hi[0], lo[1]), (hi[0], hi[1]), (lo[0], hi[1])))


@dataclass(frozen=True)
class Targets:
    """What one analysis asks for: its bumps and wrinkles (in its order), the thresholds it was made with, and
    the cloth's outline (``perception.outline.ClothOutline``: the one representation of it; None when the
    analysis gives none -- a file from before outlines -- and the planners then take the work area)."""

    bumps: tuple[BumpTarget, ...]
    wrinkles: tuple[WrinkleTarget, ...]
    thresholds: Thresholds = Thresholds()
    cloth: ClothOutline | None = None

    @classmethod
    def of(cls, analysis) -> "Targets":
        """From a typed analysis (``perception.Analysis``: attributes, no JSON) or an ``ironing-analysis/1``
        mapping (:meth:`from_json`)."""
        if isinstance(analysis, dict):
            return cls.from_json(analysis)
        return cls(tuple(BumpTarget.of(b) for b in analysis.bumps),
                   tuple(WrinkleTarget.of(w) for w in analysis.wrinkles), analysis.thresholds,
                   getattr(analysis, "cloth", None))

    @classmethod
    def from_json(cls, analysis: dict) -> "Targets":
        """From an ``ironing-analysis/1`` mapping; AnalysisError names the offending key."""
        bumps, wrinkles = bumps_from_analysis(analysis), wrinkles_from_analysis(analysis)
        try:
            thresholds = Thresholds.from_json(analysis)
        except ValueError as e:
            raise AnalysisError(str(e)) from None
        return cls(tuple(bumps), tuple(wrinkles), thresholds, _outline_from_json(analysis.get("cloth")))

    def bumps_to_pull(self) -> list[int]:
        """Indices of the bumps above the pulling threshold."""
        return [k for k, b in enumerate(self.bumps) if self.thresholds.pulls(b.height, b.volume)]

    def wrinkles_to_iron(self) -> list[int]:
        """Indices of the wrinkles at or above the ironing threshold."""
        return [k for k, w in enumerate(self.wrinkles) if self.thresholds.irons(w.probability)]


def _outline_from_json(cloth) -> ClothOutline | None:
    if cloth is None:
        return None
    if not isinstance(cloth, dict):
        raise AnalysisError("cloth: expected a mapping with outline and clipped")
    outline = cloth.get("outline")
    if not isinstance(outline, list):
        raise AnalysisError(f"cloth.outline: expected a list of [x, y], got {outline!r}")
    points = tuple(_xy(p, f"cloth.outline[{i}]") for i, p in enumerate(outline))
    clipped = cloth.get("clipped", False)
    if not isinstance(clipped, bool):
        raise AnalysisError(f"cloth.clipped: expected true or false, got {clipped!r}")
    edges = {}
    for key in ("clipped_edges", "beyond_edges"):
        edges[key] = cloth.get(key, [])
        if not isinstance(edges[key], list) or not all(isinstance(i, int) and not isinstance(i, bool)
                                                       and 0 <= i < len(points) for i in edges[key]):
            raise AnalysisError(f"cloth.{key}: expected edge indices below {len(points)}, got {edges[key]!r}")
    return ClothOutline(points, tuple(edges["clipped_edges"]), clipped, tuple(edges["beyond_edges"]))
