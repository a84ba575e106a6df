"""Fixtures for the driver tests: a fresh CAN channel per test, CANopen rigs on a SimClock, the vendor EDS files."""

from __future__ import annotations

import itertools
from pathlib import Path

import pytest

from drivers.registry import DriverContext

_channels = itertools.count()

#: public vendor EDS files, in ../shared/eds beside the repository (its README says where each comes from);
#: the nearest such directory above the checkout, so that a worktree further down finds it too
_ROOT = Path(__file__).resolve().parents[2]
VENDOR_EDS = next((p / "shared" / "eds" for p in _ROOT.parents if (p / "shared" / "eds").is_dir()),
                  _ROOT.parent / "shared" / "eds")
DRIVE_EDS_FILES = ("technosoft_iPOS.eds", "Schunk.eds", "PRL120.eds")
HOMING_OBJECTS = {"technosoft_iPOS.eds": True, "Schunk.eds": False, "PRL120.eds": False}

AXES = {
    "pan": {"node_id": 11, "counts_per_rad": 32595.9, "min": -0.6, "max": 0.6, "velocity": 0.5, "acceleration": 1.0},
    "tilt": {"node_id": 12, "counts_per_rad": 32595.9, "min": -0.6, "max": 0.6, "velocity": 0.5, "acceleration": 1.0},
}


def vendor_eds(name: str) -> str:
    path = VENDOR_EDS / name
    if not path.is_file():
        pytest.skip(f"vendor EDS {path} not available")
    return str(path)


@pytest.fixture
def channel() -> str:
    """A CAN channel name no other test uses."""
    return f"test-{next(_channels)}"


@pytest.fixture
def context(sim_clock) -> DriverContext:
    return DriverContext(clock=sim_clock)


def mount_params(channel: str, axes=None, **extra) -> dict:
    return {"interface": "virtual", "channel": channel, "simulate": True, "axes": axes or AXES, **extra}


def with_axes(**fields) -> dict:
    """AXES with ``fields`` set on both axes."""
    return {name: dict(axis, **fields) for name, axis in AXES.items()}


@pytest.fixture
def make_mount(context, channel):
    """Build (unconfigured) CiA402Mount drivers on the test's channel; all are shut down afterwards."""
    from drivers.canopen.mount import CiA402Mount

    made = []

    def make(axes=None, **extra):
        m = CiA402Mount.from_params("mount", mount_params(channel, axes, **extra), context)
        made.append(m)
        return m

    yield make
    for m in reversed(made):
        m.shutdown()


def frames_on(bus) -> list:
    """Every frame sent on a CanBus's in-process channel from now on (a list that fills as frames pass)."""
    from drivers.canopen.sim.bus import InProcessChannel

    seen: list = []
    InProcessChannel.named(bus.channel).taps.append(seen.append)
    return seen
