"""Mount mechanics, faults through the simulated drivers, the robot's limits and e-stop."""

from __future__ import annotations

import numpy as np
import pytest

from drivers.base import JointTrajectory, TrajectoryState
from drivers.clock import SimClock
from drivers.errors import CommandRefused, DeviceFault, DeviceTimeout, DeviceUnavailable
from drivers.profile import build_drivers, load_profile
from drivers.registry import DriverContext
from drivers.rig import Rig
from drivers.sim import make_world, parse_scenario
from drivers.sim.drivers import SimCamera, SimMount
from drivers.sim.mount import MountMechanics, plan_trapezoid
from drivers.sim.robot import ARM_JOINTS, READY_POSTURE

BASE = "format: ironing-scenario/1\nseed: 2\ncloth: {size: [0.5, 0.4]}\n" \
       "wrinkles: [{p0: [0.0, 0.0], p1: [0.1, 0.05], height: 0.003, width: 0.006}]\n"


def _rig(faults: str = "", profile: str = "sim_direct"):
    clock = SimClock()
    sc = parse_scenario(BASE + (f"faults:\n{faults}" if faults else ""))
    prof = load_profile(profile)
    world = make_world(sc, clock, prof.rig)
    drivers = build_drivers(prof, clock, world)
    drivers.bring_up()
    return clock, world, drivers


# ----------------------------------------------------------------- mount
def test_trapezoid_profile_reaches_target_within_limits():
    clock = SimClock()
    m = MountMechanics(clock)
    m.command("pan", 0.3, 1.0, 4.0)
    ts = np.arange(0.0, 0.7, 0.005)
    pos, vel = [], []
    for t in ts:
        clock.advance(t - clock.now())
        pos.append(m.position("pan"))
        vel.append(m.velocity("pan"))
    assert np.all(np.diff(pos) >= -1e-12) and max(vel) <= 1.0 + 1e-9
    assert np.max(np.abs(np.diff(vel))) <= 4.0 * 0.005 + 1e-9
    assert m.position("pan") == 0.3 and m.at_target("pan")
    # 0.3 rad at 1 rad/s with 4 rad/s^2: 0.25 s accelerating/decelerating + 0.05 s cruise = 0.55 s
    segs = plan_trapezoid(0.0, 0.0, 0.0, 0.3, 1.0, 4.0)
    assert segs[-1].end == pytest.approx(0.55)


def test_retarget_while_moving_keeps_velocity_continuous():
    clock = SimClock()
    m = MountMechanics(clock)
    m.command("tilt", 0.4, 1.0, 4.0)
    clock.advance(0.3)
    v_before = m.velocity("tilt")
    m.command("tilt", -0.2, 1.0, 4.0)  # reverse: must first decelerate
    assert m.velocity("tilt") == pytest.approx(v_before)
    clock.advance(0.001)
    assert m.velocity("tilt") == pytest.approx(v_before - 0.004, abs=1e-9)
    clock.advance(3.0)
    assert m.position("tilt") == -0.2 and m.at_target("tilt")


def test_sim_mount_moves_and_refuses_beyond_soft_limits():
    clock, world, d = _rig()
    st = d.mount.move_to(0.2, -0.1, timeout=2.0)
    assert (st.pan, st.tilt) == (0.2, -0.1) and not st.moving
    assert world.mount.angles() == (0.2, -0.1)
    with pytest.raises(CommandRefused, match="soft limits"):
        d.mount.start_move(0.9, 0.0, 1.0)
    d.mount.start_move(-0.5, 0.5, timeout=0.1)  # cannot make it in 0.1 s
    with pytest.raises(DeviceTimeout, match="not finished in time"):
        d.mount.move_to(-0.5, 0.5, timeout=0.1)


def test_mount_timeout_fault_silences_the_drives_for_a_while():
    clock, world, d = _rig("  - {device: mount, kind: timeout, at_s: 1.0, for_s: 1.5}\n")
    d.mount.move_to(0.1, 0.1, 1.0)
    clock.advance(1.0 - clock.now() + 0.1)
    for call in (lambda: d.mount.poll(), lambda: d.mount.positions(), lambda: d.mount.start_move(0, 0, 1)):
        with pytest.raises(DeviceTimeout) as e:
            call()
        assert e.value.device == "mount"
    assert world.faults.active("mount", "timeout") is not None
    clock.advance(1.5)
    assert d.mount.positions() == (0.1, 0.1)


def test_mount_drive_fault_stops_the_axes_until_reset():
    clock, world, d = _rig("  - {device: mount, kind: fault, at_s: 0.2, for_s: 1.0}\n")
    d.mount.start_move(0.4, 0.4, 5.0)
    clock.advance(0.5)
    with pytest.raises(DeviceFault, match="FAULT"):
        d.mount.poll()
    frozen = world.mount.angles()
    assert 0.0 < frozen[0] < 0.4
    clock.advance(0.5)
    assert world.mount.angles() == frozen  # stopped at the fault's time
    assert world.mount.command("pan", 0.0, 1.0, 4.0) is False
    with pytest.raises(DeviceFault, match="persists"):
        d.mount.reset_fault()
    clock.advance(0.3)
    d.mount.reset_fault()
    assert d.mount.move_to(0.0, 0.0, 2.0).pan == 0.0


# ----------------------------------------------------------------- lights, camera
def test_dead_light_reads_back_on_but_gives_no_light():
    clock, world, d = _rig("  - {device: lights, kind: dead, light: 2, at_s: 0.0}\n")
    d.lights.only(2)
    assert d.lights.states() == (False, True)
    dark = d.camera.capture_color().image
    d.lights.only(None)
    off = d.camera.capture_color().image
    d.lights.only(1)
    lit = d.camera.capture_color().image
    assert abs(dark.mean() - off.mean()) < 0.02 * off.mean() + 5
    assert lit.mean() > 3 * off.mean()


def test_dropped_frames_time_out_then_frames_come():
    clock, world, d = _rig("  - {device: camera, kind: drop_frames, at_s: 1.0, count: 2}\n")
    assert d.camera.capture_depth((0.0, 0.0)).depth.shape == (480, 640)
    clock.advance(1.0)
    for _ in range(2):
        with pytest.raises(DeviceTimeout) as e:
            d.camera.capture_depth((0.0, 0.0))
        assert e.value.device == "camera"
    assert d.camera.capture_depth((0.0, 0.0)).depth.max() > 0.7


def test_ground_truth_says_when_each_fault_took_effect():
    """A fault takes effect at its ``at_s``, lost frames with the first frame lost (the sweep's judge reads it)."""
    clock, world, d = _rig("  - {device: camera, kind: drop_frames, at_s: 1.0, count: 1}\n"
                           "  - {device: mount, kind: timeout, at_s: 1.5, for_s: 0.5}\n")
    clock.advance(2.0)
    assert [f["effective_s"] for f in world.faults.fired()] == [None, 1.5]  # no frame asked for yet
    t = clock.now()
    with pytest.raises(DeviceTimeout):
        d.camera.capture_depth((0.0, 0.0))
    assert world.faults.fired()[0]["effective_s"] == pytest.approx(t)


def test_camera_reports_its_calibrated_pose_but_renders_the_true_one():
    clock = SimClock()
    world = make_world(parse_scenario(BASE), clock, Rig())
    ctx = DriverContext(clock=clock, world=world)
    wrong = SimCamera.from_params("camera", {"mount_model": {"pivot": [0.0, 0.01, 0.86]}}, ctx)
    right = SimCamera.from_params("camera", {}, ctx)
    for cam in (wrong, right):
        cam.bring_up()
    a, b = wrong.capture_depth((0.0, 0.0)), right.capture_depth((0.0, 0.0))
    assert a.T_table_camera[1, 3] == pytest.approx(b.T_table_camera[1, 3] + 0.01)
    assert np.median(a.depth[a.depth > 0]) == pytest.approx(np.median(b.depth[b.depth > 0]), abs=0.002)


def test_sim_drivers_need_a_world():
    ctx = DriverContext(clock=SimClock(), world=None)
    with pytest.raises(DeviceUnavailable) as e:
        SimMount.from_params("mount", {}, ctx)
    assert e.value.device == "mount" and "scenario" in str(e.value)


# ----------------------------------------------------------------- robot
def _traj(robot, names, times, rows, label="t"):
    return JointTrajectory(tuple(names), np.asarray(times, float), np.asarray(rows, float), label=label)


def test_ready_posture_holds_the_iron_flat_above_the_cloth():
    clock, world, d = _rig()
    sole, tip = world.sole_pose, world.tip_pose
    assert sole[:3, 3] == pytest.approx([0.10, 0.0, 0.12], abs=0.003)
    assert sole[:3, 2] == pytest.approx([0, 0, 1], abs=0.01)
    assert tip[:3, 3] == pytest.approx([-0.20, -0.10, 0.15], abs=0.003)
    assert d.robot.joint_names == ARM_JOINTS and len(ARM_JOINTS) == 14


def test_trajectories_breaking_limits_are_refused_not_clipped():
    clock, world, d = _rig()
    r = d.robot
    q0 = r.joint_state().positions
    lim = r.joint_limits()
    e1 = ARM_JOINTS.index("right_e1")
    cases = {
        "outside its limits": [[q0[e1]], [lim.upper[e1] + 0.1]],
        "rad/s": [[q0[e1]], [q0[e1] - 1.0]],  # 1 rad in 0.5 s > 1.5 rad/s? no: 2 rad/s > 1.5
        "a jump": [[q0[e1] + 0.2], [q0[e1] + 0.2]],
    }
    for message, rows in cases.items():
        with pytest.raises(CommandRefused, match=message):
            r.execute(_traj(r, ["right_e1"], [0.0, 0.5], rows))
    with pytest.raises(CommandRefused, match="unknown joints"):
        r.execute(_traj(r, ["head_pan"], [0.5], [[0.0]]))
    with pytest.raises(CommandRefused, match="increase"):
        r.execute(_traj(r, ["right_e1"], [0.5, 0.5], [[q0[e1]], [q0[e1]]]))
    assert np.array_equal(r.joint_state().positions, q0)
    clock.advance(1.0)
    assert r.poll_trajectory().state is TrajectoryState.IDLE


def test_a_subset_trajectory_moves_only_its_joints_and_can_be_cancelled():
    clock, world, d = _rig()
    r = d.robot
    q0 = r.joint_state().positions.copy()
    j = ARM_JOINTS.index("left_w2")
    r.execute(_traj(r, ["left_w2"], [0.0, 1.0], [[q0[j]], [q0[j] + 0.5]]))
    with pytest.raises(CommandRefused, match="running"):
        r.execute(_traj(r, ["left_w2"], [1.0], [[q0[j]]]))
    clock.advance(0.5)
    assert r.joint_state().positions[j] == pytest.approx(q0[j] + 0.25)
    assert r.joint_state().velocities[j] == pytest.approx(0.5)
    r.cancel()
    clock.advance(0.5)
    q = r.joint_state().positions
    assert q[j] == pytest.approx(q0[j] + 0.25)
    assert np.array_equal(np.delete(q, j), np.delete(q0, j))
    assert r.poll_trajectory().state is TrajectoryState.CANCELLED


def test_estop_stops_motion_and_surfaces_as_device_fault():
    clock, world, d = _rig("  - {device: robot, kind: estop, at_s: 0.5, for_s: 2.0}\n")
    r = d.robot
    q0 = r.joint_state().positions.copy()
    j = ARM_JOINTS.index("right_w2")
    r.execute(_traj(r, ["right_w2"], [2.0], [[q0[j] - 1.0]]))
    with pytest.raises(DeviceFault, match="e-stop") as e:
        r.wait()
    assert e.value.device == "robot" and r.estopped()
    assert r.joint_state().positions[j] == pytest.approx(q0[j] - 0.25, abs=0.006)
    assert not world.iron_hot
    for call in (lambda: r.execute(_traj(r, ["right_w2"], [1.0], [[q0[j]]])), lambda: r.set_gripper("left", True),
                 r.enable):
        with pytest.raises(DeviceFault):
            call()
    with pytest.raises(CommandRefused, match="still engaged"):
        r.reset()
    clock.advance(2.5)  # released: the robot stays stopped and the heater off until the operator's reset
    assert r.estopped() and not world.estop and not world.iron_hot
    for call in (lambda: r.execute(_traj(r, ["right_w2"], [1.0], [[q0[j]]])), r.enable, r.poll_trajectory):
        with pytest.raises(DeviceFault, match="reset"):
            call()
    clock.advance(20.0)
    assert r.estopped() and not world.iron_hot
    r.reset()
    assert not r.estopped() and world.iron_hot
    assert r.poll_trajectory().state is TrajectoryState.FAILED
    r.execute(_traj(r, ["right_w2"], [1.0], [[q0[j]]]))
    assert r.wait().state is TrajectoryState.SUCCEEDED
    assert [e["event"] for e in world.truth()["events"] if "e-stop" in e["event"] or "reset" in e["event"]] == \
        ["e-stop", "e-stop released", "robot reset"]


def test_default_profile_builds_on_the_world():
    clock, world, d = _rig(profile="sim")
    assert all(dev.state.value == "active" for dev in d.devices())
    assert READY_POSTURE["right_e1"] == pytest.approx(d.robot.joint_state().positions[ARM_JOINTS.index("right_e1")])
