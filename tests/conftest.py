"""Shared test fixtures: seeded randomness and a simulated clock."""

from __future__ import annotations

import numpy as np
import pytest

from drivers.clock import SimClock


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture
def sim_clock() -> SimClock:
    return SimClock()
