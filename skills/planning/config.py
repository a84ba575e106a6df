"""Planner parameters, with their safe bounds."""

from __future__ import annotations

from dataclasses import dataclass, replace

from drivers.rig import Rig

MAX_PRESS_DEPTH = 0.015  # m into the foam: deeper is refused (the foam is ~6 cm, paper)
MAX_PRESS_TIME = 10.0  # s: a hot iron never rests longer on one spot
MAX_SLIDE_SPEED = 0.30  # m/s


@dataclass(frozen=True)
class PlannerConfig:
    """What the planners need to know beyond the targets.

    ``iron_length`` / ``iron_width`` default to the rig's iron (use
    :meth:`for_rig`). ``static_fraction`` (0.7) and ``split_factor`` (2.0) are
    the paper's rules. ``iron_threshold`` is the probability a wrinkle needs
    to be ironed; a bump is pulled when its height is above ``pull_min_height``
    or, if ``pull_min_volume`` is set (> 0), its volume is above it -- the
    same rule as the analysis' ``clear`` flag (``perception.AnalysisConfig``
    ``pull_height`` / ``pull_volume``), so that a bump that keeps the cloth
    from being clear is one the planner pulls. ``reach_step`` is the spacing of
    the reachability checks along a slide.
    """

    iron_length: float = 0.24
    iron_width: float = 0.13
    press_depth: float = 0.010
    press_time: float = 1.0
    slide_speed: float = 0.10
    lift_height: float = 0.05
    static_fraction: float = 0.7
    split_factor: float = 2.0
    iron_threshold: float = 0.5
    pull_min_height: float = 0.005
    pull_min_volume: float = 0.0
    max_pull: float = 0.08
    grasp_inset: float = 0.02
    reach_step: float = 0.05
    slide_overrun: float | None = None
    pull_overshoot: float = 1.25
    pull_extra: float = 0.002
    merge_lateral: float = 0.015
    merge_gap: float = 0.02
    merge_angle_deg: float = 15.0

    def __post_init__(self):
        problems = []
        if not 0.0 < self.press_depth <= MAX_PRESS_DEPTH:
            problems.append(f"press_depth {self.press_depth} m is outside (0, {MAX_PRESS_DEPTH}]")
        if not 0.0 <= self.press_time <= MAX_PRESS_TIME:
            problems.append(f"press_time {self.press_time} s is outside [0, {MAX_PRESS_TIME}]")
        if not 0.0 < self.slide_speed <= MAX_SLIDE_SPEED:
            problems.append(f"slide_speed {self.slide_speed} m/s is outside (0, {MAX_SLIDE_SPEED}]")
        for name in ("iron_length", "iron_width", "lift_height", "split_factor", "max_pull", "reach_step"):
            if not getattr(self, name) > 0:
                problems.append(f"{name} must be positive, got {getattr(self, name)}")
        if self.pull_min_volume < 0 or self.pull_min_height < 0:
            problems.append("pull_min_height / pull_min_volume must not be negative")
        if not 0.0 <= self.iron_threshold <= 1.0:
            problems.append(f"iron_threshold {self.iron_threshold} is outside [0, 1]")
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
        if problems:
            raise ValueError("planner config: " + "; ".join(problems))

    @property
    def overrun(self) -> float:
        """How far a slide runs past each end of its wrinkle (m): ``slide_overrun`` or half the iron."""
        return 0.5 * self.iron_length if self.slide_overrun is None else float(self.slide_overrun)

    def pull_distance(self, excess: float) -> float:
        """How far to pull a bump of this excess length (m): with the overshoot, at most ``max_pull``."""
        return float(min(self.max_pull, max(self.pull_overshoot * excess, excess + self.pull_extra)))

    def pulls(self, height: float, volume: float) -> bool:
        """Whether a bump of this height (m) and volume (m^3) is above the pulling threshold."""
        return height > self.pull_min_height or (self.pull_min_volume > 0 and volume > self.pull_min_volume)

    @classmethod
    def for_rig(cls, rig: Rig, **overrides) -> "PlannerConfig":
        """Defaults with the rig's iron dimensions, then ``overrides`` (validated)."""
        return replace(cls(iron_length=rig.iron.length, iron_width=rig.iron.width), **overrides)

    @classmethod
    def for_analysis(cls, analysis: dict, rig: Rig, **overrides) -> "PlannerConfig":
        """:meth:`for_rig` with the analysis' ironing ``threshold`` and ``pull_height`` (when present)."""
        found = {}
        if isinstance(analysis.get("threshold"), (int, float)) and not isinstance(analysis["threshold"], bool):
            found["iron_threshold"] = float(analysis["threshold"])
        if isinstance(analysis.get("pull_height"), (int, float)) and not isinstance(analysis["pull_height"], bool):
            found["pull_min_height"] = float(analysis["pull_height"])
        found.update(overrides)
        return cls.for_rig(rig, **found)
