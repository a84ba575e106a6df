import pytest

from drivers.clock import SimClock


def test_sim_clock_moves_only_when_advanced_and_notifies_in_order():
    clock = SimClock()
    seen = []
    unsubscribe = clock.subscribe(lambda t: seen.append(("a", t)))
    clock.subscribe(lambda t: seen.append(("b", t)))
    assert clock.now() == 0.0
    clock.advance(0.5)
    clock.sleep(0.25)
    clock.sleep(0.0)
    assert clock.now() == pytest.approx(0.75)
    unsubscribe()
    clock.advance(1.0)
    assert seen == [("a", 0.5), ("b", 0.5), ("a", 0.75), ("b", 0.75), ("b", 1.75)]


def test_sim_clock_refuses_to_go_back():
    with pytest.raises(ValueError):
        SimClock().advance(-1)
