"""The contact monitor: outside a planned contact, a sole that meets the cloth's bound is a fault (issue 12)."""

from __future__ import annotations

from dataclasses import replace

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
