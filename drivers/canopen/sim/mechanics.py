"""What the simulated CANopen devices move and switch when there is no simulated world: the world's own parts.

The simulated devices act on two small protocols that the simulated world
(``drivers.sim``) provides as ``world.mount`` and ``world.lamps``:

- axis mechanics: ``command(axis, target, velocity, acceleration)``,
  ``position(axis)``, ``velocity(axis)``, ``at_target(axis)``, ``stop(axis)``
  (radians, rad/s, rad/s^2; ``axis`` is ``"pan"`` or ``"tilt"``);
- lamps: ``set(light, on)`` and ``is_on(light)`` (the switch, lights 1 and 2),
  ``lit(light)`` (whether the lamp really gives light: a dead bulb is switched
  on but dark).

Without a world (tests, benchmarks, a bench-top profile) they are the same
classes on the driver's clock, without a fault schedule:
:class:`drivers.sim.mount.MountMechanics` (trapezoidal moves, evaluated from
the clock), and :class:`LampBank`, the world's lamps with a set of ``dead``
ones instead of scheduled faults.
"""

from __future__ import annotations

from drivers.sim.mount import Lamps, MountMechanics

__all__ = ["LampBank", "MountMechanics"]


class LampBank(Lamps):
    """Lamps 1 and 2 on their switches; those in ``dead`` are switched like the others but never light."""

    def __init__(self, count: int = 2) -> None:
        super().__init__()
        self.dead: set[int] = set()

    def lit(self, light: int) -> bool:
        return super().lit(light) and light not in self.dead
