"""The safety guard watches every device's health all the time: a fault while the iron is down lifts it.

Issue 12: a mount timeout or a dead lamp while the iron was down left it down 1.46-1.56 s (the suite's rule is
0.5 s), because nothing used those devices during a press. Whole missions here, to their end.
"""

from __future__ import annotations

from .conftest import REACTION, check_invariants, run_case


def test_a_mount_timeout_mid_press_lifts_the_iron_and_the_mission_still_clears_the_cloth(reference):
    at = reference.phases["press"]
    case = run_case(reference, "mount_timeout", at, window=120.0)
    measured = check_invariants(case, reference)
    assert measured["iron_down_after_fault_s"] <= REACTION
    assert (case.result.outcome, case.result.exit_code) == ("SUCCESS", 0)
    assert "drivers/mount" in {e["path"] for e in case.result.errors if e["phase"] == "guard"}
    assert "paused at" in case.out and "every device well again" in case.out
    assert case.world.remaining_wrinkles(0.001, 0.01) == []


def test_a_lamp_dying_mid_slide_lifts_the_iron_then_the_next_scan_stops_the_mission_naming_it(reference):
    at = reference.phases["slide"]
    case = run_case(reference, "dead_lamp", at, window=120.0)
    measured = check_invariants(case, reference)
    assert measured["iron_down_after_fault_s"] <= REACTION
    assert (case.result.outcome, case.result.exit_code) == ("FAILURE", 1)
    assert "lights/light 2: open load (dead lamp)" in case.out and "still sick after 3 s" in case.out
    assert any("light 2" in e["error"] and e["path"].endswith("scan/lights") for e in case.result.errors)
