"""Nothing on the failure path is swallowed: every failed halt, lift or shutdown stage is reported with its device,
and every stage that can run does."""

from __future__ import annotations

import io
from dataclasses import replace

import pytest

from drivers.baxter.rosbridge import baxter_arm_limits
from drivers.base import DriverSet, Lights, Robot
from drivers.clock import SimClock
from drivers.errors import DeviceFault, DeviceTimeout, ShutdownError
from drivers.lifecycle import State
from executive.runner import Session, run_tree
from skills.control import BaxterController
from skills.resources import controller_of

TREE_TEXT = """format: ironing-tree/1
main: main
trees:
  main:
    root: {type: Wait, ports: {seconds: 0.3}}
"""


class Lamps(Lights):
    """Lamps whose deactivation and shutdown can be made to fail."""

    def __init__(self, name, clock, fail=()):
        super().__init__(name, clock)
        self.fail, self.calls = set(fail), []

    def on_deactivate(self):
        self.calls.append("deactivate")
        if "deactivate" in self.fail:
            raise OSError("output module gone")

    def on_shutdown(self):
        self.calls.append("shutdown")
        if "shutdown" in self.fail:
            raise OSError("bus already closed")

    def set(self, light, on):
        self.require_active("set")

    def states(self):
        return (False, False)


class LostRobot(Robot):
    """A robot whose link is lost: its state cannot be read, and it is not known to be e-stopped."""

    joint_names = ()

    def joint_limits(self): raise DeviceTimeout(self.name, "link lost")
    def joint_state(self): raise DeviceTimeout(self.name, "link lost")
    def execute(self, trajectory): raise DeviceTimeout(self.name, "link lost")
    def poll_trajectory(self): raise DeviceTimeout(self.name, "link lost")
    def cancel(self): pass
    def set_gripper(self, side, closed): raise DeviceTimeout(self.name, "link lost")
    def enable(self): pass
    def disable(self): pass
    def estopped(self): return False


def test_a_failed_deactivation_still_shuts_the_device_down_and_names_both_failures():
    lamps = Lamps("lights", SimClock(), fail={"deactivate", "shutdown"})
    lamps.bring_up()
    with pytest.raises(DeviceFault) as caught:
        lamps.shutdown()
    assert lamps.calls == ["deactivate", "shutdown"] and lamps.state is State.FINALIZED
    assert str(caught.value) == "lights: deactivate failed: output module gone; shutdown failed: bus already closed"
    lamps.shutdown()  # finalised: nothing more


def test_the_driver_set_shuts_every_device_down_and_lists_every_error():
    clock = SimClock()
    drivers = DriverSet(lights=Lamps("lights", clock, fail={"shutdown"}), robot=LostRobot("robot", clock),
                        clock=clock)
    drivers.mount = Lamps("mount", clock, fail={"deactivate"})  # any device will do: the set does not look
    drivers.bring_up()
    with pytest.raises(ShutdownError) as caught:
        drivers.shutdown()
    assert [name for name, _ in caught.value.errors] == ["lights", "mount"]
    assert all(d.state is State.FINALIZED for d in drivers.devices())


def test_a_run_reports_each_shutdown_failure_with_its_device(tmp_path):
    tree = tmp_path / "t.yaml"
    tree.write_text(TREE_TEXT)
    clock = SimClock()
    out = io.StringIO()
    drivers = DriverSet(lights=Lamps("lights", clock, fail={"deactivate", "shutdown"}), clock=clock)
    result = run_tree(tree, drivers=drivers, out=out, report_dir=tmp_path / "r")
    assert result.exit_code == 0  # the tree succeeded; its shutdown problems are said, not hidden
    errors = [e for e in result.errors if e["phase"] == "shutdown"]
    assert [e["path"] for e in errors] == ["drivers/lights"]
    assert "deactivate failed" in errors[0]["error"] and "shutdown failed" in errors[0]["error"]
    assert "warning: shutdown: drivers/lights" in out.getvalue()
    assert result.summary["shutdown_errors"] == errors


def test_an_unreadable_robot_is_not_taken_for_a_finished_motion(tmp_path):
    tree = tmp_path / "t.yaml"
    tree.write_text(TREE_TEXT)
    clock = SimClock()
    out = io.StringIO()
    session = Session(tree, drivers=DriverSet(robot=LostRobot("robot", clock), clock=clock), out=out)
    session.start()
    waited = session.let_motion_finish(limit=1.0)
    assert waited >= 1.0  # it kept asking for the whole limit
    assert "robot: its state could not be read for 1.0 s (DeviceTimeout: robot: link lost): whether the iron " \
           "is off the cloth is unknown" in out.getvalue()
    assert session.close("SUCCESS").errors[-1]["phase"] == "halt"


def test_an_error_escaping_the_run_still_shuts_down_reports_and_writes_the_log(tmp_path, monkeypatch):
    tree = tmp_path / "t.yaml"
    tree.write_text(TREE_TEXT)
    clock = SimClock()
    drivers = DriverSet(lights=Lamps("lights", clock, fail={"shutdown"}), clock=clock)
    monkeypatch.setattr(Session, "tick", lambda self: (_ for _ in ()).throw(MemoryError("out of memory")))
    out = io.StringIO()
    with pytest.raises(MemoryError):
        run_tree(tree, drivers=drivers, out=out, report_dir=tmp_path / "r")
    assert drivers.lights.state is State.FINALIZED
    assert "warning: shutdown: drivers/lights" in out.getvalue()
    summary = (tmp_path / "r" / "summary.json").read_text()
    assert '"outcome": "ERROR"' in summary and "MemoryError: out of memory" in summary


class NarrowRobot:
    """A robot driver whose left shoulder may turn only up to 0.5 rad (the URDF allows 1.70)."""

    def joint_limits(self):
        limits = baxter_arm_limits()
        upper = limits.upper.copy()
        upper[limits.names.index("left_s0")] = 0.5
        return replace(limits, upper=upper)


def test_the_controller_plans_within_the_robot_drivers_joint_limits(monkeypatch):
    """Issue 12, item 8: the driver's limits never reached the controller, which planned in the URDF's alone."""
    monkeypatch.setattr(BaxterController, "prepare", lambda self: None)  # its reach grids take 7 s, not wanted here
    drivers = DriverSet(robot=NarrowRobot())
    controller = controller_of(drivers)
    i = controller.joint_names.index("left_s0")
    assert controller.model.upper[i] == 0.5 and drivers.extra["controller"] is controller
