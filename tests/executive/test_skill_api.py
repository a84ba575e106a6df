"""The Skill base class contract other parts build on."""

from __future__ import annotations

import py_trees
import pytest
from py_trees.common import Status

from drivers.base import DriverSet
from drivers.clock import SimClock
from skills.base import PortError, SetupError, Skill
from skills.common import Increment, Wait
from skills.ports import Binding, Port


class Echo(Skill):
    """Copy ``text`` to ``said``, with a prefix."""

    PORTS = (Port("prefix", "param", str, "> "), Port("text", "in", str, "nothing"),
             Port("said", "out", str), Port("must", "param", int))

    def update(self):
        self.write("said", self.param("prefix") + self.read("text"))
        return Status.SUCCESS


class BadTerminate(Skill):
    """Fails to clean up."""

    def update(self):
        return Status.RUNNING

    def terminate(self, new_status):
        raise RuntimeError("stuck")


@pytest.fixture(autouse=True)
def clean_blackboard():
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()


def test_construction_by_hand_reads_defaults_and_writes_keys():
    echo = Echo("echo", must=1, text="words", said="/out/said")
    assert echo.key_of("text") == "/words" and echo.key_of("said") == "/out/said"
    echo.tick_once()
    assert echo.status is Status.SUCCESS
    assert py_trees.blackboard.Blackboard.get("/out/said") == "> nothing"  # /words unset: the default
    py_trees.blackboard.Blackboard.set("/words", "hi")
    echo.tick_once()
    assert py_trees.blackboard.Blackboard.get("/out/said") == "> hi"
    assert Echo("e2", must=1, text=Binding.const("const"), said="x").read("text") == "const"
    assert Echo.doc() == "Copy ``text`` to ``said``, with a prefix."


def test_constructor_rejects_unknown_and_missing_ports():
    with pytest.raises(TypeError, match="missing required param 'must'"):
        Echo("e")
    with pytest.raises(TypeError, match="has no port"):
        Echo("e", must=1, loud=True)
    with pytest.raises(TypeError, match="output 'said' needs a blackboard key"):
        Echo("e", must=1, said=Binding.const(3))


def test_port_misuse_is_a_port_error_and_fails_the_node():
    inc = Increment("inc", value="/n", result="/n")
    with pytest.raises(PortError, match="is an input"):
        inc.write("value", 3)
    with pytest.raises(PortError, match="is a param"):
        inc.read("step")
    reader = Echo("r", must=1, said="/s")
    reader._ports["text"] = Port("text", "in", str)  # as if the port had no default
    reader.tick_once()
    assert reader.status is Status.FAILURE
    assert reader.feedback_message == "PortError: r: input 'text' reads /text, which is not set"


def test_setup_keeps_drivers_and_clock_and_require_names_the_role():
    clock = SimClock()
    wait = Wait("w", seconds=0.5)
    wait.setup(drivers=DriverSet(clock=clock), something_else=1)
    assert wait.clock is clock
    wait.tick_once()
    clock.advance(0.5)
    wait.tick_once()
    assert wait.status is Status.SUCCESS
    with pytest.raises(SetupError, match="w \\(Wait\\) needs a robot driver"):
        wait.require("robot")


def test_an_exception_in_terminate_is_recorded_and_the_halt_goes_on():
    node = BadTerminate("bad")
    node.errors = []
    node.tick_once()
    node.stop(Status.INVALID)
    assert node.status is Status.INVALID
    assert node.errors == [{"path": "bad", "phase": "terminate", "error": "RuntimeError: stuck"}]
