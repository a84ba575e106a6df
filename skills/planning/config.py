"""Planner parameters, with their safe bounds."""

from __future__ import annotations

from dataclasses import dataclass, replace

from drivers.rig import Rig
from perception.thresholds import Thresholds

MAX_PRESS_DEPTH = 0.015  # m into the foam: deeper is refused (the foam is ~6 cm, paper)
MAX_PRESS_TIME = 10.0  # s: a hot iron never rests longer on one spot
MAX_SLIDE_SPEED = 0.30  # m/s
# s a static press rests beyond its press_time: the sole within 5 mm of the cloth on its way down, in, out and
# up (10 mm in and out at 0.05 m/s, the descent not stopping at the surface: 0.65 s measured on the default
# rig, 0.85 s when it stopped there; 1 s kept) -- what a dwell watchdog must also allow for
PRESS_REST_EXTRA = 1.0
MAX_PASSES = 2  # passes of one action over its piece (PlannerConfig.passes_for)


def press_protected(press_time: float, dwell_limit: float, lift_margin: float) -> str:
    """Why a dwell watchdog with ``dwell_limit`` / ``lift_margin`` cannot protect a press of ``press_time``
    (the watchdog would lift every such press before it ends), or ''."""
    window = dwell_limit - lift_margin
    if press_time + PRESS_REST_EXTRA > window + 1e-9:
        return (f"press_time {press_time:g} s: the iron rests about {press_time + PRESS_REST_EXTRA:g} s on one "
                f"spot, beyond the {window:g} s the dwell watchdog allows (dwell_limit {dwell_limit:g} s less "
                f"lift_margin {lift_margin:g} s); at most {max(0.0, window - PRESS_REST_EXTRA):g} s")
    return ""


@dataclass(frozen=True)
class PlannerConfig:
    """What the planners need to know beyond the targets.

    ``iron_length`` / ``iron_width`` default to the rig's iron (use
    :meth:`for_rig`). ``static_fraction`` (0.7) and ``split_factor`` (2.0) are
    the paper's rules. ``thresholds`` say which wrinkles are ironed and which
    bumps pulled: the analysis' own (:meth:`for_analysis`), the one rule of
    :mod:`perception.thresholds`. ``reach_step`` is the spacing of the
    reachability checks along a slide. ``keep_out_sigmas`` / ``keep_out_margin``:
    the sole never comes within that many of a bump's sigmas (each grown by the
    margin) of its centre (ironing a bump creases it). ``pull_cone_deg``: pull
    directions tried on each side of a bump's short axis; ``iron_arm_pulls``: the
    iron arm may set the iron on the rig's rest and pull. ``iron_tries``: a wrinkle still seen
    where it was ironed in that many earlier iterations is left (check ``tried``), not ironed again.
    ``repass_height`` / ``repass_slide_height``: a wrinkle whose standing height in the scan's fused height map
    (``WrinkleTarget.height``, measured by perception's own rule) is at least this (m) is pressed with two
    passes in one contact (held twice as long) / slid there and back: what one pass leaves of a tall wrinkle
    is seen by the next scan and costs a whole iteration (docs/control.md); 0 turns either off.
    """

    iron_length: float = 0.24
    iron_width: float = 0.13
    press_depth: float = 0.010
    press_time: float = 1.0
    slide_speed: float = 0.10
    static_fraction: float = 0.7
    split_factor: float = 2.0
    thresholds: Thresholds = Thresholds()
    max_pull: float = 0.08
    grasp_inset: float = 0.02
    reach_step: float = 0.05
    slide_overrun: float | None = None
    pull_overshoot: float = 1.25
    pull_extra: float = 0.005  # m beyond the excess at least: a scan underestimates a sharp bump's (docs/control.md)
    merge_lateral: float = 0.015
    merge_gap: float = 0.02
    merge_angle_deg: float = 15.0
    keep_out_sigmas: float = 2.0
    keep_out_margin: float = 0.01
    pull_cone_deg: tuple[float, ...] = (20.0, 40.0)
    iron_arm_pulls: bool = True
    iron_tries: int = 2
    repass_height: float = 0.0
    repass_slide_height: float = 0.0

    def __post_init__(self):
        problems = []
        if not 0.0 < self.press_depth <= MAX_PRESS_DEPTH:
            problems.append(f"press_depth {self.press_depth} m is outside (0, {MAX_PRESS_DEPTH}]")
        if not 0.0 <= self.press_time <= MAX_PRESS_TIME:
            problems.append(f"press_time {self.press_time} s is outside [0, {MAX_PRESS_TIME}]")
        if not 0.0 < self.slide_speed <= MAX_SLIDE_SPEED:
            problems.append(f"slide_speed {self.slide_speed} m/s is outside (0, {MAX_SLIDE_SPEED}]")
        for name in ("iron_length", "iron_width", "split_factor", "max_pull", "reach_step"):
            if not getattr(self, name) > 0:
                problems.append(f"{name} must be positive, got {getattr(self, name)}")
        if not isinstance(self.thresholds, Thresholds):
            problems.append(f"thresholds must be a perception.thresholds.Thresholds, got {self.thresholds!r}")
        if not (0.0 < self.keep_out_sigmas <= 5.0 and 0.0 <= self.keep_out_margin <= 0.05):
            problems.append(f"keep_out_sigmas {self.keep_out_sigmas} / keep_out_margin {self.keep_out_margin} m "
                            "are outside (0, 5] / [0, 0.05]")
        if not all(0.0 < c < 90.0 for c in self.pull_cone_deg):
            problems.append(f"pull_cone_deg {self.pull_cone_deg}: each must be in (0, 90) deg")
        if not 0.0 < self.static_fraction <= 1.0:
            problems.append(f"static_fraction {self.static_fraction} is outside (0, 1]")
        if self.slide_overrun is not None and not 0.0 <= self.slide_overrun <= self.iron_length:
            problems.append(f"slide_overrun {self.slide_overrun} m is outside [0, iron_length {self.iron_length}]")
        if not 1.0 <= self.pull_overshoot <= 3.0:
            problems.append(f"pull_overshoot {self.pull_overshoot} is outside [1, 3]")
        if not 0.0 <= self.pull_extra <= 0.03:
            problems.append(f"pull_extra {self.pull_extra} m is outside [0, 0.03]")
        if not (0.0 <= self.merge_lateral <= 0.05 and 0.0 <= self.merge_gap <= 0.1
                and 0.0 <= self.merge_angle_deg <= 45.0):
            problems.append(f"merge_lateral {self.merge_lateral} m / merge_gap {self.merge_gap} m / merge_angle_deg "
                            f"{self.merge_angle_deg} are outside [0, 0.05] / [0, 0.1] / [0, 45]")
        if isinstance(self.iron_tries, bool) or not isinstance(self.iron_tries, int) or not 1 <= self.iron_tries <= 10:
            problems.append(f"iron_tries {self.iron_tries!r} must be a whole number in [1, 10]")
        if not (0.0 <= self.repass_height <= 0.02 and 0.0 <= self.repass_slide_height <= 0.02):
            problems.append(f"repass_height {self.repass_height} m / repass_slide_height {self.repass_slide_height} m "
                            "are outside [0, 0.02]")
        elif self.repass_height > 0 and self.press_time * MAX_PASSES > MAX_PRESS_TIME:
            problems.append(f"press_time {self.press_time} s: {MAX_PASSES} passes hold {MAX_PASSES * self.press_time:g} s, "
                            f"beyond {MAX_PRESS_TIME:g} s (repass_height {self.repass_height} m)")
        if problems:
            raise ValueError("planner config: " + "; ".join(problems))

    @property
    def overrun(self) -> float:
        """How far a slide runs past each end of its wrinkle (m): ``slide_overrun`` or half the iron."""
        return 0.5 * self.iron_length if self.slide_overrun is None else float(self.slide_overrun)

    def passes_for(self, kind: str, height: float | None) -> int:
        """How many passes an action of ``kind`` ("static" or "slide") makes over a wrinkle of measured standing
        ``height`` (m; None: not measured, one pass): two at or above ``repass_height`` (a press) or
        ``repass_slide_height`` (a slide), when set; else one."""
        limit = self.repass_slide_height if kind == "slide" else self.repass_height
        if limit > 0 and height is not None and height >= limit:
            return MAX_PASSES
        return 1

    @property
    def longest_press(self) -> float:
        """The longest a static press of this config holds at depth (s): every pass of it."""
        return self.press_time * (MAX_PASSES if self.repass_height > 0 else 1)

    def pull_distance(self, excess: float) -> float:
        """How far to pull a bump of this excess length (m): with the overshoot, at most ``max_pull``."""
        return float(min(self.max_pull, max(self.pull_overshoot * excess, excess + self.pull_extra)))

    def pulls(self, height: float, volume: float) -> bool:
        """Whether a bump of this height (m) and volume (m^3) is above the pulling threshold."""
        return self.thresholds.pulls(height, volume)

    @classmethod
    def for_rig(cls, rig: Rig, **overrides) -> "PlannerConfig":
        """Defaults with the rig's iron dimensions, then ``overrides`` (validated)."""
        return replace(cls(iron_length=rig.iron.length, iron_width=rig.iron.width), **overrides)

    @classmethod
    def for_analysis(cls, analysis, rig: Rig, **overrides) -> "PlannerConfig":
        """:meth:`for_rig` with the analysis' thresholds (a typed analysis, its mapping or its Targets)."""
        from .targets import Targets

        targets = analysis if isinstance(analysis, Targets) else Targets.of(analysis)
        return cls.for_rig(rig, **{"thresholds": targets.thresholds, **overrides})
