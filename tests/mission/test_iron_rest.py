"""The iron rest: the iron arm sets the hot iron down, pulls with its bare gripper, and takes the iron back."""

from __future__ import annotations

import math

import numpy as np
import py_trees
import pytest
from py_trees.common import Status

from drivers.errors import CommandRefused
from skills.act import ExecutePull
from skills.planning import ClothSurface, ParkAction, PullAction, PullPlan, RestAction
from skills.resources import controller_of

BB = py_trees.blackboard.Blackboard
BUMP = """\
    format: ironing-scenario/1
    seed: 4
    cloth: {size: [0.60, 0.50], albedo: {base: 0.7, texture: weave, contrast: 0.05}}
    bumps:
      - {center: [0.20, -0.15], sigma: [0.05, 0.02], angle_deg: 0, height: 0.012}
"""


def test_opening_the_iron_hand_away_from_the_rest_is_refused(rig):
    with pytest.raises(CommandRefused, match="drop the hot iron"):
        rig.drivers.robot.set_gripper(rig.world.rig.iron.arm, False)
    assert not rig.world.truth()["iron_on_rest"]


def test_the_iron_arm_pulls_with_the_iron_on_its_rest_and_takes_it_back(make_rig):
    rig = make_rig(BUMP)
    c = controller_of(rig.drivers)
    arm = rig.world.rig.iron.arm
    q = c.as_q(rig.drivers.robot.joint_state())
    surface = ClothSurface()
    pull = PullAction(arm, 0, (0.20, -0.23), (0.0, -1.0), 0.01, 0.004, -math.pi / 2)
    steps = []
    for action, on_rest in ((RestAction("set_down", arm), False), (pull, True), (RestAction("take_back", arm), True),
                            (ParkAction(c.pull_arm), False)):
        m = c.trajectory_for(action, q, iron_on_rest=on_rest, surface=surface)
        assert m.ok, m
        steps.append((action, m))
        q = m.final_positions
    BB.set("/plan", PullPlan((pull,), (), tuple(steps), surface))
    behaviour = rig.setup(ExecutePull("execute", plan="/plan", done="/done", skipped="/skipped"))
    seen_on_rest = []
    status = rig.run(behaviour, 60.0, stop=lambda: seen_on_rest.append(rig.world.truth()["iron_on_rest"]) and False)
    assert status == Status.SUCCESS, behaviour.feedback_message
    truth = rig.world.truth()
    assert any(seen_on_rest) and not truth["iron_on_rest"] and not c.iron_on_rest  # down, then back in the hand
    assert [p["grasp"] for p in truth["pulls"]] == [pytest.approx(list(pull.grasp), abs=0.005)]
    assert truth["iron_contact"]["count"] == 0 and truth["scorch_marks"] == []
    assert np.linalg.norm(rig.world.sole_pose[:3, 3] - c.soleplate_pose(c.home_configuration())[:3, 3]) < 0.002


def test_the_iron_is_set_down_without_a_retreat_and_taken_back_to_its_park(make_rig):
    """Setting the iron down ends with the bare hand above the rest (the iron arm's pull starts from there: no
    retreat to the park and approach from it); taking it back ends at the iron's park, where the next scan wants it."""
    rig = make_rig(BUMP)
    c = controller_of(rig.drivers)
    arm = rig.world.rig.iron.arm
    home = c.home_configuration()
    down = c.trajectory_for(RestAction("set_down", arm), home, surface=ClothSurface())
    assert down.ok, down
    assert [s.label for s in down.segments] == ["approach", "descend", "release", "lift"]
    above_rest = rig.world.rig.iron_rest.T_table_sole()[:3, 3] + [0.0, 0.0, 0.03]
    assert np.linalg.norm(c.soleplate_pose(down.final_positions)[:3, 3] - above_rest) < 0.002
    back = c.trajectory_for(RestAction("take_back", arm), down.final_positions, iron_on_rest=True,
                            surface=ClothSurface())
    assert back.ok, back
    assert [s.label for s in back.segments] == ["approach", "descend", "grasp", "lift", "retreat"]
    assert np.max(np.abs(back.final_positions - home)) < 1e-6
