"""Baxter's ROS interface as the Baxter SDK uses it: topic names, message types, constants.

Sources: RethinkRobotics/baxter_interface (``robot_enable.py``, ``limb.py``,
``gripper.py``, ``settings.py``) and the message definitions of
RethinkRobotics/baxter_common (``baxter_core_msgs/msg``).
"""

from __future__ import annotations

SIDES = ("left", "right")
ARM_JOINTS = ("s0", "s1", "e0", "e1", "w0", "w1", "w2")
JOINT_NAMES = tuple(f"{side}_{j}" for side in SIDES for j in ARM_JOINTS)

# robot_enable.py
STATE = ("/robot/state", "baxter_core_msgs/AssemblyState")
ENABLE = ("/robot/set_super_enable", "std_msgs/Bool")
RESET = ("/robot/set_super_reset", "std_msgs/Empty")
STOP = ("/robot/set_super_stop", "std_msgs/Empty")
# AssemblyState.estop_button / estop_source
ESTOP_BUTTON_UNPRESSED, ESTOP_BUTTON_PRESSED, ESTOP_BUTTON_UNKNOWN, ESTOP_BUTTON_RELEASED = 0, 1, 2, 3
ESTOP_SOURCE_NONE, ESTOP_SOURCE_USER, ESTOP_SOURCE_UNKNOWN, ESTOP_SOURCE_FAULT, ESTOP_SOURCE_BRAIN = 0, 1, 2, 3, 4

# limb.py
JOINT_STATES = ("/robot/joint_states", "sensor_msgs/JointState")
JOINT_COMMAND_TYPE = "baxter_core_msgs/JointCommand"
FLOAT64 = "std_msgs/Float64"
POSITION_MODE, VELOCITY_MODE, TORQUE_MODE, RAW_POSITION_MODE = 1, 2, 3, 4  # JointCommand.mode
DEFAULT_SPEED_RATIO = 0.3  # limb.set_joint_position_speed: "The default ratio is 0.3"
JOINT_ANGLE_TOLERANCE = 0.008726646  # settings.py: rad, when a position move counts as arrived
DEFAULT_COMMAND_TIMEOUT = 0.2  # limb.exit_control_mode: s without a command before the joints hold


def joint_command(side: str) -> str:
    return f"/robot/limb/{side}/joint_command"


def speed_ratio(side: str) -> str:
    return f"/robot/limb/{side}/set_speed_ratio"


def command_timeout(side: str) -> str:
    return f"/robot/limb/{side}/joint_command_timeout"


# rosapi (RobotWebTools/rosbridge_suite, started with rosbridge_websocket.launch): the time of the ROS side
GET_TIME = ("/rosapi/get_time", "rosapi/GetTime")  # request {}, response {"time": {"secs", "nsecs"}}


# gripper.py
END_EFFECTOR_COMMAND = "baxter_core_msgs/EndEffectorCommand"
END_EFFECTOR_STATE = "baxter_core_msgs/EndEffectorState"
END_EFFECTOR_PROPERTIES = "baxter_core_msgs/EndEffectorProperties"
CMD_CALIBRATE, CMD_CONFIGURE, CMD_GO, CMD_RESET, CMD_STOP = "calibrate", "configure", "go", "reset", "stop"
STATE_FALSE, STATE_TRUE, STATE_UNKNOWN = 0, 1, 2  # EndEffectorState tristate fields
POSITION_CLOSED, POSITION_OPEN = 0.0, 100.0
ELECTRIC_GRIPPER = 2  # EndEffectorProperties.ui_type
#: Gripper.set_parameters(defaults=True) for the electric gripper (valid_parameters())
ELECTRIC_DEFAULTS = {"velocity": 50.0, "moving_force": 40.0, "holding_force": 30.0, "dead_zone": 5.0}
#: the gripper base sits 0.025 m past the hand, the finger tips 0.02 m past the finger length beyond it
#: (rethink_ee_description/urdf/electric_gripper/rethink_electric_gripper.xacro)
GRIPPER_BASE_OFFSET, FINGER_TIP_EXTRA = 0.025, 0.02


def gripper(side: str, what: str) -> str:
    """``/robot/end_effector/<side>_gripper/<what>`` (command, state, properties)."""
    return f"/robot/end_effector/{side}_gripper/{what}"
