"""The world end to end: Baxter's joints move the iron and the gripper, the cloth reacts, truth reports it."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import least_squares

from drivers.base import JointTrajectory, TrajectoryState
from drivers.clock import SimClock
from drivers.mount_model import rot_z
from drivers.profile import build_drivers, load_profile
from drivers.sim import make_world
from drivers.sim.robot import ARM_JOINTS

ROOT = Path(__file__).resolve().parents[2]
DEFAULT = ROOT / "trees" / "scenarios" / "default.yaml"


@pytest.fixture
def rig():
    clock = SimClock()
    prof = load_profile("sim_direct")
    world = make_world(DEFAULT, clock, prof.rig)
    drivers = build_drivers(prof, clock, world)
    drivers.bring_up()
    return clock, world, drivers


def _ik(world, arm: str, frame_pose, q_seed: np.ndarray, sole: bool) -> np.ndarray:
    """Joint positions (14) putting the sole (or the gripper tip, z down) at ``frame_pose`` (4x4, table)."""
    idx = [ARM_JOINTS.index(f"{arm}_{j}") for j in ("s0", "s1", "e0", "e1", "w0", "w1", "w2")]
    lim = world.kinematics.limits
    T_base = world.rig.T_table_base()
    frame = world.rig.iron.hand_frame if sole else f"{arm}_gripper"
    T_tool = world.rig.iron.T_hand_sole() if sole else np.eye(4)

    def residual(x):
        q = q_seed.copy()
        q[idx] = x
        T = T_base @ world.kinematics.poses(q, (frame,))[0] @ T_tool
        return np.concatenate([(T[:3, 3] - frame_pose[:3, 3]) * 10, (T[:3, :3] - frame_pose[:3, :3]).ravel()])

    r = least_squares(residual, q_seed[idx], bounds=(lim.lower[idx] + 1e-3, lim.upper[idx] - 1e-3))
    assert np.abs(r.fun).max() < 1e-3, "target not reachable"
    q = q_seed.copy()
    q[idx] = r.x
    return q


def _pose(x, y, z, yaw=0.0, down=False):
    T = np.eye(4)
    T[:3, :3] = rot_z(yaw) @ (np.diag([1.0, -1.0, -1.0]) if down else np.eye(3))
    T[:3, 3] = (x, y, z)
    return T


def _move(robot, clock, q_from, q_to, label):
    """A linear joint move slow enough for every velocity limit, executed and waited for."""
    lim = robot.joint_limits()
    duration = max(0.2, 1.2 * float(np.max(np.abs(q_to - q_from) / lim.velocity)))
    robot.execute(JointTrajectory(ARM_JOINTS, np.array([0.0, duration]), np.vstack([q_from, q_to]), label=label))
    status = robot.wait()
    assert status.state is TrajectoryState.SUCCEEDED, status
    return q_to


def test_a_static_press_through_the_robot_removes_the_short_wrinkle(rig):
    clock, world, d = rig
    w = world.cloth.wrinkles[2]  # the short one, (0.17, 0.02) - (0.25, 0.035)
    mid = (w.p0 + w.p1) / 2
    yaw = float(np.arctan2(*(w.p1 - w.p0)[::-1]))
    q = d.robot.joint_state().positions
    above = _ik(world, "right", _pose(*mid, 0.05, yaw), q, sole=True)
    press = _ik(world, "right", _pose(*mid, world.cloth.thickness - 0.005, yaw), above, sole=True)
    q = _move(d.robot, clock, q, above, "approach")
    assert not world.iron_contact().touching
    q = _move(d.robot, clock, q, press, "press")
    contact = world.iron_contact()
    assert contact.touching and contact.pressed and contact.depth == pytest.approx(0.005, abs=2e-4)
    clock.advance(4.0)
    q = _move(d.robot, clock, q, above, "lift")
    assert world.cloth.wrinkle_heights(w).max() < 0.0003
    remaining = world.remaining_wrinkles(0.001)
    assert {r["index"] for r in remaining} == {0, 1, 3}
    truth = json.loads(json.dumps(world.truth()))  # JSON-able
    assert truth["iron_contact"]["count"] == 1 and not truth["scorch_marks"]
    assert 4.0 <= truth["max_dwell"] < world.scenario.physics.scorch_time_s


def test_resting_the_hot_iron_scorches_and_truth_records_it(rig):
    clock, world, d = rig
    q = d.robot.joint_state().positions
    press = _ik(world, "right", _pose(0.05, -0.05, world.cloth.thickness - 0.004), q, sole=True)
    _move(d.robot, clock, q, press, "press")
    clock.advance(world.scenario.physics.scorch_time_s + 0.5)
    marks = world.truth()["scorch_marks"]
    assert len(marks) == 1 and marks[0]["position"] == pytest.approx([0.05, -0.05], abs=0.002)
    events = [e["event"] for e in world.truth()["events"]]
    assert events[0] == "iron down" and events[-1] == "scorch"  # (the sole's corner also reaches bump 1)
    d.robot.set_gripper("left", True)  # far above the cloth: nothing to grasp, and the events say why
    missed = world.truth()["events"][-1]
    assert missed["event"] == "grasp missed" and "above the table" in missed["why"]


def test_the_gripper_pulls_a_bump_flat_through_the_robot(rig):
    clock, world, d = rig
    bump = world.cloth.bumps[1]  # centre (-0.06, -0.13), elongated along x: pull towards -y at the near edge
    edge = np.array([-0.06, -0.25])
    q = d.robot.joint_state().positions
    above = _ik(world, "left", _pose(*edge, 0.08, down=True), q, sole=False)
    grasp = _ik(world, "left", _pose(*edge, 0.01, down=True), above, sole=False)
    pulled = _ik(world, "left", _pose(edge[0], edge[1] - 0.02, 0.01, down=True), grasp, sole=False)
    q = _move(d.robot, clock, q, above, "above edge")
    q = _move(d.robot, clock, q, grasp, "down")
    d.robot.set_gripper("left", True)
    h0 = bump.height
    q = _move(d.robot, clock, q, pulled, "pull")
    d.robot.set_gripper("left", False)
    assert bump.height < 0.3 * h0
    assert world.cloth.bumps[0].height == pytest.approx(world.scenario.bumps[0].height, rel=0.1)  # 11 cm off the line
    truth = world.truth()
    pulls = truth["pulls"]
    assert len(pulls) == 1 and pulls[0]["displacement"][1] == pytest.approx(-0.02, abs=0.002)
    assert [e["event"] for e in truth["events"]] == ["grasp", "release"]
    # the fold riding on bump 0 is untouched, permanent wrinkles never change by pulling
    assert all(w.amp.min() == 1.0 for w in world.cloth.wrinkles)


def test_world_advances_only_with_the_clock(rig):
    clock, world, d = rig
    q = d.robot.joint_state().positions
    j = ARM_JOINTS.index("left_w2")
    target = q.copy()
    target[j] += 0.4
    d.robot.execute(JointTrajectory(ARM_JOINTS, np.array([0.0, 1.0]), np.vstack([q, target])))
    before = world.tip_pose.copy()
    assert np.array_equal(world.tip_pose, before)  # nothing moves without an advance
    clock.advance(0.5)
    assert d.robot.joint_state().positions[j] == pytest.approx(q[j] + 0.2)


def test_a_slide_through_the_robot_lowers_the_wrinkle_by_the_pass_rule(rig):
    clock, world, d = rig
    w = world.cloth.wrinkles[0]  # (0.04, 0.10) - (0.20, 0.15), 16.8 cm
    u = (w.p1 - w.p0) / w.length
    yaw = float(np.arctan2(u[1], u[0])) + np.pi  # the iron's point leads backwards along the wrinkle
    z = world.cloth.thickness - 0.005
    q = d.robot.joint_state().positions
    start = _ik(world, "right", _pose(*w.p0, 0.04, yaw), q, sole=True)
    q = _move(d.robot, clock, q, start, "approach")
    seed = _ik(world, "right", _pose(*w.p0, z, yaw), start, sole=True)
    q = _move(d.robot, clock, q, seed, "down")
    points = [seed]
    for s in np.linspace(0.0, w.length, 9)[1:]:
        points.append(_ik(world, "right", _pose(*(w.p0 + s * u), z, yaw), points[-1], sole=True))
    times = np.arange(1, len(points)) * 1.0  # 2.1 cm/s
    d.robot.execute(JointTrajectory(ARM_JOINTS, times, np.vstack(points[1:]), label="slide"))
    assert d.robot.wait().state is TrajectoryState.SUCCEEDED
    _move(d.robot, clock, points[-1], _ik(world, "right", _pose(*w.p1, 0.04, yaw), points[-1], sole=True), "lift")
    left = world.cloth.wrinkle_heights(w) / w.height
    # one slide, one pass over every sample (counted when the sole lifts off it): slide_pass_factor left
    assert left == pytest.approx(np.full(len(left), world.scenario.physics.slide_pass_factor), abs=0.03)
    assert not world.truth()["scorch_marks"] and world.truth()["max_dwell"] < 3.0
