"""BaxterRosbridge against an in-process rosbridge v2 server on a real WebSocket (tests/drivers/rosbridge_server.py)."""

from __future__ import annotations

import time

import numpy as np
import pytest

from drivers.base import JointTrajectory, TrajectoryState
from drivers.baxter.rosbridge import JOINT_NAMES, BaxterRosbridge, baxter_arm_limits
from drivers.errors import CommandRefused, DeviceFault, DeviceTimeout, DeviceUnavailable
from drivers.lifecycle import State
from drivers.registry import DriverContext

from .rosbridge_server import RosbridgeServer

RIGHT = "/robot/limb/right/joint_command"
LEFT = "/robot/limb/left/joint_command"


def eventually(check, timeout: float = 2.0):
    """Bounded real-time wait for something the socket delivers asynchronously."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            result = check()
            if result:
                return result
        except (DeviceTimeout, KeyError):
            pass
        if time.monotonic() > deadline:
            raise AssertionError("condition not met in time")
        time.sleep(0.002)


@pytest.fixture
def server():
    s = RosbridgeServer()
    yield s
    s.close()


@pytest.fixture
def robot(server, sim_clock):
    r = BaxterRosbridge.from_params("robot", {"host": "127.0.0.1", "port": server.port, "rate": 100},
                                    DriverContext(clock=sim_clock))
    r.bring_up()
    server.publish("/robot/joint_states", {"name": list(JOINT_NAMES), "position": [0.0] * 14,
                                           "velocity": [0.0] * 14, "effort": [0.0] * 14})
    eventually(lambda: r.joint_state())
    yield r
    r.shutdown()


def _commands(server, topic=RIGHT):
    return [m["msg"] for m in server.messages("publish", topic)]


def _barrier(server, robot):
    """Everything the robot sent before this call has reached the server (one socket keeps order)."""
    topic = "/robot/end_effector/left_gripper/command"
    n = len(server.messages("publish", topic))
    robot.set_gripper("left", False)
    assert server.wait_for(lambda rec: len([m for m in rec if m.get("topic") == topic and m["op"] == "publish"]) > n)


def test_bring_up_advertises_subscribes_and_enables(server, robot):
    ops = [(m["op"], m["topic"], m.get("type")) for m in server.received if m["op"] in ("advertise", "subscribe")]
    assert sorted(ops) == sorted([
        ("advertise", "/robot/set_super_enable", "std_msgs/Bool"),
        ("advertise", LEFT, "baxter_core_msgs/JointCommand"),
        ("advertise", RIGHT, "baxter_core_msgs/JointCommand"),
        ("advertise", "/robot/end_effector/left_gripper/command", "baxter_core_msgs/EndEffectorCommand"),
        ("advertise", "/robot/end_effector/right_gripper/command", "baxter_core_msgs/EndEffectorCommand"),
        ("subscribe", "/robot/state", "baxter_core_msgs/AssemblyState"),
        ("subscribe", "/robot/joint_states", "sensor_msgs/JointState"),
    ])
    assert [m["msg"] for m in server.messages("publish", "/robot/set_super_enable")] == [{"data": True}]
    assert not robot.estopped()
    assert robot.joint_state().positions.shape == (14,)


def test_a_trajectory_is_streamed_at_the_rate_on_the_sim_clock(server, robot, sim_clock):
    tr = JointTrajectory(("right_s0", "right_e1"), np.array([0.0, 0.05]), np.array([[0.0, 0.0], [0.05, 0.05]]),
                         label="iron 1: approach")
    robot.execute(tr)
    for _ in range(5):
        sim_clock.advance(0.01)
    assert robot.poll_trajectory().state is TrajectoryState.SUCCEEDED
    _barrier(server, robot)
    got = _commands(server)
    assert [m["names"] for m in got] == [["right_s0", "right_e1"]] * 6
    assert all(m["mode"] == 1 for m in got)
    assert np.allclose([m["command"] for m in got], [[0.01 * k, 0.01 * k] for k in range(6)])
    assert _commands(server, LEFT) == []


def test_both_arms_get_their_own_commands(server, robot, sim_clock):
    tr = JointTrajectory(("left_w2", "right_w2"), np.array([0.0, 0.02]), np.array([[0.0, 0.0], [0.02, -0.02]]))
    robot.execute(tr)
    sim_clock.advance(0.01)
    sim_clock.advance(0.01)
    _barrier(server, robot)
    assert np.allclose([m["command"] for m in _commands(server, LEFT)], [[0.0], [0.01], [0.02]])
    assert np.allclose([m["command"] for m in _commands(server, RIGHT)], [[0.0], [-0.01], [-0.02]])


@pytest.mark.parametrize("names, times, positions, reason", [
    (("right_s1",), [0.0, 1.0], [[0.0], [1.2]], r"right_s1 = 1.200 rad at t = 1.00 s is outside its limits"),
    (("right_s0",), [0.0, 0.1], [[0.0], [0.5]], r"right_s0 needs 5.00 rad/s at t = 0.00 s, over its limit 1.50"),
    (("right_s0",), [0.0, 2.0], [[0.3], [0.3]], r"starts 0.300 rad away from the measured joint state"),
    (("right_x9",), [0.0, 1.0], [[0.0], [0.0]], r"unknown joints right_x9"),
])
def test_unsafe_trajectories_are_refused_and_nothing_is_sent(server, robot, names, times, positions, reason):
    with pytest.raises(CommandRefused, match=reason):
        robot.execute(JointTrajectory(names, np.array(times), np.array(positions)))
    _barrier(server, robot)
    assert _commands(server) == []


def test_gripper_commands_are_end_effector_commands(server, robot):
    robot.set_gripper("right", True)
    robot.set_gripper("right", False)
    server.wait_for(lambda rec: len([m for m in rec if m.get("topic") == "/robot/end_effector/right_gripper/command"
                                     and m["op"] == "publish"]) == 2)
    msgs = [m["msg"] for m in server.messages("publish", "/robot/end_effector/right_gripper/command")]
    assert msgs == [{"id": 65538, "command": "grip", "args": "", "sender": "ironing", "sequence": 0},
                    {"id": 65538, "command": "release", "args": "", "sender": "ironing", "sequence": 0}]
    with pytest.raises(CommandRefused, match="no 'middle' gripper"):
        robot.set_gripper("middle", True)


def test_estop_mid_trajectory_stops_streaming_and_is_a_fault(server, robot, sim_clock):
    robot.execute(JointTrajectory(("right_s0",), np.array([0.0, 1.0]), np.array([[0.0], [0.5]]), label="slide"))
    sim_clock.advance(0.01)
    server.set_estop(True)
    eventually(robot.estopped)
    sim_clock.advance(0.01)
    with pytest.raises(DeviceFault, match=r"robot: e-stop engaged during trajectory 'slide'"):
        robot.poll_trajectory()
    _barrier(server, robot)
    assert len(_commands(server)) == 2  # at 0.00 s and 0.01 s, none once the e-stop was seen
    for _ in range(5):
        sim_clock.advance(0.01)
    assert robot.poll_trajectory().state is TrajectoryState.FAILED
    _barrier(server, robot)
    assert len(_commands(server)) == 2


def test_connection_loss_mid_trajectory_stops_streaming_and_is_a_timeout(server, robot, sim_clock):
    robot.execute(JointTrajectory(("right_s0",), np.array([0.0, 1.0]), np.array([[0.0], [0.5]]), label="press"))
    sim_clock.advance(0.01)
    server.wait_for(lambda rec: len([m for m in rec if m.get("topic") == RIGHT]) >= 2)
    server.drop()
    eventually(lambda: robot._link_lost)
    sim_clock.advance(0.01)
    with pytest.raises(DeviceTimeout, match=r"robot: rosbridge ws://127.0.0.1:\d+ connection lost during trajectory "
                                            r"'press': streaming stopped"):
        robot.poll_trajectory()
    assert robot.state is State.ERROR
    with pytest.raises(CommandRefused, match="error"):
        robot.set_gripper("left", True)
    server.allow()
    assert robot.recover()
    robot.bring_up()  # a fresh connection, enabled again
    assert server.wait_for(lambda rec: len([m for m in rec if m.get("topic") == "/robot/set_super_enable"
                                            and m["op"] == "publish"]) == 2)
    assert [m["msg"] for m in server.messages("publish", "/robot/set_super_enable")] == [{"data": True}] * 2


def test_cancel_holds_the_measured_position(server, robot, sim_clock):
    robot.execute(JointTrajectory(("right_s0",), np.array([0.0, 1.0]), np.array([[0.0], [0.5]])))
    sim_clock.advance(0.01)
    robot.cancel()
    assert robot.poll_trajectory().state is TrajectoryState.CANCELLED
    sim_clock.advance(0.01)
    _barrier(server, robot)
    assert np.allclose([m["command"] for m in _commands(server)], [[0.0], [0.005], [0.0]])


def test_no_rosbridge_fails_configure_quickly_naming_the_endpoint(sim_clock):
    robot = BaxterRosbridge.from_params("robot", {"host": "127.0.0.1", "port": 9, "connect_timeout": 1.0},
                                        DriverContext(clock=sim_clock))
    t0 = time.monotonic()
    with pytest.raises(DeviceUnavailable, match=r"robot: no rosbridge ws://127.0.0.1:9 within 1.0 s"):
        robot.bring_up()
    assert time.monotonic() - t0 < 5.0
    robot.shutdown()


def test_a_robot_that_does_not_enable_is_a_timeout(sim_clock):
    server = RosbridgeServer(answer_enable=False)
    try:
        robot = BaxterRosbridge.from_params("robot", {"host": "127.0.0.1", "port": server.port,
                                                      "enable_timeout": 0.3}, DriverContext(clock=sim_clock))
        with pytest.raises(DeviceTimeout, match=r"robot: /robot/state did not report enabled within 0.3 s"):
            robot.bring_up()
        robot.shutdown()
    finally:
        server.close()


def test_limits_come_from_the_urdf():
    limits = baxter_arm_limits()
    i = limits.names.index("right_s1")
    assert (limits.lower[i], limits.upper[i]) == pytest.approx((-2.147, 1.047), abs=1e-3)
    assert limits.velocity[limits.names.index("left_w2")] == pytest.approx(4.0)


def test_shutdown_mid_trajectory_holds_the_arms_and_leaves_the_robot_enabled(server, robot, sim_clock):
    robot.execute(JointTrajectory(("right_s0",), np.array([0.0, 1.0]), np.array([[0.0], [0.5]])))
    sim_clock.advance(0.01)
    robot.shutdown()  # an arm unpowered by a disable would sag onto the cloth with the iron
    assert server.wait_for(lambda rec: len([m for m in rec if m.get("topic") == RIGHT and m["op"] == "publish"]) == 3)
    assert np.allclose([m["command"] for m in _commands(server)], [[0.0], [0.005], [0.0]])
    assert [m["msg"] for m in server.messages("publish", "/robot/set_super_enable")] == [{"data": True}]


def test_disable_is_explicit(server, robot):
    robot.disable()
    assert server.wait_for(lambda rec: [m["msg"] for m in rec if m.get("topic") == "/robot/set_super_enable"
                                        and m["op"] == "publish"] == [{"data": True}, {"data": False}])
