"""What must be acted on: the one rule for "a bump to pull" and "a wrinkle to iron".

The analysis (its ``clear`` flag), the planners, the mission's ``EndIteration`` and
``ironing plan`` all read these thresholds from here, so that a bump that keeps the
cloth from being clear is one the planner pulls and a wrinkle the planner irons is
one the mission counts. An analysis carries its thresholds (``AnalysisConfig``
``threshold`` / ``pull_height`` / ``pull_volume``, written into ``ironing-analysis/1``),
and everything downstream takes them from the analysis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Thresholds:
    """``iron_probability``: a wrinkle whose P = Q * R is at or above it is ironed. A bump is pulled when
    its height (m) is above ``pull_height`` or, if ``pull_volume`` (m^3) is set (> 0), its volume is above it."""

    iron_probability: float = 0.5
    pull_height: float = 0.005
    pull_volume: float = 0.0

    def __post_init__(self):
        for name in ("iron_probability", "pull_height", "pull_volume"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"threshold {name} must be a finite number, got {value!r}")
        if not 0.0 <= self.iron_probability <= 1.0:
            raise ValueError(f"threshold iron_probability {self.iron_probability} is outside [0, 1]")
        if self.pull_height <= 0 or self.pull_volume < 0:
            raise ValueError(f"thresholds pull_height {self.pull_height} m must be positive and pull_volume "
                             f"{self.pull_volume} m^3 not negative")

    def pulls(self, height: float, volume: float) -> bool:
        """Whether a bump of this height (m) and volume (m^3) must be pulled."""
        return height > self.pull_height or (self.pull_volume > 0 and volume > self.pull_volume)

    def irons(self, probability: float) -> bool:
        """Whether a wrinkle of this probability must be ironed."""
        return probability >= self.iron_probability

    def describe_pull(self) -> str:
        """The pulling rule in words, for reasons ("above 5.0 mm or 60.0 cm^3")."""
        text = f"{1000 * self.pull_height:.1f} mm"
        return text + (f" or {1e6 * self.pull_volume:.1f} cm^3" if self.pull_volume > 0 else "")

    def to_json(self) -> dict:
        """The keys ``ironing-analysis/1`` carries them under."""
        return {"threshold": float(self.iron_probability), "pull_height": float(self.pull_height),
                "pull_volume": float(self.pull_volume)}

    @classmethod
    def from_json(cls, data: dict) -> "Thresholds":
        """From an ``ironing-analysis/1`` mapping; keys it lacks keep their defaults. ValueError names a bad one."""
        keys = {"threshold": "iron_probability", "pull_height": "pull_height", "pull_volume": "pull_volume"}
        found = {}
        for key, name in keys.items():
            if key in data:
                value = data[key]
                if isinstance(value, bool) or not isinstance(value, (int, float)):
                    raise ValueError(f"{key}: expected a number, got {value!r}")
                found[name] = float(value)
        return cls(**found)
