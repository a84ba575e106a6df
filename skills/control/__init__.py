"""The PlaCo whole-body Baxter controller: IK, motions and trajectories for iron and pull actions.

Entry point: :class:`BaxterController` (``trajectory_for(action, q_start)``,
``home_configuration()``, ``soleplate_pose(q)``, ``reach``).
"""

from .baxter_model import JOINT_NAMES, SOLE_FRAME, BaxterModel, arm_joints, gripper_frame
from .controller import BaxterController
from .ik import ANGLE_TOLERANCE, POSITION_TOLERANCE, FrameIK, IKResult
from .motion_plan import MotionConfig
from .motions import Motion, MotionResult, MotionSegment, Unreachable
from .reachability import BaxterReach, reachability_map

__all__ = [
    "ANGLE_TOLERANCE", "BaxterController", "BaxterModel", "BaxterReach", "FrameIK", "IKResult", "JOINT_NAMES",
    "Motion", "MotionConfig", "MotionResult", "MotionSegment", "POSITION_TOLERANCE", "SOLE_FRAME", "Unreachable",
    "arm_joints", "gripper_frame", "reachability_map",
]
