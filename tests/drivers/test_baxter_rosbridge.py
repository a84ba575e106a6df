"""BaxterRosbridge against a rosbridge v2 server with an emulated Baxter (drivers/baxter/sim), on a real WebSocket."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest
from websockets.sync.client import connect

from drivers.base import JointTrajectory, TrajectoryState
from drivers.baxter import topics as T
from drivers.baxter.rosbridge import JOINT_NAMES, BaxterRosbridge, baxter_arm_limits
from drivers.baxter.sim import EmulatedBaxter, RosbridgeServer
from drivers.baxter.sim.messages import TYPES
from drivers.errors import CommandRefused, DeviceFault, DeviceTimeout, DeviceUnavailable
from drivers.lifecycle import State
from drivers.registry import DriverContext

RIGHT = "/robot/limb/right/joint_command"
LEFT_GRIPPER = "/robot/end_effector/left_gripper/command"


@pytest.fixture
def emulator(sim_clock):
    server = RosbridgeServer()
    robot = EmulatedBaxter(server, sim_clock)
    yield server, robot
    robot.close()
    server.close()


@pytest.fixture
def make_robot(emulator, sim_clock):
    server, _ = emulator
    made = []

    def make(**params):
        r = BaxterRosbridge.from_params("robot", {"host": "127.0.0.1", "port": server.port, **params},
                                        DriverContext(clock=sim_clock))
        made.append(r)
        return r

    yield make
    for r in made:
        r.shutdown()


@pytest.fixture
def robot(make_robot):
    r = make_robot()
    r.bring_up()
    return r


def _published(server, topic):
    return [m["msg"] for m in server.messages("publish", topic)]


def _barrier(server, robot):
    """Everything the robot sent before this call has reached the server (one socket keeps order)."""
    n = len(server.messages("publish", T.ENABLE[0]))
    robot._publish("enable", {"data": True})
    assert server.wait_for(lambda rec: len([m for m in rec if m.get("topic") == T.ENABLE[0]
                                            and m["op"] == "publish"]) > n)


def _run(sim_clock, robot, limit=3.0, step=0.05):
    while True:
        sim_clock.advance(step)
        status = robot.poll_trajectory()
        if status.state is not TrajectoryState.RUNNING or sim_clock.now() > limit:
            return status


def test_bring_up_advertises_with_queue_1_enables_and_calibrates_the_gripper_by_its_own_id(emulator, robot):
    server, emulated = emulator
    advertised = {m["topic"]: m for m in server.messages("advertise")}
    assert {t: (m["type"], m["queue_size"]) for t, m in advertised.items()} == {
        T.ENABLE[0]: (T.ENABLE[1], 1), T.RESET[0]: (T.RESET[1], 1),
        "/robot/limb/left/joint_command": (T.JOINT_COMMAND_TYPE, 1), RIGHT: (T.JOINT_COMMAND_TYPE, 1),
        LEFT_GRIPPER: (T.END_EFFECTOR_COMMAND, 1)}  # the right arm holds the iron: no gripper there
    subscribed = {m["topic"]: m["queue_length"] for m in server.messages("subscribe")}
    assert subscribed == {T.STATE[0]: 1, T.JOINT_STATES[0]: 1, "/robot/end_effector/left_gripper/state": 1}
    assert emulated.enabled and not robot.estopped()
    assert server.wait_for(lambda rec: len([m for m in rec if m.get("topic") == LEFT_GRIPPER
                                            and m["op"] == "publish"]) >= 2)
    commands = [(m["id"], m["command"]) for m in _published(server, LEFT_GRIPPER)]
    assert commands[:2] == [(65664, "calibrate"), (65664, "configure")]  # the id of the gripper's state
    assert json.loads(_published(server, LEFT_GRIPPER)[1]["args"]) == T.ELECTRIC_DEFAULTS
    assert emulated.grippers["left"]["calibrated"] == T.STATE_TRUE
    assert robot.joint_state().positions.shape == (14,)


def test_a_trajectory_streams_raw_position_commands_and_succeeds_only_once_the_arm_is_there(emulator, robot,
                                                                                            sim_clock):
    server, emulated = emulator
    tr = JointTrajectory(("right_s0", "right_e1"), np.array([0.0, 0.5]), np.array([[0.0, 0.0], [0.3, 0.3]]),
                         label="iron 1: approach")
    robot.execute(tr)
    status = _run(sim_clock, robot)
    assert status.state is TrajectoryState.SUCCEEDED
    end = robot._sent_all_at
    assert sim_clock.now() > end  # the last set-point went out, then a joint state showed the arm there
    q = robot.joint_state().positions
    assert q[JOINT_NAMES.index("right_s0")] == pytest.approx(0.3, abs=T.JOINT_ANGLE_TOLERANCE)
    _barrier(server, robot)
    got = _published(server, RIGHT)
    assert all(m["mode"] == T.RAW_POSITION_MODE and m["names"] == ["right_s0", "right_e1"] for m in got)
    assert got[-1]["command"] == pytest.approx([0.3, 0.3])
    assert _published(server, "/robot/limb/left/joint_command") == []


def test_under_a_sim_clock_every_command_takes_effect_at_the_instant_it_was_sent(emulator, robot, sim_clock):
    """The executive steps the clock faster than real time (0.1 s a tick with --fast): a command the socket
    delivered a tick late would move the arm a tick late, by how busy the machine is (the mission would not
    repeat). Each is taken at the clock's time it was sent, the robot's state of that time read before."""
    _, emulated = emulator
    robot.execute(JointTrajectory(("left_s0",), np.array([0.0, 0.45]), np.array([[0.0], [0.3]])))
    start = sim_clock.now()
    assert _run(sim_clock, robot, step=0.1).state is TrajectoryState.SUCCEEDED
    assert [round(c["t"] - start, 6) for c in emulated.commands] == [0.0, 0.1, 0.2, 0.3, 0.4, 0.5]
    assert robot._joints_stamp == pytest.approx(sim_clock.now())


def test_an_arm_that_does_not_arrive_fails_naming_the_joint(emulator, robot, sim_clock):
    _, emulated = emulator
    emulated.blocked = True
    robot.execute(JointTrajectory(("right_s0",), np.array([0.0, 0.3]), np.array([[0.0], [0.2]]), label="press"))
    with pytest.raises(DeviceTimeout, match=r"trajectory 'press' sent, but the arm did not arrive within 1.0 s: "
                                            r"right_s0 is 0.2000 rad from its last point"):
        _run(sim_clock, robot)
    assert robot.poll_trajectory().state is TrajectoryState.FAILED
    assert robot.state is State.ACTIVE  # the link is fine: no reconnect needed


def test_position_mode_sets_the_speed_ratio_first(emulator, make_robot, sim_clock):
    server, emulated = emulator
    robot = make_robot(command_mode="position", speed_ratio=0.8)
    robot.bring_up()
    assert server.wait_for(lambda rec: all(emulated.speed_ratio[s] == 0.8 for s in T.SIDES))
    robot.execute(JointTrajectory(("left_w2",), np.array([0.0, 0.2]), np.array([[0.0], [0.1]])))
    assert _run(sim_clock, robot).state is TrajectoryState.SUCCEEDED
    assert {c["mode"] for c in emulated.commands} == {T.POSITION_MODE}


@pytest.mark.parametrize("names, times, positions, reason", [
    (("right_s1",), [0.0, 1.0], [[0.0], [1.2]], r"right_s1 = 1.200 rad at t = 1.00 s is outside its limits"),
    (("right_s0",), [0.0, 0.1], [[0.0], [0.5]], r"right_s0 needs 5.00 rad/s at t = 0.00 s, over its limit 1.50"),
    (("right_s0",), [0.0, 2.0], [[0.3], [0.3]], r"starts 0.300 rad away from the measured joint state"),
    (("right_x9",), [0.0, 1.0], [[0.0], [0.0]], r"unknown joints right_x9"),
])
def test_unsafe_trajectories_are_refused_and_nothing_is_sent(emulator, robot, names, times, positions, reason):
    server, _ = emulator
    with pytest.raises(CommandRefused, match=reason):
        robot.execute(JointTrajectory(names, np.array(times), np.array(positions)))
    _barrier(server, robot)
    assert _published(server, RIGHT) == []


def test_stale_joint_states_are_not_used(emulator, make_robot, sim_clock):
    server, emulated = emulator
    robot = make_robot(fresh_wait=0.2)
    robot.bring_up()
    emulated.publish_joint_states = False
    sim_clock.advance(0.5)
    with pytest.raises(DeviceTimeout, match=r"/robot/joint_states is 0.\d\d s old \(limit 0.10 s\)"):
        robot.joint_state()
    with pytest.raises(DeviceTimeout, match="old"):  # nor is a trajectory started without a fresh one
        robot.execute(JointTrajectory(("right_s0",), np.array([0.0, 1.0]), np.array([[0.0], [0.1]])))
    _barrier(server, robot)
    assert _published(server, RIGHT) == []


def test_gripper_commands_are_the_sdks_go_with_a_position(emulator, robot):
    server, emulated = emulator
    robot.set_gripper("left", True)
    robot.set_gripper("left", False)
    assert server.wait_for(lambda rec: len([m for m in rec if m.get("topic") == LEFT_GRIPPER
                                            and m["op"] == "publish"]) >= 4)
    go = [m for m in _published(server, LEFT_GRIPPER) if m["command"] == "go"]
    assert [(m["id"], json.loads(m["args"])) for m in go] == [(65664, {"position": 0.0}), (65664, {"position": 100.0})]
    assert [m["sequence"] for m in go] == sorted({m["sequence"] for m in go})
    assert emulated.grippers["left"]["position"] == 100.0
    with pytest.raises(CommandRefused, match="no gripper configured on the right arm"):
        robot.set_gripper("right", True)
    with pytest.raises(CommandRefused, match="no 'middle' gripper"):
        robot.set_gripper("middle", True)


def test_an_uncalibrated_gripper_refuses_position_commands(make_robot):
    robot = make_robot(grippers={"left": {"finger_length": 0.075, "calibrate": False}})
    robot.bring_up()
    assert robot.gripper_tip_offset("left") == pytest.approx(0.025 + 0.075 + 0.02)
    with pytest.raises(DeviceFault, match="left gripper is not calibrated"):
        robot.set_gripper("left", True)


def test_estop_stops_streaming_and_only_the_operators_reset_brings_the_robot_back(emulator, robot, sim_clock):
    server, emulated = emulator
    robot.execute(JointTrajectory(("right_s0",), np.array([0.0, 1.0]), np.array([[0.0], [0.5]]), label="slide"))
    sim_clock.advance(0.05)
    emulated.press_estop()
    assert server.wait_for(lambda rec: True) and _wait(robot.estopped)
    sim_clock.advance(0.01)
    with pytest.raises(DeviceFault, match=r"robot: e-stop engaged during trajectory 'slide'"):
        robot.poll_trajectory()
    _barrier(server, robot)
    sent = len(_published(server, RIGHT))
    for _ in range(5):
        sim_clock.advance(0.01)
    _barrier(server, robot)
    assert len(_published(server, RIGHT)) == sent  # nothing after the e-stop
    with pytest.raises(CommandRefused, match="the e-stop button is still pressed"):
        robot.reset()
    emulated.release_estop()
    assert _wait(lambda: robot._assembly["estop_button"] == T.ESTOP_BUTTON_RELEASED)
    assert robot.estopped()  # released, but still stopped
    with pytest.raises(DeviceFault, match="reset \\(the operator's step\\) first"):
        robot.enable()
    for _ in range(20):
        sim_clock.advance(0.01)
    assert _published(server, T.RESET[0]) == []  # the driver never resets by itself
    robot.reset()
    assert emulated.enabled and not emulated.stopped and not robot.estopped()


def test_connection_loss_mid_trajectory_is_a_timeout_and_the_robot_reconnects(emulator, robot, sim_clock):
    server, _ = emulator
    robot.execute(JointTrajectory(("right_s0",), np.array([0.0, 1.0]), np.array([[0.0], [0.5]]), label="press"))
    sim_clock.advance(0.01)
    server.drop()
    assert _wait(lambda: robot._link_lost)
    assert robot.health() == f"robot: rosbridge ws://127.0.0.1:{server.port} connection lost"
    sim_clock.advance(0.01)
    with pytest.raises(DeviceTimeout, match=r"robot: rosbridge ws://127.0.0.1:\d+ connection lost during trajectory "
                                            r"'press': streaming stopped"):
        robot.poll_trajectory()
    assert robot.state is State.ERROR
    server.allow()
    assert robot.recover()
    robot.bring_up()  # a fresh connection, enabled again
    assert robot.state is State.ACTIVE


def test_cancel_holds_the_measured_position_and_unmeasured_joints_at_their_set_point(emulator, robot, sim_clock):
    server, emulated = emulator
    robot.execute(JointTrajectory(("right_s0", "right_w2"), np.array([0.0, 1.0]),
                                  np.array([[0.0, 0.0], [0.5, 0.2]])))
    for _ in range(20):
        sim_clock.advance(0.01)
    emulated.published_joints = tuple(n for n in JOINT_NAMES if n != "right_w2")
    sim_clock.advance(0.01)
    robot.cancel()
    assert robot.poll_trajectory().state is TrajectoryState.CANCELLED
    _barrier(server, robot)
    held = _published(server, RIGHT)[-1]
    measured = robot._joints["right_s0"][0]
    assert held["names"] == ["right_s0", "right_w2"]
    assert held["command"][0] == pytest.approx(measured)
    assert held["command"][1] == pytest.approx(robot._last_sent["right_w2"]) and held["command"][1] > 0.0


def test_errors_the_bridge_reports_fail_set_up_quoting_them(sim_clock):
    types = {k: v for k, v in TYPES.items() if not k.startswith("baxter_core_msgs/JointCommand")}
    server = RosbridgeServer(types=types)  # a bridge without baxter_core_msgs/JointCommand
    emulated = EmulatedBaxter(server, sim_clock)
    robot = BaxterRosbridge.from_params("robot", {"host": "127.0.0.1", "port": server.port},
                                        DriverContext(clock=sim_clock))
    try:
        with pytest.raises(DeviceFault, match=r"refused an operation while setting up the topics: error: advertise: "
                                              r"Unable to load the manifest for message type "
                                              r"baxter_core_msgs/JointCommand \(operation advertise:"):
            robot.bring_up()
    finally:
        robot.shutdown()
        emulated.close()
        server.close()


def test_no_rosbridge_fails_configure_quickly_naming_the_endpoint(sim_clock):
    robot = BaxterRosbridge.from_params("robot", {"host": "127.0.0.1", "port": 9, "connect_timeout": 1.0},
                                        DriverContext(clock=sim_clock))
    t0 = time.monotonic()
    with pytest.raises(DeviceUnavailable, match=r"robot: no rosbridge ws://127.0.0.1:9 within 1.0 s"):
        robot.bring_up()
    assert time.monotonic() - t0 < 5.0
    robot.shutdown()


def test_a_robot_that_does_not_enable_is_a_timeout(emulator, make_robot):
    _, emulated = emulator
    emulated.answer_enable = False
    robot = make_robot(enable_timeout=0.3)
    with pytest.raises(DeviceTimeout, match=r"robot: /robot/state did not report enabled within 0.3 s"):
        robot.bring_up()


def test_limits_come_from_the_urdf():
    limits = baxter_arm_limits()
    i = limits.names.index("right_s1")
    assert (limits.lower[i], limits.upper[i]) == pytest.approx((-2.147, 1.047), abs=1e-3)
    assert limits.velocity[limits.names.index("left_w2")] == pytest.approx(4.0)


def test_shutdown_mid_trajectory_holds_the_arms_and_leaves_the_robot_enabled(emulator, robot, sim_clock):
    server, emulated = emulator
    robot.execute(JointTrajectory(("right_s0",), np.array([0.0, 1.0]), np.array([[0.0], [0.5]])))
    sim_clock.advance(0.05)
    robot.shutdown()  # an arm unpowered by a disable would sag onto the cloth with the iron
    assert server.wait_for(lambda rec: _published(server, RIGHT) and
                           _published(server, RIGHT)[-1]["command"][0] < 0.05)
    assert [m["data"] for m in _published(server, T.ENABLE[0])].count(False) == 0
    assert emulated.enabled


def _wait(check, timeout: float = 2.0) -> bool:
    deadline = time.monotonic() + timeout
    while not check():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.002)
    return True


# ---------------------------------------------------------------- the server follows ROSBRIDGE_PROTOCOL.md
def test_the_server_answers_protocol_errors_with_status_messages(emulator):
    server, _ = emulator
    with connect(f"ws://127.0.0.1:{server.port}") as ws:
        def ask(message: dict) -> dict:
            ws.send(json.dumps(message))
            return json.loads(ws.recv(timeout=2.0))

        assert ask({"op": "publish", "id": "p1", "topic": "/nowhere", "msg": {}}) == {
            "op": "status", "level": "error", "msg": "publish: topic /nowhere does not exist", "id": "p1"}
        assert ask({"op": "advertise", "id": "a1", "topic": T.STATE[0], "type": "std_msgs/Bool"})["msg"] == \
            f"advertise: {T.STATE[0]} already exists with type {T.STATE[1]}, not std_msgs/Bool"
        bad = ask({"op": "publish", "id": "p2", "topic": RIGHT, "msg": {"mode": 4, "position": [0.1]}})
        assert bad["level"] == "error" and "has no field 'position'" in bad["msg"]
        assert ask({"op": "frobnicate", "id": "x"})["msg"] == "Unknown operation: frobnicate"
        ws.send(json.dumps({"op": "set_level", "level": "warning"}))
        partial = ask({"op": "publish", "id": "p3", "topic": T.ENABLE[0], "msg": {}})
        assert partial["level"] == "warning" and "'data' missing" in partial["msg"]
        assert ask({"op": "call_service", "id": "t1", "service": T.GET_TIME[0]}) == {
            "op": "service_response", "service": T.GET_TIME[0], "id": "t1", "result": True,
            "values": {"time": {"secs": 0, "nsecs": 0}}}
        ws.send(json.dumps({"op": "call_service", "id": "s1", "service": "/rosapi/topics"}))
        answers = [json.loads(ws.recv(timeout=2.0)) for _ in range(2)]
        assert {a["op"] for a in answers} == {"status", "service_response"}
        assert next(a for a in answers if a["op"] == "service_response")["result"] is False


def test_the_emulated_robot_follows_baxters_estop_states(emulator, sim_clock):
    _, emulated = emulator
    emulated._on_enable({"data": True})
    emulated.press_estop()
    assert (emulated.stopped, emulated.enabled, emulated.estop_button) == (True, False, T.ESTOP_BUTTON_PRESSED)
    emulated._on_reset({})
    assert emulated.stopped  # no reset while the button is pressed
    emulated.release_estop()
    emulated._on_enable({"data": True})
    assert (emulated.stopped, emulated.enabled, emulated.estop_button) == (True, False, T.ESTOP_BUTTON_RELEASED)
    emulated._on_reset({})
    assert (emulated.stopped, emulated.enabled, emulated.estop_button, emulated.estop_source) == \
        (False, False, T.ESTOP_BUTTON_UNPRESSED, T.ESTOP_SOURCE_NONE)
