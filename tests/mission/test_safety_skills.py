"""The safety rules of the mission skills, against the simulated world's ground truth."""

from __future__ import annotations

import math

import py_trees
import pytest
from py_trees.common import Status

from skills.act import ExecuteIron
from skills.planning import IronAction, IroningPlan
from skills.planning.surface import LIFT_HEIGHT
from skills.resources import controller_of
from skills.safety import SafeStop, sole_height
from skills.scan import CaptureLights

from .conftest import ONE_WRINKLE

BB = py_trees.blackboard.Blackboard


def press(x=0.07, y=0.065, seconds=3.0, depth=0.010):
    return IronAction("static", (x, y), (x, y), math.atan2(0.03, 0.10), depth, seconds, 0.1)


def execute_iron(rig, action, **params):
    BB.set("/plan", IroningPlan(actions=(action,)))
    return rig.setup(ExecuteIron("execute", plan="/plan", done="/done", skipped="/skipped", **params))


def test_static_press_irons_the_wrinkle_under_the_sole_and_lifts(rig):
    behaviour = execute_iron(rig, press(seconds=3.5))
    assert rig.run(behaviour, 60.0) == Status.SUCCESS
    assert [d["action"] for d in BB.get("/done")] == ["iron wrinkle 0"]
    wrinkle = rig.world.truth()["wrinkles"][0]
    assert wrinkle["max_height"] < 0.0015  # the middle, under the sole, is flattened
    assert rig.world.truth()["scorch_marks"] == []
    assert sole_height(controller_of(rig.drivers), rig.drivers.robot) == pytest.approx(LIFT_HEIGHT, abs=1e-3)


def test_halting_mid_press_lifts_the_iron_within_half_a_second(rig):
    behaviour = execute_iron(rig, press(seconds=4.0))
    assert rig.run(behaviour, 60.0, stop=lambda: rig.world.iron_contact().pressed) == Status.RUNNING
    t_halt = rig.clock.now()
    behaviour.stop(Status.INVALID)  # what halting the tree does
    assert behaviour.last_lift == "lifting"
    while rig.world.iron_contact().touching:
        rig.clock.advance(0.01)
        assert rig.clock.now() - t_halt <= 0.5, "the iron stayed on the cloth after the halt"


def test_dwell_watchdog_lifts_a_press_that_rests_too_long(rig):
    behaviour = execute_iron(rig, press(seconds=7.0), dwell_limit=2.0)
    assert rig.run(behaviour, 60.0) == Status.FAILURE
    assert "dwell watchdog" in behaviour.feedback_message
    rig.settle(1.0)
    truth = rig.world.truth()
    assert truth["scorch_marks"] == []
    assert truth["max_dwell"] <= 2.0
    assert not rig.world.iron_contact().touching


def test_pause_lifts_the_iron_and_resume_redoes_the_action(rig):
    behaviour = execute_iron(rig, press(seconds=3.5))
    rig.run(behaviour, 60.0, stop=lambda: rig.world.iron_contact().pressed)
    behaviour.pause()
    rig.settle(1.0)  # paused: nothing ticks, the lift runs
    assert not rig.world.iron_contact().touching
    assert rig.run(behaviour, 60.0) == Status.SUCCESS
    assert [d["action"] for d in BB.get("/done")] == ["iron wrinkle 0"]
    assert rig.world.truth()["iron_contact"]["count"] == 2  # the interrupted press and the full one


def test_dead_lamp_is_named_and_the_lamps_are_left_off(make_rig):
    rig = make_rig(ONE_WRINKLE + "    faults:\n      - {device: lights, kind: dead, light: 2, at_s: 0.0}\n")
    behaviour = rig.setup(CaptureLights("lights", light_images="/imgs", references="/refs"))
    assert rig.run(behaviour, 5.0) == Status.FAILURE
    assert "lights/light 2" in behaviour.feedback_message and "dead lamp" in behaviour.feedback_message
    assert rig.drivers.lights.states() == (False, False)


def test_capture_lights_gives_two_images_and_references(rig):
    behaviour = rig.setup(CaptureLights("lights", light_images="/imgs", references="/refs"))
    assert rig.run(behaviour, 5.0) == Status.SUCCESS
    images, refs = BB.get("/imgs"), BB.get("/refs")
    assert [f.lights for f in images] == [(True, False), (False, True)]
    assert [f.lights for f in refs] == [(True, False), (False, True)]


def test_safe_stop_never_moves_a_robot_stopped_by_an_estop_until_the_operator_resets_it(make_rig):
    rig = make_rig(ONE_WRINKLE + "    faults:\n      - {device: robot, kind: estop, at_s: 4.0, for_s: 1.0}\n")
    behaviour = execute_iron(rig, press(seconds=4.0))
    assert rig.run(behaviour, 60.0) == Status.FAILURE  # the e-stop came while the iron was down
    assert rig.world.iron_contact().touching and not rig.world.iron_hot
    q = rig.drivers.robot.joint_state().positions.copy()
    stop = rig.setup(SafeStop("stop", timeout=5.0))
    assert rig.run(stop, 1.0) == Status.FAILURE
    assert "e-stop" in stop.feedback_message and "reset" in stop.feedback_message
    rig.settle(3.0)  # released: the robot stays stopped, the heater off, and SafeStop still moves nothing
    assert not rig.world.estop and not rig.world.iron_hot
    assert rig.run(stop, 1.0) == Status.FAILURE
    rig.settle(1.0)
    assert (rig.drivers.robot.joint_state().positions == q).all() and rig.world.iron_contact().touching
    rig.drivers.robot.reset()  # the operator's step
    assert rig.run(stop, 10.0) == Status.SUCCESS
    assert not rig.world.iron_contact().touching
    assert rig.world.truth()["scorch_marks"] == []


def test_a_dwell_limit_that_cannot_protect_the_cloth_is_refused_at_setup(rig):
    import pytest

    from skills.base import SetupError

    for limit, margin in ((1e9, 1.0), (6.0, -1.0), (2.0, 2.0), (float("nan"), 1.0)):
        BB.set("/plan", IroningPlan(actions=(press(),)))
        behaviour = ExecuteIron("execute", plan="/plan", done="/done", skipped="/skipped",
                                dwell_limit=limit, lift_margin=margin)
        with pytest.raises(SetupError, match="dwell_limit"):
            rig.setup(behaviour)
