"""The contact monitor: outside a planned contact, a sole that meets the cloth's bound is a fault (issue 12)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import py_trees
from py_trees.common import Status

from skills.act import ExecuteIron
from skills.planning import BumpTarget, ClothSurface, IroningPlan
from skills.resources import controller_of

from .test_safety_skills import press

BB = py_trees.blackboard.Blackboard


def _run(rig, plan):
    BB.set("/plan", plan)
    behaviour = rig.setup(ExecuteIron("execute", plan="/plan", done="/done", skipped="/skipped"))
    return behaviour, rig.run(behaviour, 60.0)


def test_a_motion_that_meets_the_cloth_outside_its_contact_fails_and_lifts(rig):
    controller = controller_of(rig.drivers)
    a = press(seconds=1.0)
    motion = controller.trajectory_for(a, controller.as_q(rig.drivers.robot.joint_state()))
    assert motion.ok
    # what the robot is told the cloth is like differs from what it was planned for: a tall fold where the iron
    # passes (a real robot off its path would show the same) -- the monitor must catch it during the approach
    tall = ClothSurface.of([BumpTarget(a.start, (0.08, 0.08), 0.0, 0.06, 1e-3)])
    plan = IroningPlan(actions=(a,), steps=((a, motion),), surface=tall)
    behaviour, status = _run(rig, plan)
    assert status == Status.FAILURE and "unplanned contact" in behaviour.feedback_message
    assert BB.get("/contacts") == 0  # it never reached its planned contact
    rig.settle(1.0)
    assert rig.world.truth()["iron_contact"]["count"] == 0


def test_a_planned_press_counts_one_planned_contact_and_makes_one(rig):
    controller = controller_of(rig.drivers)
    a = press(seconds=1.0)
    motion = controller.trajectory_for(a, controller.as_q(rig.drivers.robot.joint_state()))
    plan = replace(IroningPlan(actions=(a,)), steps=((a, motion),), surface=ClothSurface())
    behaviour, status = _run(rig, plan)
    assert status == Status.SUCCESS and BB.get("/contacts") == 1
    assert rig.world.truth()["iron_contact"]["count"] == 1


def _blended_press(controller, rig):
    a = press(0.1, -0.1, seconds=1.0)
    motion = controller.trajectory_for(a, controller.as_q(rig.drivers.robot.joint_state()), surface=ClothSurface())
    assert motion.ok and motion.segment("approach").blend > 0  # the descent starts while the approach slows down
    return a, motion


def test_a_blended_approach_and_descent_run_as_one_trajectory_each_segment_watched_by_its_own_rule(rig, monkeypatch):
    # sent as one trajectory, the descent's end is in the cloth: a monitor that kept the approach's rule ("clear")
    # past the approach's end would call it an unplanned contact; the press counts one contact and the done record
    # has each segment's time
    controller = controller_of(rig.drivers)
    monkeypatch.setattr(controller, "blend", True)
    a, motion = _blended_press(controller, rig)
    sent = []
    execute = rig.drivers.robot.execute
    rig.drivers.robot.execute = lambda traj: (sent.append(traj.label), execute(traj))[1]
    plan = replace(IroningPlan(actions=(a,)), steps=((a, motion),), surface=ClothSurface())
    behaviour, status = _run(rig, plan)
    assert status == Status.SUCCESS, behaviour.feedback_message
    assert sent == ["iron wrinkle 0: approach + descend", "iron wrinkle 0: press", "iron wrinkle 0: lift"]
    assert BB.get("/contacts") == 1 and rig.world.truth()["iron_contact"]["count"] == 1
    done = BB.get("/done")[0]
    assert done["segments"]["descend"] == pytest.approx(motion.segment("descend").duration, abs=1e-3)
    assert done["robot_time"] == pytest.approx(motion.duration, abs=1e-3)


def test_the_contact_monitor_watches_the_blended_samples(rig, monkeypatch):
    # a cloth bound high enough to meet only the blended end of the approach (the sole coming down as it still
    # moves across): the monitor, on the approach's rule, catches it there, before the planned contact
    controller = controller_of(rig.drivers)
    monkeypatch.setattr(controller, "blend", True)
    a, motion = _blended_press(controller, rig)
    approach = motion.segment("approach")
    own = approach.trajectory.positions[:len(approach.trajectory.positions) - approach.blend]
    mixed = approach.trajectory.positions[len(approach.trajectory.positions) - approach.blend:]
    c = controller.sole_clearance

    def low(positions, surface):
        return min(c.gap(q, surface)[0] for q in positions)

    flat = ClothSurface()
    # raise the bound (the cloth's allowance) until the blended samples meet it and the approach's own do not
    drop = 0.5 * (low(own, flat) + low(mixed, flat))
    assert low(mixed, flat) < drop < low(own, flat)
    raised = ClothSurface(allowance=flat.allowance + drop)
    assert low(own, raised) > 0.0 > low(mixed, raised), (low(own, raised), low(mixed, raised))
    plan = replace(IroningPlan(actions=(a,)), steps=((a, motion),), surface=raised)
    behaviour, status = _run(rig, plan)
    assert status == Status.FAILURE and "unplanned contact: during approach" in behaviour.feedback_message
    assert BB.get("/contacts") == 0


def test_a_lift_blended_into_the_next_approach_runs_on_without_a_stop_and_each_action_is_recorded(rig, monkeypatch):
    # two presses and the park: the first press's lift blends into the second's approach (and that into its
    # descent), the second's lift into the park; every planned contact made once, each action's record its own
    import skills.planning.iteration as iteration
    from drivers.rig import Rig as RigModel

    controller = controller_of(rig.drivers)
    monkeypatch.setattr(controller, "blend", True)
    monkeypatch.setattr(controller, "blend_lifts", True)
    a, b = press(0.1, -0.1, seconds=1.0), replace(press(-0.05, 0.05, seconds=1.0), wrinkle=1)
    q = controller.as_q(rig.drivers.robot.joint_state())
    plan = iteration._ironing_motions(IroningPlan((a, b)), iteration._WithSurface(controller, ClothSurface()), q,
                                      RigModel(), True)
    motions = [m for _, m in plan.steps]
    assert any(m.segments[-1].blend > 0 for m in motions[:-1]), \
        [(s.label, s.blend, s.blended_start) for m in motions for s in m.segments]
    sent = []
    execute = rig.drivers.robot.execute
    rig.drivers.robot.execute = lambda traj: (sent.append(traj.label), execute(traj))[1]
    behaviour, status = _run(rig, replace(plan, surface=ClothSurface()))
    assert status == Status.SUCCESS, behaviour.feedback_message
    assert any(" + " in s and s.split(" + ")[0].endswith("lift") for s in sent), sent  # on into the next step
    assert BB.get("/contacts") == 2 and rig.world.truth()["iron_contact"]["count"] == 2
    done = BB.get("/done")
    assert [d["action"] for d in done] == [m.label for m in motions]
    for d, m in zip(done, motions):
        assert d["robot_time"] == pytest.approx(m.duration, abs=1e-3)


WRINKLE_UNDER_THE_BLENDED_PRESS = """\
    format: ironing-scenario/1
    seed: 3
    cloth: {size: [0.60, 0.50], albedo: {base: 0.7, texture: weave, contrast: 0.05}}
    wrinkles:
      - {p0: [0.05, -0.115], p1: [0.15, -0.085], height: 0.003, width: 0.006}
"""


def test_a_blended_press_irons_the_same_cloth_as_the_unblended_one(make_rig, monkeypatch):
    # the blend (on or off) must not move where or how long the sole presses: the simulator's wrinkle after one
    # press is the same sample for sample (what test_random_layouts[2] hinted at with the blend on was a
    # perception miss at its detection limit, docs/control.md "Blending"), only the approach is shorter
    left, times = [], []
    for on in (False, True):
        rig = make_rig(WRINKLE_UNDER_THE_BLENDED_PRESS)
        controller = controller_of(rig.drivers)
        monkeypatch.setattr(controller, "blend", on)
        a = press(0.1, -0.1, seconds=1.0)  # the wrinkle's midpoint, on its axis
        motion = controller.trajectory_for(a, controller.as_q(rig.drivers.robot.joint_state()), surface=ClothSurface())
        assert motion.ok and (motion.segment("approach").blend > 0) == on
        plan = replace(IroningPlan(actions=(a,)), steps=((a, motion),), surface=ClothSurface())
        behaviour, status = _run(rig, plan)
        assert status == Status.SUCCESS, behaviour.feedback_message
        assert rig.world.truth()["iron_contact"]["count"] == 1 and rig.world.truth()["scorch_marks"] == []
        left.append(np.array(rig.world.cloth.wrinkles[0].amp))
        times.append(motion.duration)
    assert left[0].min() < 0.2  # the press did iron it
    assert np.array_equal(left[0] < 0.5, left[1] < 0.5)  # the same samples ironed
    assert np.max(np.abs(left[0] - left[1])) < 0.02  # as long: the residual within 2% of the height
    assert times[1] < times[0] - 0.05
