"""Where the arms wait: the home posture between actions (``Rig.iron_park``, ``Rig.pull_park``), solved once
by IK."""

from __future__ import annotations

import numpy as np

from drivers.rig import Rig

from .motion_plan import MotionConfig, Tool
from .poses import gripper_down_pose, sole_pose

# Nominal arm posture (s0 s1 e0 e1 w0 w1 w2) of the right arm reaching forward
# and down over the table; the left arm mirrors it (s0, e0, w0, w2 negated).
NOMINAL_RIGHT = np.array([0.6, -0.5, 0.0, 1.6, 0.0, 0.5, 0.0])
MIRROR = np.array([-1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
# Fallback when the rig's park of the pulling gripper is out of reach: (distance outside the work area's side
# edge, height).
PULL_PARKS = ((0.10, 0.20),)
GRIPPER_YAWS = (0.0, np.pi / 2, np.pi, -np.pi / 2)


def nominal_posture() -> np.ndarray:
    """Both arms in the nominal posture, as a 14-vector (right arm first)."""
    q = np.zeros(14)
    q[:7], q[7:] = NOMINAL_RIGHT, NOMINAL_RIGHT * MIRROR
    return q


def solve_home(rig: Rig, m: MotionConfig, iron: Tool, grip: Tool, start: np.ndarray) -> np.ndarray:
    """The rest posture between actions.

    Iron arm: sole flat at ``rig.iron_park_point``, V-point away from the robot.
    Pull arm: gripper down at ``rig.pull_park_point`` (else at ``PULL_PARKS``
    outside the work area's side edge on its own side), at the first of
    ``GRIPPER_YAWS`` that the IK reaches. An arm whose park is out of reach falls back to 15 cm above
    the work area's centre (iron) or keeps ``start``'s posture.
    """
    cx = 0.5 * (rig.work_area_min[0] + rig.work_area_max[0])
    cy = 0.5 * (rig.work_area_min[1] + rig.work_area_max[1])
    forward = float(rig.robot_base_yaw)
    q = start.copy()
    for x, y, z in (rig.iron_park_point, (cx, cy, 0.15)):
        res = iron.ik.solve(sole_pose(x, y, m.surface_z + z, forward), q, max_iterations=300)
        if res.reached:
            q = res.q
            break
    sign = -1.0 if grip.arm == "left" else 1.0
    edge = rig.work_area_min[0] if grip.arm == "left" else rig.work_area_max[0]
    parks = [tuple(rig.pull_park_point)] + [(edge + sign * out, cy, height) for out, height in PULL_PARKS]
    for x, y, z in parks:
        for yaw in GRIPPER_YAWS:
            res = grip.ik.solve(gripper_down_pose(x, y, m.surface_z + z, yaw), q, max_iterations=300)
            if res.reached:
                return res.q
    return q
