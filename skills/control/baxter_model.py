"""Baxter loaded into PlaCo, placed in the table frame, with the iron's soleplate as a frame.

The URDF is example-robot-data's (``drivers.robot_model.baxter_urdf_text``).
Two edits are made to its text before loading, both invisible to anyone who
computes forward kinematics from the original file:

- visual elements are removed (the controller never renders; loading the
  meshes costs about 2 s, without them about 0.04 s);
- a fixed link ``iron_sole`` is attached to the iron hand at
  ``rig.iron.T_hand_sole()``, so the soleplate pose PlaCo solves for is
  exactly ``T_table_hand @ T_hand_sole`` -- the pose the simulated robot
  computes with pinocchio from the same joint positions.

PlaCo adds a floating base; it is set to ``rig.T_table_base()`` and masked,
so PlaCo's world frame *is* the table frame.
"""

from __future__ import annotations

import functools
import re

import numpy as np
import placo

from drivers.rig import Rig
from drivers.robot_model import baxter_urdf_path, baxter_urdf_text

ARM_JOINT_SUFFIXES = ("s0", "s1", "e0", "e1", "w0", "w1", "w2")
SOLE_FRAME = "iron_sole"
LIMIT_SLACK = 1e-5  # rad: how far beyond a joint limit an IK solution may land by the solver's numerics

# Baxter publishes no acceleration limits; these are conservative values
# (rad/s^2) for smooth position-controlled motion: shoulder/elbow, then wrist.
DEFAULT_ACCELERATION = {"s0": 2.0, "s1": 2.0, "e0": 2.0, "e1": 2.0, "w0": 4.0, "w1": 4.0, "w2": 4.0}


def arm_joints(arm: str) -> tuple[str, ...]:
    """The seven joint names of one arm (``right_s0`` ... ``right_w2``)."""
    if arm not in ("left", "right"):
        raise ValueError(f"arm must be 'left' or 'right', not {arm!r}")
    return tuple(f"{arm}_{s}" for s in ARM_JOINT_SUFFIXES)


JOINT_NAMES: tuple[str, ...] = arm_joints("right") + arm_joints("left")


def gripper_frame(arm: str) -> str:
    """The frame between the gripper's finger tips (z out of the gripper)."""
    return f"{arm}_gripper"


@functools.lru_cache(maxsize=8)
def _urdf_with_sole(hand_frame: str, offset: tuple, rpy: tuple) -> str:
    text = re.sub(r"<visual.*?</visual>", "", baxter_urdf_text(), flags=re.S)
    sole = (
        f'<link name="{SOLE_FRAME}"/>'
        f'<joint name="{SOLE_FRAME}_joint" type="fixed"><parent link="{hand_frame}"/>'
        f'<child link="{SOLE_FRAME}"/>'
        f'<origin xyz="{offset[0]!r} {offset[1]!r} {offset[2]!r}" rpy="{rpy[0]!r} {rpy[1]!r} {rpy[2]!r}"/></joint>'
    )
    return text.replace("</robot>", sole + "</robot>", 1)


class BaxterModel:
    """A PlaCo ``RobotWrapper`` of Baxter whose world frame is the table frame.

    Joint vectors exchanged with callers are 14 values in :data:`JOINT_NAMES`
    order (right arm, then left arm); head and fingers stay at zero.
    """

    def __init__(self, rig: Rig):
        self.rig = rig
        text = _urdf_with_sole(rig.iron.hand_frame, tuple(float(v) for v in rig.iron.offset),
                               tuple(float(v) for v in rig.iron.rpy))
        self.robot = placo.RobotWrapper(str(baxter_urdf_path().parent), placo.Flags.ignore_collisions, text)
        self.robot.set_T_world_fbase(rig.T_table_base())
        self.joint_names = JOINT_NAMES
        self.q_index = np.array([self.robot.get_joint_offset(n) for n in JOINT_NAMES])
        v_index = np.array([self.robot.get_joint_v_offset(n) for n in JOINT_NAMES])
        limits = np.array([self.robot.get_joint_limits(n) for n in JOINT_NAMES])
        self.lower = limits[:, 0].copy()
        self.upper = limits[:, 1].copy()
        self.velocity = np.asarray(self.robot.model.velocityLimit)[v_index].copy()
        self.acceleration = np.array([DEFAULT_ACCELERATION[n.split("_", 1)[1]] for n in JOINT_NAMES])
        self.robot.update_kinematics()

    def arm_slice(self, arm: str) -> slice:
        """Where one arm's joints sit in a 14-vector."""
        return slice(0, 7) if arm == "right" else slice(7, 14)

    def set_q(self, q: np.ndarray) -> None:
        self.robot.state.q[self.q_index] = q
        self.robot.update_kinematics()

    def get_q(self) -> np.ndarray:
        return np.array(self.robot.state.q[self.q_index])

    def pose(self, frame: str, q: np.ndarray | None = None) -> np.ndarray:
        """4x4 pose of ``frame`` in the table frame (at ``q`` if given, else at the current state)."""
        if q is not None:
            self.set_q(q)
        return np.array(self.robot.get_T_world_frame(frame))

    def within_limits(self, q: np.ndarray, tol: float = 1e-9) -> bool:
        return bool(np.all(q >= self.lower - tol) and np.all(q <= self.upper + tol))

    def onto_limits(self, q: np.ndarray, slack: float = LIMIT_SLACK) -> np.ndarray:
        """``q`` with the joints that are at most ``slack`` beyond a limit put on it: the QP's own numerical
        slack (PlaCo keeps limits to ~1e-7 rad), which a driver checking strictly would refuse. Farther
        beyond is left as it is, for the limit checks to refuse."""
        out = np.array(q, float)
        low = (out < self.lower) & (out >= self.lower - slack)
        high = (out > self.upper) & (out <= self.upper + slack)
        out[low], out[high] = self.lower[low], self.upper[high]
        return out
