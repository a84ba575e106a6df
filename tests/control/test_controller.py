"""The PlaCo Baxter controller on the real URDF: IK over the table, refusals, trajectory limits, FK contract."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from drivers.rig import Rig
from drivers.robot_model import baxter_urdf_path, package_root
from skills.control import JOINT_NAMES, BaxterController, Motion, Unreachable
from skills.control.paths import ARCH_RAISES, TRANSIT_CLEARANCE
from skills.control.poses import pose_error, tilt_deg, yaw_of
from skills.planning import IronAction, PlannerConfig, PullAction, WrinkleTarget, plan_ironing
from skills.planning.surface import LIFT_HEIGHT, LIFT_MAX, ClothSurface

RIG = Rig()


@pytest.fixture(scope="module")
def ctrl() -> BaxterController:
    return BaxterController(RIG)


def _slide(p0, p1, depth=0.01):
    yaw = math.atan2(p1[1] - p0[1], p1[0] - p0[0])
    return IronAction("slide", p0, p1, yaw, depth, 1.0, 0.1)


def test_soleplate_pose_is_hand_link_times_t_hand_sole_by_pinocchio(ctrl):
    """The simulated robot's FK (pinocchio, fixed base) must agree with the controller's tool frame."""
    model = pin.buildModelFromUrdf(str(baxter_urdf_path()))
    data = model.createData()
    rng = np.random.default_rng(0)
    fid = model.getFrameId(RIG.iron.hand_frame)
    for _ in range(5):
        q14 = rng.uniform(ctrl.model.lower, ctrl.model.upper)
        q = pin.neutral(model)
        for name, v in zip(JOINT_NAMES, q14):
            q[model.joints[model.getJointId(name)].idx_q] = v
        pin.framesForwardKinematics(model, data, q)
        T = RIG.T_table_base() @ data.oMf[fid].homogeneous @ RIG.iron.T_hand_sole()
        np.testing.assert_allclose(ctrl.soleplate_pose(q14), T, atol=1e-9)
    assert package_root().exists()


def test_home_is_flat_above_the_table_and_within_limits(ctrl):
    q = ctrl.home_configuration()
    T = ctrl.soleplate_pose(q)
    assert ctrl.model.within_limits(q)
    assert tilt_deg(T) < 0.1 and T[2, 3] == pytest.approx(0.15, abs=1e-3)
    assert ctrl.gripper_pose(q)[2, 3] > 0.1  # the pulling gripper is parked above the table


@pytest.mark.parametrize("yaw", [0.0, math.pi / 2, math.pi, -math.pi / 2])
def test_ik_reaches_poses_over_the_work_area_with_the_sole_flat(ctrl, yaw):
    reach = ctrl.reach
    pts = [(x, y) for x in (-0.2, 0.0, 0.2) for y in (-0.2, 0.0, 0.2)]
    for p in pts:
        r = reach.check_iron(p, yaw, -0.01)
        assert r.ok, (p, yaw, r)
        assert r.position_error <= 0.002 and r.angle_error <= 2.0


def test_an_action_outside_the_work_area_is_refused_before_any_ik(ctrl):
    result = ctrl.trajectory_for(_slide((0.25, 0.1), (0.40, 0.1)), ctrl.home_configuration())
    assert isinstance(result, Unreachable) and "outside the work area" in result.reason
    assert result.segment == "check"


def test_an_unreachable_action_is_refused_with_the_residual():
    # a work area stretched beyond the arm's reach, so that the IK is what refuses (only as far as the
    # action: the reach's seed grid covers the whole area, 1849 cells a yaw for 4 x 4 m took 75 s)
    ctrl = BaxterController(Rig(work_area_min=(-0.3, -0.3), work_area_max=(1.5, 0.7)))
    result = ctrl.trajectory_for(_slide((1.2, 0.6), (1.4, 0.6)), ctrl.home_configuration())
    assert isinstance(result, Unreachable) and not result.ok
    assert result.residual > 0.002 and "unreachable" in result.reason
    assert result.segment == "approach"
    assert not ctrl.reach.check_iron((1.2, 0.6), 0.0).ok


def _check_limits(ctrl, traj, rate=100.0):
    q = traj.positions
    assert traj.names == JOINT_NAMES
    np.testing.assert_allclose(np.diff(traj.times), 1.0 / rate, atol=1e-9)
    assert np.all(q >= ctrl.model.lower - 1e-9) and np.all(q <= ctrl.model.upper + 1e-9)
    vel = np.diff(q, axis=0) * rate
    assert np.all(np.abs(vel) <= ctrl.model.velocity + 1e-9)
    if len(q) > 2:
        acc = np.diff(q, 2, axis=0) * rate * rate
        assert np.all(np.abs(acc) <= ctrl.model.acceleration + 1e-6)


def test_slide_motion_segments_limits_and_contact(ctrl):
    a = _slide((-0.1, 0.05), (0.1, 0.05))
    m = ctrl.trajectory_for(a, ctrl.home_configuration())
    assert isinstance(m, Motion), m
    assert [s.label for s in m.segments] == ["approach", "descend", "slide", "lift"]
    assert [s.contact for s in m.segments] == [False, True, True, True]  # down into the cloth, slide, out and up
    for s in m.segments:
        _check_limits(ctrl, s.trajectory)
    for prev, nxt in zip(m.segments, m.segments[1:]):  # continuous, at rest between segments
        np.testing.assert_allclose(prev.trajectory.positions[-1], nxt.trajectory.positions[0], atol=1e-12)
        assert nxt.start == pytest.approx(prev.end)
    (t0, t1), = m.contact_intervals  # one contact
    slide = m.segment("slide")
    assert (t0, t1) == pytest.approx((m.segment("descend").start, m.segment("lift").end))
    # the descent does not stop where it meets the cloth: it slows to the press speed there and goes on to
    # press depth; the lift likewise leaves the cloth moving; both stop only at their ends
    for label in ("descend", "lift"):
        z = np.array([ctrl.soleplate_pose(q)[2, 3] for q in m.segment(label).trajectory.positions])
        assert min(z[0], z[-1]) == pytest.approx(-a.press_depth, abs=1e-4)
        assert max(z[0], z[-1]) == pytest.approx(LIFT_HEIGHT, abs=1e-4)
        speed = np.abs(np.diff(z)) * ctrl.rate  # between successive samples
        crossing = np.flatnonzero((z[:-1] > 0.0) != (z[1:] > 0.0))
        assert len(crossing) == 1 and speed[crossing[0]] >= 0.02, (label, speed[crossing])  # moving through it
        inside = (z[:-1] <= 0.0) & (z[1:] <= 0.0)
        assert speed[inside].max() <= 1.05 * ctrl.motion.press_speed, (label, speed[inside].max())
    # along the slide the sole stays flat, on the wrinkle axis, on the line, at or above press depth
    for q in slide.trajectory.positions[::10]:
        T = ctrl.soleplate_pose(q)
        assert tilt_deg(T) < 2.0
        assert abs(math.remainder(yaw_of(T) - a.yaw, 2 * math.pi)) < math.radians(2.0)
        assert abs(T[1, 3] - 0.05) < 0.002 and -0.01 - 0.002 < T[2, 3] < 0.002
    end = ctrl.soleplate_pose(m.final_positions)
    assert pose_error(end, np.array([[math.cos(a.yaw), -math.sin(a.yaw), 0, 0.1],
                                     [math.sin(a.yaw), math.cos(a.yaw), 0, 0.05],
                                     [0, 0, 1, LIFT_HEIGHT], [0, 0, 0, 1]]))[0] < 0.002  # flat cloth: the least lift
    joined = m.joined()
    assert joined.duration == pytest.approx(m.duration)
    _check_limits(ctrl, joined)


def test_static_press_holds_at_depth_for_the_press_time(ctrl):
    a = IronAction("static", (0.05, -0.1), (0.05, -0.1), math.pi / 2, 0.008, 1.5, 0.1)
    m = ctrl.trajectory_for(a, ctrl.home_configuration())
    assert m.ok
    press = m.segment("press")
    z = np.array([ctrl.soleplate_pose(q)[2, 3] for q in press.trajectory.positions])
    at_depth = np.abs(z + 0.008) < 1e-4
    assert at_depth.sum() / 100.0 >= 1.5 - 1e-9
    assert z.min() > -0.008 - 0.002 and at_depth.all()  # pressed in by the descent, pressed out by the lift
    down, up = (np.array([ctrl.soleplate_pose(q)[2, 3] for q in m.segment(k).trajectory.positions[[0, -1]]])
                for k in ("descend", "lift"))
    assert down == pytest.approx([LIFT_HEIGHT, -0.008], abs=1e-4)
    assert up == pytest.approx([-0.008, LIFT_HEIGHT], abs=1e-4)


def test_pull_motion_uses_the_free_arm_and_leaves_the_iron_still(ctrl):
    q0 = ctrl.home_configuration()
    pull = PullAction(RIG.pull_arm, 0, (-0.25, 0.0), (-1.0, 0.0), 0.02, 0.02, math.pi)
    m = ctrl.trajectory_for(pull, q0)
    assert m.ok, m
    assert [s.label for s in m.segments] == ["approach", "descend", "grasp", "pull", "release", "lift"]
    assert m.segment("grasp").gripper == "closed" and m.segment("release").gripper == "open"
    iron = ctrl.model.arm_slice(RIG.iron.arm)
    for s in m.segments:
        _check_limits(ctrl, s.trajectory)
        np.testing.assert_allclose(s.trajectory.positions[:, iron], q0[iron][None].repeat(len(s.trajectory.times), 0))
        assert not s.contact
    pulled = ctrl.gripper_pose(m.segment("pull").trajectory.positions[-1])
    assert pulled[:2, 3] == pytest.approx((-0.27, 0.0), abs=0.002)
    wrong_arm = PullAction(RIG.iron.arm, 0, (-0.25, 0.0), (-1.0, 0.0), 0.02, 0.02, math.pi)
    assert not ctrl.trajectory_for(wrong_arm, q0).ok


def test_planner_with_the_real_reach_keeps_only_reachable_actions(ctrl):
    ws = [WrinkleTarget((-0.1, 0.0), (0.1, 0.05), 0.9), WrinkleTarget((1.0, 1.0), (1.1, 1.0), 0.9)]
    plan = plan_ironing(ws, PlannerConfig.for_rig(RIG), RIG, reach=ctrl.reach,
                        work_area={"min": [-2, -2], "max": [2, 2]})
    assert [a.wrinkle for a in plan.actions] == [0]
    assert plan.rejected[0].what == "wrinkle 1" and "cannot reach" in plan.rejected[0].reason
    q = ctrl.home_configuration()
    m = ctrl.trajectory_for(plan.actions[0], q)
    assert m.ok


def test_start_state_outside_limits_and_bad_shapes_are_refused(ctrl):
    q = ctrl.home_configuration()
    q[3] = 5.0
    assert not ctrl.trajectory_for(_slide((0, 0), (0.2, 0)), q).ok
    with pytest.raises(ValueError, match="14 joint positions"):
        ctrl.as_q(np.zeros(7))


def test_a_pull_into_the_iron_arm_is_refused_for_clearance(ctrl):
    q0 = ctrl.home_configuration()
    d, _ = ctrl.clearance.distance(q0)
    assert d > ctrl.motion.arm_clearance  # home is clear
    into_iron = PullAction(RIG.pull_arm, 0, (0.28, -0.2), (1.0, 0.0), 0.02, 0.02, 0.0)
    result = ctrl.trajectory_for(into_iron, q0)
    assert not result.ok and "arms would come within" in result.reason
    park = ctrl.soleplate_pose(q0)[:2, 3]  # right under the parked iron
    check = ctrl.reach.check_grasp((park[0], park[1]), 0.0, 0.05)
    assert not check.ok and "arms would come within" in check.describe()


def test_pull_planner_with_the_real_reach_avoids_the_iron_side(ctrl):
    from skills.planning import BumpTarget, plan_pulls

    # Long axis along y, nearer the +x edge (the iron's side): the pull goes to the -x edge or is refused.
    bump = BumpTarget((0.1, 0.0), (0.05, 0.02), math.pi / 2, 0.015, 1e-4)
    plan = plan_pulls([bump], None, None, RIG, reach=ctrl.reach)
    for a in plan.actions:
        assert a.direction[0] < 0
        assert ctrl.trajectory_for(a, ctrl.home_configuration()).ok
    assert len(plan.actions) + len(plan.rejected) == 1


def test_driver_limits_tighten_the_controller_limits():
    from drivers.base import JointLimits

    names = ("right_e1", "right_s0")
    limits = JointLimits(names, np.array([0.0, -1.7]), np.array([2.5, 1.7]), np.array([0.5, 0.8]),
                         np.array([1.0, 1.0]))
    c = BaxterController(RIG, limits=limits)
    e1, s0 = JOINT_NAMES.index("right_e1"), JOINT_NAMES.index("right_s0")
    assert (c.model.lower[e1], c.model.upper[e1], c.model.velocity[e1]) == (0.0, 2.5, 0.5)
    assert c.model.velocity[s0] == 0.8 and c.model.acceleration[s0] == 1.0
    m = c.trajectory_for(_slide((-0.1, 0.0), (0.1, 0.0)), c.home_configuration())
    assert m.ok, m
    for s in m.segments:
        _check_limits(c, s.trajectory)
    with pytest.raises(ValueError, match="acceleration"):
        BaxterController(RIG, acceleration=np.zeros(14))


@pytest.mark.parametrize("depth, time_s, speed, word", [(0.05, 1.0, 0.1, "press depth"), (0.01, 60.0, 0.1, "press time"),
                                                        (0.01, 1.0, 0.0, "slide speed"),
                                                        (float("nan"), 1.0, 0.1, "non-finite")])
def test_actions_beyond_the_safe_bounds_are_refused(ctrl, depth, time_s, speed, word):
    a = IronAction("slide", (-0.1, 0.0), (0.1, 0.0), 0.0, depth, time_s, speed)
    result = ctrl.trajectory_for(a, ctrl.home_configuration())
    assert not result.ok and word in result.reason


def test_a_planned_sequence_keeps_the_iron_off_the_cloth_except_in_contact(ctrl):
    ws = [WrinkleTarget((-0.20, -0.10), (-0.05, -0.12), 0.92), WrinkleTarget((0.05, 0.05), (0.22, 0.12), 0.85),
          WrinkleTarget((-0.10, 0.12), (-0.04, 0.15), 0.74), WrinkleTarget((0.10, -0.18), (0.25, -0.15), 0.81)]
    plan = plan_ironing(ws, PlannerConfig.for_rig(RIG), RIG, reach=ctrl.reach)
    assert len(plan.actions) == 4 and not plan.rejected
    q = ctrl.home_configuration()
    for a in plan.actions:
        m = ctrl.trajectory_for(a, q)
        assert m.ok, m
        np.testing.assert_allclose(m.segments[0].trajectory.positions[0], q)
        for s in m.segments:
            z = np.array([ctrl.soleplate_pose(p)[2, 3] for p in s.trajectory.positions[::5]])
            if s.contact:
                assert z.min() >= -a.press_depth - 0.002
            else:
                assert z.min() >= -1e-4, (a.label, s.label, z.min())
        q = m.final_positions


def test_lift_off_from_the_middle_of_a_press(ctrl):
    a = IronAction("static", (0.0, 0.0), (0.0, 0.0), math.pi / 2, 0.01, 1.0, 0.1)
    m = ctrl.trajectory_for(a, ctrl.home_configuration())
    press = m.segment("press").trajectory
    q_mid = press.positions[len(press.times) // 2]  # at depth: a halt arrives here
    assert ctrl.soleplate_pose(q_mid)[2, 3] == pytest.approx(-0.01, abs=1e-3)
    up = ctrl.lift_off(q_mid)
    assert up.ok and [s.label for s in up.segments] == ["lift"] and up.segments[0].contact
    _check_limits(ctrl, up.segments[0].trajectory)
    T0, T1 = ctrl.soleplate_pose(q_mid), ctrl.soleplate_pose(up.final_positions)
    assert T1[2, 3] == pytest.approx(LIFT_MAX, abs=1e-3)  # a halt lifts the iron to the highest lift
    assert np.linalg.norm(T1[:2, 3] - T0[:2, 3]) < 0.002  # straight up, not dragged across the cloth
    z = [ctrl.soleplate_pose(q)[2, 3] for q in up.segments[0].trajectory.positions]
    assert np.all(np.diff(z) > -1e-4)
    assert ctrl.lift_off(up.final_positions).duration == 0.0  # already clear: nothing to do


def test_a_planned_pull_moves_the_gripper_tip_by_the_planned_distance(ctrl):
    from skills.planning import BumpTarget, plan_pulls

    # the default scenario's second bump: 12 mm high, 20 mm across, long axis along x (pulled along -y)
    bump = BumpTarget((-0.06, -0.13), (0.045, 0.02), 0.0, 0.012, 5e-5)
    plan = plan_pulls([bump], {"min": [-0.30, -0.25], "max": [0.30, 0.25]}, PlannerConfig.for_rig(RIG), RIG,
                      reach=ctrl.reach, motions=ctrl)
    assert plan.actions, plan.rejected
    (a, m), (park, _) = plan.steps  # the free arm pulls (no iron rest involved), then goes back to its park
    assert park.label == f"park the {RIG.pull_arm} arm"
    assert a.distance > a.excess  # the overshoot
    assert m.ok and a.arm == RIG.pull_arm, m
    held = [s for s in m.segments if s.label in ("grasp", "pull")]  # the gripper is closed during these
    assert [s.gripper for s in held] == ["closed", None] and m.segment("release").gripper == "open"
    tips = np.concatenate([[ctrl.gripper_pose(q)[:3, 3] for q in s.trajectory.positions] for s in held])
    moved = tips[-1, :2] - tips[0, :2]
    assert np.linalg.norm(moved) == pytest.approx(a.distance, abs=5e-4)
    assert moved / np.linalg.norm(moved) == pytest.approx(a.direction, abs=0.01)
    assert tips[:, 2].max() < ctrl.motion.grasp_height + 0.002  # it keeps the cloth pinched all along
    assert tips[0, :2] == pytest.approx(a.grasp, abs=1e-3)


def test_clearance_check_finds_the_first_sample_inside_the_margin(ctrl):
    # The pull arm moves in joint space from home to a posture with its gripper under the parked iron:
    # conservative advancement checks few samples but must report exactly the first one too close.
    q0 = ctrl.home_configuration()
    park = ctrl.soleplate_pose(q0)[:3, 3]
    from skills.control.poses import gripper_down_pose

    res = ctrl.grip_ik.solve(gripper_down_pose(park[0], park[1], park[2] - 0.02, 0.0), q0, max_iterations=300)
    assert res.reached
    path = q0[None] + (res.q - q0)[None] * np.linspace(0.0, 1.0, 400)[:, None]
    exact = np.array([ctrl.clearance.distance(q)[0] for q in path])
    first = int(np.flatnonzero(exact < ctrl.clearance.margin)[0])
    hit = ctrl.clearance.first_violation(path)
    assert hit is not None and hit[0] == first and hit[1] == pytest.approx(exact[first], abs=1e-5)
    assert ctrl.clearance.first_violation(path[: first]) is None


def test_robot_time_of_the_six_wrinkle_layout_is_within_six_seconds_a_wrinkle(ctrl):
    # bench/control.py's 6-wrinkle layout, 1 s presses, optimal order (simulated robot time, deterministic)
    ws = [WrinkleTarget((-0.20, -0.10), (-0.05, -0.12), 0.92), WrinkleTarget((0.05, 0.05), (0.22, 0.12), 0.85),
          WrinkleTarget((-0.10, 0.12), (-0.04, 0.15), 0.74), WrinkleTarget((0.10, -0.18), (0.25, -0.15), 0.81),
          WrinkleTarget((-0.25, 0.02), (-0.22, 0.20), 0.66), WrinkleTarget((0.00, -0.05), (0.06, -0.02), 0.58)]
    plan = plan_ironing(ws, PlannerConfig.for_rig(RIG, press_time=1.0), RIG, reach=ctrl.reach)
    assert len(plan.actions) == 6 and not plan.rejected
    q, total = ctrl.home_configuration(), 0.0
    for a in plan.actions:
        m = ctrl.trajectory_for(a, q)
        assert m.ok, m
        for s in m.segments:
            _check_limits(ctrl, s.trajectory)
        total += m.duration
        q = m.final_positions
    assert total / len(ws) <= 6.0, total


def test_a_slide_whose_overrun_cannot_be_done_is_done_with_a_shorter_one(ctrl, monkeypatch):
    w = WrinkleTarget((-0.147, -0.193), (0.204, -0.25), 0.9)  # along the near edge
    a = plan_ironing([w], PlannerConfig.for_rig(RIG), RIG, reach=ctrl.reach).actions[0]
    assert a.kind == "slide" and a.length > a.target_length + 0.05
    q0 = ctrl.home_configuration()
    # its start's overrun was refused on the way down at the 5 cm lift; at 3 cm it is done as planned, so the
    # refusal is made here: the slide as planned, and only it, cannot be done
    planned = ctrl._iron_motion
    monkeypatch.setattr(ctrl, "_iron_motion", lambda b, q, surface=None, lift_extra=0.0: (
        Unreachable("refused as planned (test)", segment="descend") if (b.start, b.end) == (a.start, a.end)
        else planned(b, q, surface, lift_extra)))
    assert not ctrl._iron_motion(a, q0).ok
    m = ctrl.trajectory_for(a, q0)
    assert m.ok and "overrun shortened" in m.note
    slide = m.segment("slide").trajectory.positions
    xy = np.array([ctrl.soleplate_pose(q)[:2, 3] for q in (slide[0], slide[-1])])
    (c0, c1) = np.asarray(a.covers)
    u = (c1 - c0) / np.linalg.norm(c1 - c0)
    s_start, s_end = (xy - c0) @ u
    assert s_start <= 1e-3 and s_end >= np.linalg.norm(c1 - c0) - 1e-3  # the whole wrinkle is still slid over


def test_a_slide_the_wrist_cannot_follow_is_run_the_other_way(ctrl):
    w = WrinkleTarget((-0.088, -0.022), (-0.258, -0.205), 0.9)
    a = plan_ironing([w], PlannerConfig.for_rig(RIG), RIG, reach=ctrl.reach).actions[0]
    q0 = ctrl.home_configuration()
    assert not ctrl._iron_motion(a, q0).ok  # as planned the wrist would change IK branch mid-slide
    m = ctrl.trajectory_for(a, q0)
    assert m.ok and "other way" in m.note
    slide = m.segment("slide").trajectory.positions
    T0, T1 = ctrl.soleplate_pose(slide[0]), ctrl.soleplate_pose(slide[-1])
    (c0, c1) = np.asarray(a.covers)
    u = (c1 - c0) / np.linalg.norm(c1 - c0)
    s_start, s_end = (T0[:2, 3] - c0) @ u, (T1[:2, 3] - c0) @ u
    assert s_start >= np.linalg.norm(c1 - c0) - 1e-3 and s_end <= 1e-3  # from the plan's far end, over it all
    assert math.cos(yaw_of(T0) - a.yaw) < -0.99  # with its V-point leading the other way


def test_each_planned_pull_takes_the_quicker_of_the_two_pinches(ctrl):
    """The parallel gripper pinches the same at yaw and yaw + 180 deg: the plan takes the one the wrist reaches
    sooner from where the arm is (two bumps of ``ironing sim random 1``: the first yaw that the reach check
    passed turned the wrist 192 deg between the pulls, a 2.2 s approach)."""
    from dataclasses import replace

    from skills.planning import BumpTarget, plan_pulls
    from skills.planning.actions import ParkAction, PullAction

    bumps = [BumpTarget((0.064, -0.086), (0.098, 0.060), -0.682, 0.0103, 1.8e-4),
             BumpTarget((-0.157, 0.055), (0.047, 0.018), 1.445, 0.0210, 9.8e-5)]
    cfg = PlannerConfig.for_rig(RIG, iron_arm_pulls=False)
    plan = plan_pulls(bumps, {"min": [-0.30, -0.25], "max": [0.30, 0.25]}, cfg, RIG, reach=ctrl.reach, motions=ctrl)
    assert len(plan.actions) == 2, plan.rejected
    q = ctrl.home_configuration()
    for a, m in plan.steps:
        if isinstance(a, PullAction):
            turned = replace(a, yaw=math.remainder(a.yaw + math.pi, 2 * math.pi))
            other = ctrl.trajectory_for(turned, q)
            if other.ok:
                back = ctrl.trajectory_for(ParkAction(a.arm), other.final_positions)
                mine = ctrl.trajectory_for(ParkAction(a.arm), m.final_positions)
                assert m.duration + mine.duration <= other.duration + back.duration + 1e-9
        q = m.final_positions


def _presses_apart_in_yaw(ctrl):
    """Two presses 1.3 rad apart in yaw: the joints after the first, the second, and its sole pose at lift height."""
    first = ctrl.trajectory_for(IronAction("static", (0.05, -0.1), (0.05, -0.1), math.pi / 2, 0.01, 2.0, 0.1),
                                ctrl.home_configuration())
    q = first.final_positions
    b = IronAction("static", (-0.1, 0.0), (-0.1, 0.0), 0.3, 0.01, 2.0, 0.1)
    return q, b, ctrl.soleplate_pose(ctrl.trajectory_for(b, q).segment("descend").trajectory.positions[0])


def test_an_approach_that_would_dip_goes_over_in_joint_space(ctrl):
    # two presses 1.3 rad apart in yaw, at lift height: the straight joint-space line between them bows below
    # the floor, so the approach was a Cartesian line turning the yaw (3.5 s); up 3 cm, a straight joint-space
    # move and down again (or one curve over, without stopping: the quickest) is quicker, and keeps the floor and
    # the cloth's clearance all along
    q, b, target = _presses_apart_in_yaw(ctrl)
    assert ctrl.paths.joint_approach(ctrl.iron_tool, q, target, 0.4, 0.0) is None  # the straight line dips
    line = ctrl.paths.approach(ctrl.iron_tool, q, target, 0.4, "test", "approach", 0.0)
    m = ctrl.trajectory_for(b, q)
    approach = m.segment("approach")
    assert approach.duration < ctrl._seconds(line) - 0.5, (approach.duration, ctrl._seconds(line))
    z = np.array([ctrl.soleplate_pose(p)[2, 3] for p in approach.trajectory.positions])
    assert LIFT_HEIGHT + 0.01 < z.max() <= LIFT_HEIGHT + max(ARCH_RAISES) + 2e-3  # over the floor, not higher
    assert z.min() >= TRANSIT_CLEARANCE - 1e-6  # as every joint-space transit, no lower than the floor
    assert ctrl.sole_clearance.first_violation(approach.trajectory.positions, ClothSurface()) is None
    _check_limits(ctrl, approach.trajectory)
    raised = ctrl.paths.raised_approach(ctrl.iron_tool, q, target, 0.4, 0.0)
    assert raised is not None and approach.duration <= ctrl._seconds(raised) + 1e-9  # the quickest route


def test_an_arched_approach_is_one_curve_over_the_floor_without_a_stop(ctrl):
    # the same two presses: each arched route is one piece, a smooth curve in joint space from the lift pose
    # of the one to that of the other, over the floor at every waypoint, and once timed it does not stop on the way
    q, b, target = _presses_apart_in_yaw(ctrl)
    routes = ctrl.paths.arched_approaches(ctrl.iron_tool, q, target, 0.4, 0.0)
    assert routes, "no arched route over the floor"
    for route in routes:
        assert len(route) == 1  # one piece: timed from rest to rest once
        waypoints = route[0][0]
        np.testing.assert_allclose(waypoints[0], q, atol=1e-12)
        end = ctrl.soleplate_pose(waypoints[-1])
        assert pose_error(end, target)[0] < 2e-3 and pose_error(end, target)[1] < 2.0
        z = np.array([ctrl.soleplate_pose(w)[2, 3] for w in waypoints])
        assert z.min() >= TRANSIT_CLEARANCE - 1e-6 and z.max() > LIFT_HEIGHT + 0.01
        assert np.all(waypoints >= ctrl.model.lower - 1e-9) and np.all(waypoints <= ctrl.model.upper + 1e-9)
        times, pos = ctrl._time(route[0])
        speed = np.max(np.abs(np.diff(pos, axis=0)), axis=1) * ctrl.rate
        assert np.all(speed[5:-5] > 1e-3)  # moving all the way between its ends
    # the straight line's one alternative over the floor stops twice on the way (up, across, down)
    assert len(ctrl.paths.raised_approach(ctrl.iron_tool, q, target, 0.4, 0.0)) == 3


def test_a_descent_from_higher_when_the_straight_approach_dips_and_that_is_quicker(ctrl, monkeypatch):
    # after two presses, a slide and a press at (0.15, -0.15), yaw 0: the straight joint-space line to 3 cm over a slide at (-0.15, -0.1),
    # yaw 90 deg, tilts a corner of the sole into the cloth's margin, and the raised approach stops twice; to
    # 1-2 cm higher the straight line keeps clear, and with the longer descent the action is quicker
    from skills.control.controller import HIGHER_DESCENTS
    from skills.control.motion_plan import iron_plan

    import skills.control.controller as controller

    surface = ClothSurface()
    q = ctrl.home_configuration()
    monkeypatch.setattr(controller, "HIGHER_DESCENTS", ())  # the posture reached without them
    for a in (IronAction("static", (0.05, -0.1), (0.05, -0.1), math.pi / 2, 0.01, 1.2, 0.2),
              IronAction("static", (-0.1, 0.0), (-0.1, 0.0), 0.3, 0.01, 1.2, 0.2),
              IronAction("slide", (0.0, 0.1), (0.2, 0.05), math.atan2(-0.05, 0.2), 0.01, 1.2, 0.2),
              IronAction("static", (0.15, -0.15), (0.15, -0.15), 0.0, 0.01, 1.2, 0.2)):
        q = ctrl.trajectory_for(a, q, surface=surface).final_positions
    monkeypatch.undo()
    b = IronAction("slide", (-0.15, -0.1), (-0.15, 0.15), math.pi / 2, 0.01, 1.2, 0.2)
    standard = ctrl._with_branches(iron_plan(b, ctrl.iron_tool, ctrl.motion, (LIFT_HEIGHT, LIFT_HEIGHT)), q,
                                   ctrl.clearance, surface)
    assert standard.ok and not standard.segment("approach").straight_in_joint_space()
    m = ctrl.trajectory_for(b, q, surface=surface)
    assert m.ok and m.duration < standard.duration - 0.2, (m.duration, standard.duration)
    approach, descend = m.segment("approach").trajectory, m.segment("descend").trajectory
    assert m.segment("approach").straight_in_joint_space()
    top = ctrl.soleplate_pose(descend.positions[0])[2, 3]
    assert min(abs(top - (LIFT_HEIGHT + dh)) for dh in HIGHER_DESCENTS) < 2e-3
    assert ctrl.sole_clearance.first_violation(approach.positions, surface) is None
    assert max(tilt_deg(ctrl.soleplate_pose(p)) for p in descend.positions) <= 2.0
    _check_limits(ctrl, descend)


def test_the_reach_seed_grid_is_built_once_a_process_for_the_same_rig_and_tool():
    """A second controller of the same rig reuses the first one's seed grid (read-only: no caller can change
    it); another rig gets its own."""
    first, second = BaxterController(RIG), BaxterController(RIG)
    iron = first.tool("iron")
    a = first.reach.nearest_seeds(iron, (0.1, 0.0), 0.0)
    b = second.reach.nearest_seeds(second.tool("iron"), (0.1, 0.0), 0.0)
    assert a and all(x is y for x, y in zip(a, b))
    with pytest.raises(ValueError):
        a[0][0] = 0.0
    moved = BaxterController(Rig(work_area_min=(-0.3, -0.3), work_area_max=(0.3, 0.2)))
    c = moved.reach.nearest_seeds(moved.tool("iron"), (0.1, 0.0), 0.0)
    assert c and not any(x is y for x, y in zip(a, c))


def test_a_lift_raised_for_the_next_approach_when_that_is_quicker(ctrl, monkeypatch):
    # two presses (layout of the look-ahead's measurement): from the first one's 3 cm lift the straight
    # joint-space line to the second dips, and its route over the floor stops on the way; from a lift 1-2 cm
    # higher the line keeps clear, and the pair is quicker. The chain stays consistent and checked. The rule on
    # unblended motions (blended, the approach's end is not on its line: tests/control/test_blend.py)
    import skills.planning.iteration as iteration

    monkeypatch.setattr(ctrl, "blend", False)
    from skills.planning.ironing import IroningPlan

    a = IronAction("static", (0.006, 0.162), (0.006, 0.162), -2.236, 0.01, 1.2, 0.2, wrinkle=0)
    b = IronAction("static", (0.224, -0.068), (0.224, -0.068), -0.482, 0.01, 1.2, 0.2, wrinkle=1)
    surface = ClothSurface()

    def steps():
        plan = iteration._ironing_motions(IroningPlan((a, b)), iteration._WithSurface(ctrl, surface),
                                          ctrl.home_configuration(), RIG, False)
        return [m for _, m in plan.steps]

    with monkeypatch.context() as m:
        m.setattr(iteration, "LOOKAHEAD_LIFTS", ())
        plain = steps()
    ahead = steps()
    assert len(plain) == len(ahead) == 2
    assert not plain[1].segment("approach").straight_in_joint_space()
    assert ahead[1].segment("approach").straight_in_joint_space()
    assert sum(s.duration for s in ahead) < sum(s.duration for s in plain) - 0.2
    top = ctrl.soleplate_pose(ahead[0].final_positions)[2, 3]
    assert LIFT_HEIGHT + 5e-3 < top <= LIFT_MAX + 1e-6
    assert np.allclose(ahead[1].segments[0].trajectory.positions[0], ahead[0].final_positions)
    lift = ahead[0].segment("lift").trajectory
    assert max(tilt_deg(ctrl.soleplate_pose(p)) for p in lift.positions) <= 2.0
    assert ctrl.sole_clearance.first_violation(ahead[1].segment("approach").trajectory.positions, surface) is None
    _check_limits(ctrl, lift)
