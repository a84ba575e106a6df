"""Issue 12, item 10: on the ``sim`` profile (the mount and the lamps on the CAN drivers over the in-process
virtual bus) the same scenario gives the same ticks and events on every run, so a fault at a fixed time lands
in the same phase. The fault matrix's mission with a mount drive FAULT mid-press, run twice on a cheap ``sim``
profile: the tick logs (status changes, errors, guard events; the wall-clock stamps aside) must be identical, and
the fault must have been seen with the iron down (the guard named the mount).
"""

from __future__ import annotations

import json

from .conftest import cheap_profile, run_case


def _ticks(path) -> list[dict]:
    records = [json.loads(line) for line in path.read_text().splitlines()[1:]]
    return [{k: v for k, v in r.items() if k not in ("wall", "wall_s")} for r in records]


def test_the_sim_profile_gives_the_same_tick_log_twice_with_a_fault_mid_press(reference, tmp_path):
    profile = cheap_profile(tmp_path, base="sim")
    at = reference.phases["press"]
    logs = []
    for run in ("first", "second"):
        case = run_case(reference, "drive_fault", at, window=1.5, profile=profile,
                        log_path=tmp_path / f"{run}.jsonl")
        assert any("mount" in e["error"] for e in case.result.errors), case.out[-2000:]
        logs.append(_ticks(tmp_path / f"{run}.jsonl"))
    first, second = logs
    assert len(first) > 10 * at * 0.9  # the whole mission up to the fault and past it was logged
    assert first == second, next((a, b) for a, b in zip(first, second) if a != b) if len(first) == len(second) \
        else f"{len(first)} ticks, then {len(second)}"
