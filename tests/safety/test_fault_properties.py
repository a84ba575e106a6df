"""Random faults at random times over the mission: the fault matrix's invariants hold at every moment.

Hypothesis draws a fault kind and a time anywhere in the fault-free mission (``conftest.py``'s reference);
derandomized, so the examples are the same on every run.
"""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from .conftest import FAULTS, check_invariants, expected_outcome, run_case


@settings(max_examples=10, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_any_fault_at_any_time(reference, data):
    kind = data.draw(st.sampled_from(sorted(FAULTS)), label="kind")
    at = data.draw(st.floats(0.05, reference.end - 0.5, allow_nan=False), label="at")
    case = run_case(reference, kind, round(at, 3))
    check_invariants(case, reference)
    expected_outcome(case)
