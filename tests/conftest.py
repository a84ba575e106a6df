"""Shared test fixtures: seeded randomness and a simulated clock."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from drivers.clock import SimClock


# Libraries whose pytest plugin is blocked or needs no rewritten asserts: pytest marks every package that ships a
# pytest11 entry point for assertion rewriting, blocked or not, so each worker re-parsed and rewrote dash's 209
# modules (open3d imports dash) and hypothesis' 76 on every import (uncached with PYTHONDONTWRITEBYTECODE, and
# in a fresh clone). Their own asserts are not this suite's checks; the tests' asserts are still rewritten.
NOT_REWRITTEN = ("dash", "hypothesis")


for _finder in sys.meta_path:  # now, before any conftest below imports them (tests/safety's imports open3d)
    _marked = getattr(_finder, "_must_rewrite", None)  # pytest's rewriting hook's private set; left alone if moved
    if isinstance(_marked, set):
        _marked.difference_update(NOT_REWRITTEN)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture
def sim_clock() -> SimClock:
    return SimClock()


# Tests that take minutes, started first: with `--dist loadgroup` each worker takes the next test (xdist_group
# modules first, the largest group first: tests/safety's reference tests, the docs) in collection order, so a long test collected last (tests/sweep,
# tests/scenarios sort late) would run alone at the end while the other worker idles. Prefixes of node ids,
# the longest first (from `pytest -n 2 --durations=80`); everything else keeps its order.
SLOW_FIRST = (
    "tests/sweep/test_sweep.py::test_the_same_seeds_give_the_same_records_locally_and_on_ray",
    "tests/scenarios/test_random_layouts.py::test_a_random_layout_is_cleared_safely[9]",  # twice the others
    "tests/scenarios/test_random_layouts.py",
    "tests/mission/test_pause.py::test_a_pause_mid_press_lifts_the_iron_and_the_mission_resumes",
    "tests/executive/test_cli.py::test_replay_at_a_tick",
    "tests/qa/test_qa_debug_script.py::test_the_mission_debug_session_of_the_docs_through_a_pipe",
    "tests/scenarios/test_scenarios.py::test_scenario[lab_emulated]",
    "tests/scenarios/test_scenarios.py",
    "tests/scenarios/test_failed_pull.py",
)


def _slow_rank(nodeid: str) -> int:
    return next((i for i, prefix in enumerate(SLOW_FIRST) if nodeid.startswith(prefix)), len(SLOW_FIRST))


def pytest_collection_modifyitems(items) -> None:
    items.sort(key=lambda item: _slow_rank(item.nodeid))  # stable: the same order on every worker
