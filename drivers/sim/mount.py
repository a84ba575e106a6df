"""The true mechanics of the camera mount's two axes, and the two lamps.

:class:`MountMechanics` is what a drive (simulated CiA 402 node or the direct
:class:`~drivers.sim.drivers.SimMount`) commands: each axis follows a
trapezoidal velocity profile (accelerate, cruise, decelerate to rest at the
target), planned from the axis' current position *and velocity* when a new
command arrives, and evaluated analytically at the clock's now. When a
``mount/fault`` fires, both axes stop where they are at the fault's time and
ignore commands until it is cleared.

:class:`Lamps` holds the switch state of light 1 and 2; :meth:`Lamps.lit`
says whether a lamp actually gives light (a dead lamp reads back ON but
does not).
"""

from __future__ import annotations

import functools
import threading
from dataclasses import dataclass

import numpy as np

AXES = ("pan", "tilt")


@dataclass(frozen=True)
class Segment:
    t0: float
    duration: float
    p0: float
    v0: float
    a: float

    def at(self, t: float) -> tuple[float, float]:
        dt = min(max(t - self.t0, 0.0), self.duration)
        return self.p0 + self.v0 * dt + 0.5 * self.a * dt * dt, self.v0 + self.a * dt

    @property
    def end(self) -> float:
        return self.t0 + self.duration


def plan_trapezoid(t0: float, p0: float, v0: float, target: float, vmax: float, amax: float) -> list[Segment]:
    """Segments of constant acceleration from (p0, v0) at t0 to rest at ``target``.

    If the axis is moving away from the target (or cannot stop before it), it
    first decelerates to rest; if it is faster than ``vmax``, it first slows
    to ``vmax``; then a triangle or trapezoid profile takes it to the target.
    """
    segs: list[Segment] = []
    t, p, v = t0, p0, v0

    def add(duration: float, a: float) -> None:
        nonlocal t, p, v
        if duration <= 0:
            return
        s = Segment(t, duration, p, v, a)
        segs.append(s)
        t = s.end
        p, v = s.at(t)

    if v != 0.0:
        stop = p + v * abs(v) / (2 * amax)
        if np.sign(target - p) != np.sign(v) or abs(stop - p) > abs(target - p):
            add(abs(v) / amax, -np.sign(v) * amax)
            v = 0.0
    s = np.sign(target - p)
    if s == 0:
        return segs
    speed = abs(v)
    if speed > vmax:
        add((speed - vmax) / amax, -s * amax)
        speed = vmax
    D = abs(target - p)
    vp = np.sqrt(amax * D + 0.5 * speed ** 2)
    if vp > vmax:
        d1 = (vmax ** 2 - speed ** 2) / (2 * amax)
        d3 = vmax ** 2 / (2 * amax)
        add((vmax - speed) / amax, s * amax)
        add(max(D - d1 - d3, 0.0) / vmax, 0.0)
        add(vmax / amax, -s * amax)
    else:
        add((vp - speed) / amax, s * amax)
        add(vp / amax, -s * amax)
    return segs


class _Axis:
    def __init__(self, position: float) -> None:
        self.hold = position
        self.t_hold = 0.0
        self.segments: list[Segment] = []
        self.target = position

    def state(self, t: float) -> tuple[float, float]:
        for s in self.segments:
            if t < s.end:
                return s.at(t)
        # at rest: exactly on the target (no round-off of the closed forms)
        return (self.target if self.segments else self.hold), 0.0

    def end_time(self) -> float:
        return self.segments[-1].end if self.segments else -np.inf


def _locked(method):
    """Run a MountMechanics method under its lock (simulated CAN nodes read it from bus threads)."""

    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        with self._lock:
            return method(self, *args, **kwargs)

    return wrapper


class MountMechanics:
    """The two axes as the drives move them; positions in rad, evaluated from ``clock.now()``. Thread-safe."""

    def __init__(self, clock, faults=None, home: tuple[float, float] = (0.0, 0.0),
                 max_velocity: float = 2.0, max_acceleration: float = 8.0) -> None:
        self.clock = clock
        self.faults = faults
        self.home = home
        self.max_velocity = max_velocity
        self.max_acceleration = max_acceleration
        self._axes = {name: _Axis(p) for name, p in zip(AXES, home)}
        self._stopped_for = None  # the fault the axes were last stopped for
        self._lock = threading.RLock()

    def _axis(self, axis: str) -> _Axis:
        try:
            return self._axes[axis]
        except KeyError:
            raise ValueError(f"mount axis is pan or tilt, not {axis!r}") from None

    def _apply_fault(self) -> bool:
        """Stop both axes where they were when a drive fault fired; True while the fault is active."""
        fault = self.faults.active("mount", "fault") if self.faults is not None else None
        if fault is None:
            return False
        if self._stopped_for is not fault:
            self._stopped_for = fault
            for ax in self._axes.values():
                p, _ = ax.state(fault.at_s)
                ax.segments, ax.hold, ax.target = [], p, p
        return True

    @_locked
    def command(self, axis: str, target: float, velocity: float, acceleration: float) -> bool:
        """Start moving ``axis`` to ``target`` (rad) at up to ``velocity`` rad/s and ``acceleration`` rad/s^2.

        Limits above the mechanics' own maxima are capped to them (a real
        drive's internal limit). Returns False (and does nothing) while a
        drive fault is active.
        """
        ax = self._axis(axis)
        if self._apply_fault():
            return False
        if velocity <= 0 or acceleration <= 0:
            raise ValueError(f"mount {axis}: velocity and acceleration must be > 0")
        t = self.clock.now()
        p, v = ax.state(t)
        ax.segments = plan_trapezoid(t, p, v, float(target), min(velocity, self.max_velocity),
                                     min(acceleration, self.max_acceleration))
        ax.target = float(target)
        ax.hold = float(target)
        return True

    @_locked
    def stop(self, axis: str) -> None:
        """Decelerate ``axis`` to rest at the maximum acceleration."""
        ax = self._axis(axis)
        self._apply_fault()
        t = self.clock.now()
        p, v = ax.state(t)
        if v == 0.0:
            ax.segments, ax.hold, ax.target = [], p, p
            return
        a = self.max_acceleration
        seg = Segment(t, abs(v) / a, p, v, -np.sign(v) * a)
        ax.segments = [seg]
        ax.target = ax.hold = seg.at(seg.end)[0]

    @_locked
    def position(self, axis: str) -> float:
        self._apply_fault()
        return float(self._axis(axis).state(self.clock.now())[0])

    @_locked
    def velocity(self, axis: str) -> float:
        self._apply_fault()
        return float(self._axis(axis).state(self.clock.now())[1])

    @_locked
    def at_target(self, axis: str) -> bool:
        self._apply_fault()
        return self.clock.now() >= self._axis(axis).end_time()

    @_locked
    def target(self, axis: str) -> float:
        return self._axis(axis).target

    @_locked
    def angles(self) -> tuple[float, float]:
        """True (pan, tilt) now."""
        return self.position("pan"), self.position("tilt")


class Lamps:
    """Switch state of lamps 1 and 2; ``lit`` is False for a lamp that is off or dead."""

    def __init__(self, faults=None) -> None:
        self.faults = faults
        self._on = {1: False, 2: False}

    def _check(self, light: int) -> None:
        if light not in self._on:
            raise ValueError(f"lamps are 1 and 2, not {light!r}")

    def set(self, light: int, on: bool) -> None:
        self._check(light)
        self._on[light] = bool(on)

    def is_on(self, light: int) -> bool:
        """The switch read back (a dead lamp still reads ON)."""
        self._check(light)
        return self._on[light]

    def lit(self, light: int) -> bool:
        """Whether the lamp really gives light now."""
        self._check(light)
        dead = self.faults is not None and self.faults.active("lights", "dead", light=light) is not None
        return self._on[light] and not dead
