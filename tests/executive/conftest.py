"""Fixtures for the executive tests: small test skills registered by name, and a tree-file writer."""

from __future__ import annotations

import os
import signal
import textwrap
from pathlib import Path

import pytest
from py_trees.common import Status

from executive import registry
from skills.base import Skill
from skills.ports import Port

HEADER = "format: ironing-tree/1\n"


class Recorder(Skill):
    """RUNNING for ``ticks`` ticks (-1: forever), then ``result``; records initialise/terminate calls."""

    PORTS = (
        Port("ticks", "param", int, -1, "ticks to run (-1: forever)"),
        Port("result", "param", str, "SUCCESS", "final status"),
        Port("seen", "out", int, doc="how many times it was ticked"),
    )

    def __init__(self, name, **values):
        super().__init__(name, **values)
        self.calls: list[str] = []
        self.ticked = 0

    def initialise(self):
        self.calls.append("initialise")
        self._left = self.param("ticks")

    def update(self):
        self.ticked += 1
        self.write("seen", self.ticked)
        if self._left == -1:
            return Status.RUNNING
        self._left -= 1
        if self._left > 0:
            return Status.RUNNING
        return Status[self.param("result")]

    def terminate(self, new_status):
        self.calls.append(f"terminate({new_status.name})")


class Raiser(Skill):
    """Raise in update (a skill bug)."""

    PORTS = (Port("message", "param", str, "boom"),)

    def update(self):
        raise RuntimeError(self.param("message"))


class Interrupter(Skill):
    """Send this process SIGINT (or SIGTERM) when ticked, as Ctrl-C would; then RUNNING."""

    PORTS = (Port("signal", "param", str, "SIGINT"),)

    def update(self):
        os.kill(os.getpid(), getattr(signal, self.param("signal")))
        return Status.RUNNING


class BadTick(Skill):
    """A skill that breaks the Behaviour contract: its tick itself raises."""

    def update(self):
        return Status.SUCCESS

    def tick(self):
        raise ValueError("broken tick")
        yield self  # pragma: no cover


class Reader(Skill):
    """Copy input ``source`` to output ``copy``; SUCCESS."""

    PORTS = (Port("source", "in", int, doc="a number"), Port("copy", "out", int, doc="the same number"))

    def update(self):
        self.write("copy", self.read("source"))
        return Status.SUCCESS


TEST_SKILLS = {"Recorder": Recorder, "Raiser": Raiser, "Interrupter": Interrupter, "BadTick": BadTick,
               "Reader": Reader}


@pytest.fixture(autouse=True)
def test_skills():
    for name, cls in TEST_SKILLS.items():
        registry.register(name, cls)
    yield
    for name in TEST_SKILLS:
        registry.unregister(name)


@pytest.fixture
def tree_file(tmp_path):
    """write(text, name="tree.yaml") -> Path: a tree file (the format line is added unless present)."""

    def write(text: str, name: str = "tree.yaml") -> Path:
        text = textwrap.dedent(text).lstrip("\n")
        if not text.startswith("format:"):
            text = HEADER + text
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
        return path

    return write


@pytest.fixture
def none_profile():
    return str(Path(__file__).resolve().parents[2] / "trees" / "hardware" / "none.yaml")
