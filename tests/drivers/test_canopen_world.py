"""The CANopen drivers with their simulated nodes bound to the simulated world's mechanics and faults."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from drivers.canopen.lights import CiA401Lights
from drivers.canopen.mount import CiA402Mount
from drivers.errors import DeviceFault, DeviceTimeout
from drivers.registry import DriverContext
from drivers.sim.faults import FaultSchedule
from drivers.sim.mount import Lamps, MountMechanics
from drivers.sim.scenario import FaultSpec

from .conftest import mount_params


def _world(clock, *faults):
    schedule = FaultSchedule(list(faults), clock)
    return SimpleNamespace(clock=clock, faults=schedule, mount=MountMechanics(clock, schedule),
                           lamps=Lamps(schedule))


@pytest.fixture
def rig(sim_clock, channel):
    made = []

    def build(*faults, **mount_extra):
        world = _world(sim_clock, *faults)
        context = DriverContext(clock=sim_clock, world=world)
        mount = CiA402Mount.from_params("mount", mount_params(channel, **mount_extra), context)
        lights = CiA401Lights.from_params("lights", {"channel": channel, "simulate": True, "node_id": 20}, context)
        made.extend([mount, lights])
        mount.bring_up()
        lights.bring_up()
        return world, mount, lights

    yield build
    for device in reversed(made):
        device.shutdown()


def test_the_world_mount_moves_with_the_drives_and_the_lamps_follow(rig):
    world, mount, lights = rig()
    mount.move_to(0.25, -0.15, timeout=5.0)
    assert world.mount.angles() == pytest.approx((0.25, -0.15), abs=1e-4)
    lights.set(2, True)
    assert world.lamps.is_on(2) and world.lamps.lit(2)


def test_a_scheduled_drive_fault_that_clears_is_reset_once(rig, sim_clock):
    world, mount, _ = rig(FaultSpec("mount", "fault", at_s=0.3))
    mount.start_move(0.4, 0.4, timeout=5.0)
    state = mount._wait_settled()  # faulted at 0.3 s, one reset clears it, the move is sent again
    assert (state.pan, state.tilt) == pytest.approx((0.4, 0.4), abs=1e-4)
    assert world.faults.fired()[0]["cleared_at"] >= 0.3


def test_a_lasting_drive_fault_is_raised_after_one_reset(rig):
    world, mount, _ = rig(FaultSpec("mount", "fault", at_s=0.3, for_s=10.0))
    mount.start_move(0.4, 0.4, timeout=5.0)
    with pytest.raises(DeviceFault, match=r"mount/pan \(node 11\): drive in FAULT \(error code 0x8611 "
                                          r"\(following error\)\); one fault reset tried, still in FAULT"):
        mount._wait_settled()
    assert world.mount.angles()[0] < 0.4


def test_a_scheduled_bus_timeout_is_a_device_timeout(rig):
    _, mount, _ = rig(FaultSpec("mount", "timeout", at_s=0.2, for_s=1.0))
    with pytest.raises(DeviceTimeout, match=r"mount/pan \(node 11\): no status PDO in answer to SYNC"):
        mount.move_to(0.4, 0.4, timeout=5.0)
