"""Where the arms wait: the home posture between actions (the iron parked at its side of the work area,
the pulling gripper outside the other side), solved once by IK."""

from __future__ import annotations

import numpy as np

from drivers.rig import Rig

from .motion_plan import MotionConfig, Tool
from .poses import gripper_down_pose, sole_pose

# Nominal arm posture (s0 s1 e0 e1 w0 w1 w2) of the right arm reaching forward
# and down over the table; the left arm mirrors it (s0, e0, w0, w2 negated).
NOMINAL_RIGHT = np.array([0.6, -0.5, 0.0, 1.6, 0.0, 0.5, 0.0])
MIRROR = np.array([-1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
PARK_INSET = 0.05  # m: the iron's home is this far inside the work area's edge on the iron arm's side
PARK_HEIGHT = 0.15  # m above the cloth: the iron's home
# Where the pulling gripper waits: (distance outside the work area's side edge, height), first reachable.
# 20 cm out and 25 cm up keeps 5 cm between the arms while the iron works the near corner on that side
# (measured: 10 cm out left 3.3 cm of overlap there).
PULL_PARKS = ((0.20, 0.25), (0.10, 0.20))
GRIPPER_YAWS = (0.0, np.pi / 2, np.pi, -np.pi / 2)


def nominal_posture() -> np.ndarray:
    """Both arms in the nominal posture, as a 14-vector (right arm first)."""
    q = np.zeros(14)
    q[:7], q[7:] = NOMINAL_RIGHT, NOMINAL_RIGHT * MIRROR
    return q


def solve_home(rig: Rig, m: MotionConfig, iron: Tool, grip: Tool, start: np.ndarray) -> np.ndarray:
    """The rest posture between actions.

    Iron arm: sole flat ``PARK_HEIGHT`` above the work area's edge on its own side
    (``PARK_INSET`` inside it), V-point away from the robot, so that the pulling
    arm can reach the middle of the cloth. Pull arm: gripper down at the first of
    ``PULL_PARKS`` (outside the work area's side edge on its own side) and
    ``GRIPPER_YAWS`` that the IK reaches. An arm whose home pose is out of reach
    falls back to the work area's centre (iron) or keeps ``start``'s posture.
    """
    cx = 0.5 * (rig.work_area_min[0] + rig.work_area_max[0])
    cy = 0.5 * (rig.work_area_min[1] + rig.work_area_max[1])
    forward = float(rig.robot_base_yaw)
    q = start.copy()
    park_x = rig.work_area_max[0] - PARK_INSET if iron.arm == "right" else rig.work_area_min[0] + PARK_INSET
    for x in (park_x, cx):
        res = iron.ik.solve(sole_pose(x, cy, m.surface_z + PARK_HEIGHT, forward), q, max_iterations=300)
        if res.reached:
            q = res.q
            break
    sign = -1.0 if grip.arm == "left" else 1.0
    edge = rig.work_area_min[0] if grip.arm == "left" else rig.work_area_max[0]
    for out, height in PULL_PARKS:
        for yaw in GRIPPER_YAWS:
            res = grip.ik.solve(gripper_down_pose(edge + sign * out, cy, m.surface_z + height, yaw), q,
                                max_iterations=300)
            if res.reached:
                return res.q
    return q
