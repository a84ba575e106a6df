"""Fixtures for the driver tests: a fresh virtual CAN channel per test and CANopen rigs on a SimClock."""

from __future__ import annotations

import itertools

import pytest

from drivers.registry import DriverContext

_channels = itertools.count()

AXES = {
    "pan": {"node_id": 11, "counts_per_rad": 32595.9, "min": -0.6, "max": 0.6, "velocity": 0.5, "acceleration": 1.0},
    "tilt": {"node_id": 12, "counts_per_rad": 32595.9, "min": -0.6, "max": 0.6, "velocity": 0.5, "acceleration": 1.0},
}


@pytest.fixture
def channel() -> str:
    """A virtual CAN channel no other test uses (python-can joins buses of one process by channel name)."""
    return f"test-{next(_channels)}"


@pytest.fixture
def context(sim_clock) -> DriverContext:
    return DriverContext(clock=sim_clock)


def mount_params(channel: str, **extra) -> dict:
    return {"interface": "virtual", "channel": channel, "simulate": True, "axes": AXES, **extra}


@pytest.fixture
def make_mount(context, channel):
    """Build (unconfigured) CiA402Mount drivers on the test's channel; all are shut down afterwards."""
    from drivers.canopen.mount import CiA402Mount

    made = []

    def make(**extra):
        m = CiA402Mount.from_params("mount", mount_params(channel, **extra), context)
        made.append(m)
        return m

    yield make
    for m in reversed(made):
        m.shutdown()
