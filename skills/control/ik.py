"""Inverse kinematics of one frame on one Baxter arm with a PlaCo ``KinematicsSolver``.

Tasks and constraints (kept apart, as in PlaCo's examples):

- a soft frame task on the tool frame (soleplate or gripper), position and
  orientation both weighted 1 (metres and radians);
- a weak posture task (weight 1e-6) pulling the arm towards a nominal
  posture, which only resolves the arm's redundancy while far from the
  target. A weight of 1e-3 left 9 mm of error in prototypes (environment.md),
  and even 1e-6 left 7.7 mm at some mid-table poses where the arm's Jacobian
  is poorly conditioned (measured), so when the iterations stall short
  of the target it is switched off for the last ones: there the seed (the
  previous waypoint) fixes the redundancy;
- joint position limits, and PlaCo's joint velocity limits with the
  solver's ``dt`` (0.1 s) turning them into a bound on each iteration's
  step: that keeps iterations from far seeds on one IK branch (without it,
  full Gauss-Newton steps bounced off the joint limits and stalled 7-10 cm
  away). Near the solution the bound is dropped: with it on, iterations
  stalled 11.6 mm from poses in the middle of the table, from three seeds,
  with no joint at a limit, and converged to 1e-5 mm with it off (measured
  with placo 0.10.2). So :meth:`FrameIK.solve` runs step-bounded until within
  ``POLISH_RADIUS`` (or stalled), then unbounded, then without posture. The joint velocities and
  accelerations of the motion itself are guaranteed on the final samples by
  the time parameterisation (``timing.py``). A *hard* frame task together
  with velocity limits made the QP infeasible (environment.md), hence a soft one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import placo

from .baxter_model import BaxterModel, arm_joints
from .poses import pose_error

POSITION_TOLERANCE = 0.002  # m: beyond this a pose is reported unreachable
ANGLE_TOLERANCE = 2.0  # deg
POLISH_RADIUS = 0.02  # m: closer than this the per-iteration step bound is dropped


@dataclass(frozen=True)
class IKResult:
    """Outcome of one IK solve: the 14-joint solution and the remaining error."""

    q: np.ndarray
    position_error: float  # m
    angle_error: float  # deg
    iterations: int

    @property
    def reached(self) -> bool:
        """True when within the controller's tolerance (2 mm, 2 deg)."""
        return self.position_error <= POSITION_TOLERANCE and self.angle_error <= ANGLE_TOLERANCE


class FrameIK:
    """Puts ``frame`` at a target pose by moving only ``arm``'s joints."""

    def __init__(self, model: BaxterModel, arm: str, frame: str, posture: np.ndarray, *,
                 dt: float = 0.1, posture_weight: float = 1e-6):
        self.model = model
        self.arm = arm
        self.frame = frame
        robot = model.robot
        self.solver = placo.KinematicsSolver(robot)
        self.solver.mask_fbase(True)
        active = set(arm_joints(arm))
        for name in robot.joint_names():
            if name not in active:
                self.solver.mask_dof(name)
        self.solver.enable_joint_limits(True)
        self.solver.enable_velocity_limits(True)
        self.solver.dt = dt
        self.posture = self.solver.add_joints_task()
        self.posture_weight = posture_weight
        self.posture.configure("posture", "soft", posture_weight)
        self.set_nominal(posture)
        self.task = self.solver.add_frame_task(frame, np.eye(4))
        self.task.configure(frame, "soft", 1.0, 1.0)

    def set_nominal(self, q: np.ndarray) -> None:
        """The posture the arm is pulled towards (from a 14-vector)."""
        self.nominal = np.array(q, float)
        self.set_posture(q)

    def set_posture(self, q: np.ndarray) -> None:
        """Target of the posture task, from a 14-vector (for this solve)."""
        sl = self.model.arm_slice(self.arm)
        self.posture.set_joints({n: float(v) for n, v in zip(arm_joints(self.arm), q[sl])})

    def step(self, T_target: np.ndarray) -> None:
        """One solver iteration towards ``T_target`` from the model's current state."""
        self.task.T_world_frame = T_target
        self.solver.solve(True)
        self.model.robot.update_kinematics()

    def solve(self, T_target: np.ndarray, q_seed: np.ndarray, *, max_iterations: int = 60,
              position_tol: float = 2e-5, angle_tol: float = 0.01, stay_near_seed: bool = False) -> IKResult:
        """Iterate from ``q_seed`` until the error is below the (tight) tolerances or stops falling.

        Returns the best state found; ``reached`` tells whether it is within
        2 mm / 2 deg. Never raises on an unreachable pose. With
        ``stay_near_seed`` the posture task pulls towards the seed instead of
        the nominal posture: along a path (seed = previous waypoint) that keeps
        the arm's redundant motion from wandering between waypoints.
        """
        model = self.model
        if stay_near_seed:
            self.set_posture(q_seed)
        model.set_q(q_seed)
        self.task.T_world_frame = T_target
        best_q = model.get_q()
        best = pose_error(np.array(model.robot.get_T_world_frame(self.frame)), T_target)
        it = 0
        stall = 0
        phase = 0  # 0: step-bounded with posture, 1: unbounded with posture, 2: unbounded without posture
        for it in range(1, max_iterations + 1):
            self.solver.solve(True)
            model.robot.update_kinematics()
            err = pose_error(np.array(model.robot.get_T_world_frame(self.frame)), T_target)
            score, best_score = err[0] + np.radians(err[1]) * 0.1, best[0] + np.radians(best[1]) * 0.1
            if score < best_score - 1e-7:
                best, best_q, stall = err, model.get_q(), 0
            else:
                stall += 1
            if err[0] <= position_tol and err[1] <= angle_tol:
                break
            if phase == 0 and (score < POLISH_RADIUS or stall >= 3):
                phase, stall = 1, 0
                self.solver.enable_velocity_limits(False)
            elif phase == 1 and stall >= 3:
                phase, stall = 2, 0
                self.posture.configure("posture", "soft", 0.0)
            elif stall >= 5:
                break
        self.solver.enable_velocity_limits(True)
        self.posture.configure("posture", "soft", self.posture_weight)
        if stay_near_seed:
            self.set_posture(self.nominal)
        return IKResult(model.onto_limits(best_q), best[0], best[1], it)
