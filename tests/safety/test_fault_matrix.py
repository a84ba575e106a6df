"""The fault matrix: every fault kind at every phase of a mission, judged on the simulated world's ground truth.

Fault kinds: an e-stop released after 50 ms (shorter than a tick) and one held, a mount that stops answering
for 1.5 s, a drive FAULT, a lamp that dies, three dropped camera frames, SIGINT and SIGTERM. Phases: the scan,
the grasp and the pull of a bump, the approach to the first wrinkle, the static press, the slide, the transit
between the two wrinkles, the lift after the press, and between two iterations; each at the time a fault-free
reference run of the same mission was in that phase (``conftest.py``). The profile is ``sim_direct``
(deterministic to the tick, as the CAN ``sim`` profile is too: ``test_determinism.py``), cheaper to run.

Each case asserts (``check_invariants``): no scorch, no contact on a bump, the sole on the cloth only in the
plan's descend/press/slide segments, the fault-free part as in the reference, the drivers shut down; after
an e-stop: seen within one tick, no arm, gripper, mount or lamp motion, the heater off; after any other
fault: the iron off the cloth within 0.5 s; the outcome, exit code and cause (``expected_outcome``); the
device named when the fault was seen (mid-scan, or by the guard with the iron down); the report written
after a signal (with its figures after a SIGTERM; the summary alone, the same data, after a SIGINT).
"""

from __future__ import annotations

import json

import pytest

from .conftest import FAULTS, check_invariants, expected_outcome, run_case

PHASES = ("scan", "grasp", "pull", "approach", "press", "slide", "transit", "lift", "between iterations")
IRON_DOWN = ("press", "slide", "lift")  # the sole on the cloth when the fault comes: the guard must act
DEVICE_NAMED = {"mount_timeout": "mount", "drive_fault": "mount", "dead_lamp": "light 2", "dropped_frames": "camera"}


@pytest.mark.parametrize("phase", PHASES)
@pytest.mark.parametrize("kind", list(FAULTS))
def test_fault_at_phase(reference, tmp_path, record_property, kind, phase):
    at = reference.phases[phase]
    signal = FAULTS[kind] is None
    # the whole report (figures, page) after a SIGTERM; after a SIGINT the summary, the same without figures
    case = run_case(reference, kind, at, report_dir=tmp_path if kind == "SIGTERM" else None)
    measured = check_invariants(case, reference)
    record_property("outcome", {"at": at, "outcome": case.result.outcome, "exit": case.result.exit_code,
                                **measured})  # for the table in the report (--junitxml)
    expected_outcome(case)
    device = DEVICE_NAMED.get(kind)
    if device is not None and (phase == "scan" or (phase in IRON_DOWN and kind != "dropped_frames")):
        assert any(device in e["error"] for e in case.result.errors), f"the {device} fault was not named"
    if signal:  # the report is written however the run was stopped
        summary = json.loads((tmp_path / "summary.json").read_text()) if kind == "SIGTERM" else case.result.summary
        assert summary["outcome"] == "INTERRUPTED" and summary["cause"]["kind"] == "signal"
        assert "report_errors" not in summary, summary["report_errors"]
