"""The simulated world and the simulated drivers that view it. Never imports perception.

Entry points:

- :func:`load_scenario` / :func:`parse_scenario` / :func:`random_scenario` -> :class:`Scenario`;
- :func:`make_world` -> :class:`~drivers.sim.world.World` (the one cloth, mount, lamps, robot and
  fault schedule that the drivers in :mod:`drivers.sim.drivers` view);
- :func:`render_scan`: a recorded scan of a scenario plus ``truth.json``.

docs/simulation.md describes the physics rules.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from .scan import cloth_truth, render_scan
from .scenario import Scenario, load_scenario, parse_scenario, random_scenario, validate_dict

if TYPE_CHECKING:  # pragma: no cover
    from ..clock import SimClock
    from ..rig import Rig
    from .world import World


def make_world(scenario_path: "str | Path | Scenario", clock: "SimClock", rig: "Rig | None" = None) -> "World":
    """The simulated world of a scenario (file or :class:`Scenario`) on ``clock``; ConfigError if the file is bad."""
    from .world import World

    scenario = scenario_path if isinstance(scenario_path, Scenario) else load_scenario(scenario_path)
    return World(scenario, clock, rig)


__all__ = ["Scenario", "load_scenario", "parse_scenario", "random_scenario", "validate_dict", "make_world",
           "render_scan", "cloth_truth"]
