"""What the simulated CANopen devices move and switch, when no simulated world is there.

The simulated devices act on two small protocols that the simulated world
(``drivers.sim``) provides as ``world.mount`` and ``world.lamps``:

- axis mechanics: ``command(axis, target, velocity, acceleration)``,
  ``position(axis)``, ``velocity(axis)``, ``at_target(axis)``, ``stop(axis)``
  (radians, rad/s, rad/s^2; ``axis`` is ``"pan"`` or ``"tilt"``);
- lamps: ``set(light, on)`` and ``is_on(light)`` (the switch, lights
  numbered from 1), ``lit(light)`` (whether the lamp really gives light: a
  dead bulb is switched on but dark).

:class:`TrapezoidalMount` and :class:`LampBank` implement them on a clock,
for simulated nodes used without a world (tests, benchmarks, a bench-top
profile). Motion is integrated lazily, in fixed steps, up to ``clock.now()``
whenever it is queried, so it follows simulated time exactly and does not
depend on which thread asks or when.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from typing import Protocol


class AxisMechanics(Protocol):
    def command(self, axis: str, target: float, velocity: float, acceleration: float) -> None: ...
    def position(self, axis: str) -> float: ...
    def velocity(self, axis: str) -> float: ...
    def at_target(self, axis: str) -> bool: ...
    def stop(self, axis: str) -> None: ...


class Lamps(Protocol):
    def set(self, light: int, on: bool) -> None: ...
    def is_on(self, light: int) -> bool: ...
    def lit(self, light: int) -> bool: ...


@dataclass
class _AxisState:
    position: float = 0.0
    velocity: float = 0.0
    target: float = 0.0
    vmax: float = 1.0
    amax: float = 1.0


class TrapezoidalMount:
    """Axes that move to a target with bounded velocity and acceleration (a trapezoidal profile).

    ``step`` is the integration step in seconds (1 ms by default). A new
    command starts from the current position and velocity; ``stop``
    decelerates to rest at full acceleration.
    """

    def __init__(self, clock, axes=("pan", "tilt"), step: float = 0.001) -> None:
        self.clock = clock
        self.step = step
        self._axes = {a: _AxisState() for a in axes}
        self._t = clock.now()
        self._lock = threading.RLock()

    def _advance(self) -> None:
        now = self.clock.now()
        while self._t + 1e-12 < now:
            dt = min(self.step, now - self._t)
            for s in self._axes.values():
                _integrate(s, dt)
            self._t += dt

    def _axis(self, axis: str) -> _AxisState:
        try:
            return self._axes[axis]
        except KeyError:
            raise KeyError(f"unknown axis {axis!r}; axes are {', '.join(self._axes)}") from None

    def command(self, axis: str, target: float, velocity: float, acceleration: float) -> None:
        if velocity <= 0 or acceleration <= 0:
            raise ValueError(f"axis {axis}: velocity and acceleration must be > 0")
        with self._lock:
            self._advance()
            s = self._axis(axis)
            s.target, s.vmax, s.amax = float(target), float(velocity), float(acceleration)

    def stop(self, axis: str) -> None:
        with self._lock:
            self._advance()
            s = self._axis(axis)
            # the point where a full-deceleration stop ends
            brake = s.velocity * abs(s.velocity) / (2 * s.amax)
            s.target = s.position + brake

    def position(self, axis: str) -> float:
        with self._lock:
            self._advance()
            return self._axis(axis).position

    def velocity(self, axis: str) -> float:
        with self._lock:
            self._advance()
            return self._axis(axis).velocity

    def at_target(self, axis: str) -> bool:
        with self._lock:
            self._advance()
            s = self._axis(axis)
            return s.position == s.target and s.velocity == 0.0


def _integrate(s: _AxisState, dt: float) -> None:
    """One step of a time-optimal approach to ``s.target`` under ``vmax`` and ``amax``."""
    err = s.target - s.position
    if err == 0.0 and s.velocity == 0.0:
        return
    if abs(err) < 1e-12 and abs(s.velocity) <= s.amax * dt:
        s.position, s.velocity = s.target, 0.0
        return
    direction = math.copysign(1.0, err)
    # the fastest speed from which the axis can still stop at the target
    v_stop = math.sqrt(2.0 * s.amax * abs(err))
    v_wanted = direction * min(s.vmax, v_stop)
    dv = max(-s.amax * dt, min(s.amax * dt, v_wanted - s.velocity))
    s.velocity += dv
    new = s.position + s.velocity * dt
    if (s.target - new) * direction <= 0.0:  # reached or crossed the target within this step
        s.position, s.velocity = s.target, 0.0
    else:
        s.position = new


class LampBank:
    """Lamps on their switches; ``dead`` lamps are switched like the others but never light (a burnt bulb)."""

    def __init__(self, count: int = 2) -> None:
        self._on = {i: False for i in range(1, count + 1)}
        self.dead: set[int] = set()

    def _check(self, light: int) -> None:
        if light not in self._on:
            raise KeyError(f"no light {light}")

    def set(self, light: int, on: bool) -> None:
        self._check(light)
        self._on[light] = bool(on)

    def is_on(self, light: int) -> bool:
        """The switch (what the output drives)."""
        self._check(light)
        return self._on[light]

    def lit(self, light: int) -> bool:
        """Whether the lamp gives light: switched on and not dead."""
        return self.is_on(light) and light not in self.dead
