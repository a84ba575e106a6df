"""A simulated rig for skill tests: the world of a small scenario, the direct sim drivers, a blackboard."""

from __future__ import annotations

import textwrap

import py_trees
import pytest
from py_trees.common import Status

from drivers.clock import SimClock
from drivers.profile import build_drivers, load_profile
from drivers.sim import make_world, parse_scenario

ONE_WRINKLE = """\
    format: ironing-scenario/1
    seed: 3
    cloth: {size: [0.60, 0.50], albedo: {base: 0.7, texture: weave, contrast: 0.05}}
    wrinkles:
      - {p0: [0.02, 0.05], p1: [0.12, 0.08], height: 0.003, width: 0.006}
"""


class Rig:
    def __init__(self, scenario_text: str = ONE_WRINKLE):
        py_trees.blackboard.Blackboard.clear()
        self.clock = SimClock()
        profile = load_profile("sim_direct")
        self.world = make_world(parse_scenario(textwrap.dedent(scenario_text), "test-scenario.yaml"),
                                self.clock, profile.rig)
        self.drivers = build_drivers(profile, self.clock, self.world)
        self.drivers.bring_up()

    def setup(self, behaviour):
        behaviour.setup(drivers=self.drivers, clock=self.clock)
        return behaviour

    def run(self, behaviour, seconds: float, dt: float = 0.1, stop=None) -> Status:
        """Tick ``behaviour`` every ``dt`` of sim time until it ends, ``stop()`` is true, or ``seconds`` pass."""
        for _ in range(int(round(seconds / dt))):
            behaviour.tick_once()
            if behaviour.status != Status.RUNNING or (stop is not None and stop()):
                return behaviour.status
            self.clock.advance(dt)
        return behaviour.status

    def settle(self, seconds: float, dt: float = 0.1) -> None:
        for _ in range(int(round(seconds / dt))):
            self.clock.advance(dt)

    def close(self):
        self.drivers.shutdown()
        py_trees.blackboard.Blackboard.clear()


@pytest.fixture
def rig():
    r = Rig()
    yield r
    r.close()


@pytest.fixture
def make_rig():
    made = []

    def make(text: str) -> Rig:
        made.append(Rig(text))
        return made[-1]

    yield make
    for r in made:
        r.close()
