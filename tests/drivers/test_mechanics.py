import pytest

from drivers.canopen.sim.mechanics import LampBank, TrapezoidalMount
from drivers.clock import SimClock


def _time_to_target(clock, mount, axis, limit=10.0):
    while not mount.at_target(axis):
        clock.advance(0.01)
        assert clock.now() < limit
    return clock.now()


def test_trapezoid_takes_the_time_of_its_profile():
    clock = SimClock()
    mount = TrapezoidalMount(clock)
    mount.command("pan", 0.5, velocity=0.5, acceleration=1.0)
    # 0.5 s up to speed, 0.5 s cruising (0.25 rad), 0.5 s down: 1.5 s
    assert _time_to_target(clock, mount, "pan") == pytest.approx(1.5, abs=0.03)
    assert mount.position("pan") == 0.5 and mount.velocity("pan") == 0.0
    assert mount.position("tilt") == 0.0


def test_short_move_is_triangular_and_velocity_stays_bounded():
    clock = SimClock()
    mount = TrapezoidalMount(clock)
    mount.command("tilt", -0.04, velocity=0.5, acceleration=1.0)
    peak = 0.0
    while not mount.at_target("tilt"):
        clock.advance(0.005)
        peak = max(peak, abs(mount.velocity("tilt")))
    assert peak <= 0.2 + 1e-6  # sqrt(a * d) = 0.2 rad/s: never reaches the 0.5 limit
    assert clock.now() == pytest.approx(0.4, abs=0.02)


def test_stop_brakes_at_full_deceleration():
    clock = SimClock()
    mount = TrapezoidalMount(clock)
    mount.command("pan", 1.0, velocity=0.4, acceleration=1.0)
    clock.advance(1.0)
    assert mount.velocity("pan") == pytest.approx(0.4)
    at = mount.position("pan")
    mount.stop("pan")
    clock.advance(1.0)
    assert mount.at_target("pan")
    assert mount.position("pan") == pytest.approx(at + 0.4 ** 2 / 2, abs=1e-3)


def test_bad_commands_are_refused():
    mount = TrapezoidalMount(SimClock())
    with pytest.raises(KeyError, match="roll"):
        mount.position("roll")
    with pytest.raises(ValueError, match="velocity"):
        mount.command("pan", 0.1, velocity=0.0, acceleration=1.0)


def test_a_dead_lamp_is_switched_but_never_lights():
    lamps = LampBank()
    lamps.dead.add(2)
    lamps.set(1, True)
    lamps.set(2, True)
    assert (lamps.is_on(1), lamps.is_on(2)) == (True, True)
    assert (lamps.lit(1), lamps.lit(2)) == (True, False)
