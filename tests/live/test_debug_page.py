"""The page driving a debug session (trees/demo.yaml) and a replay of its tick log, in Chromium.

The debugger and the replay run in a thread on the commands of a
:class:`~executive.live.commands.CommandGateway`, as ``ironing debug|replay
--serve`` run them; the page's buttons and clicks are the only input.
"""

from __future__ import annotations

import io
import threading

import pytest

from executive.debugger import Debugger
from executive.live import LiveView
from executive.replay import Replay
from executive.runner import Session
from executive.ticklog import read_log

from .conftest import ROOT, assert_not_blank

pytestmark = pytest.mark.xdist_group("live-debug")  # one Chromium for the whole module

DEMO = ROOT / "trees" / "demo.yaml"
TARGET = "main/iteration/scan/capture_all/capture"


class Driven:
    """A Debugger or Replay running the gateway's commands in a thread."""

    def __init__(self, view: LiveView, target, out):
        self.view, self.target = view, target
        self.commands = view.commands(None, target, out, echo=True)
        self.code: list[int] = []
        self.thread = threading.Thread(target=lambda: self.code.append(target.run(self.commands, echo=True)),
                                       daemon=True)
        self.thread.start()

    def stop(self):
        if self.thread.is_alive():
            self.view.command("quit")
            self.thread.join(30)
        self.view.close()


@pytest.fixture
def debug_session(tmp_path):
    view = LiveView("127.0.0.1:0", mode="debug")
    out = view.tee(io.StringIO())
    session = Session(DEMO, fast=True, out=out, activity=True, observers=[view], log_path=tmp_path / "ticks.jsonl")
    session.start()
    driven = Driven(view, Debugger(session, out), out)
    driven.session, driven.out = session, out
    yield driven
    driven.stop()
    session.close("QUIT", show_summary=False)


def test_click_a_node_to_break_there_then_continue(debug_session, page, tmp_path):
    d = debug_session
    page.goto(d.view.url)
    page.wait_for_function("() => document.body.dataset.state == 'paused'")
    assert page.locator("#tree g.node").count() == len(d.session.built.nodes)
    assert page.is_visible("#debug-bar") and not page.is_visible("#replay-bar")
    assert page.get_attribute("body", "data-tick") == "0"
    page.click("#debug-bar button[data-cmd=step]")
    page.wait_for_function("() => document.body.dataset.tick == '1'")
    assert d.session.ticker.count == 1
    page.click(f'#tree g.node[data-path="{TARGET}"]')
    page.wait_for_selector(f'#tree g.node.has-bp[data-path="{TARGET}"]')
    assert [bp.path for bp in d.target.breaks.values()] == [TARGET]
    page.click("#debug-bar button[data-cmd=continue]")
    page.wait_for_selector(f'#tree g.node.stopped[data-path="{TARGET}"]')
    assert d.target.stopped_at == ("pre", TARGET) and d.session.ticker.mid_tick
    page.wait_for_function("() => document.getElementById('console').textContent.includes('breakpoint 1: before')")
    page.click("#debug-bar button[data-cmd=why]")
    page.wait_for_function("() => document.getElementById('console').textContent.includes("
                           "'(ironing) why\\nmain [sequence] RUNNING')")
    assert page.inner_text("#why").startswith("main [sequence] RUNNING")
    shot = page.screenshot(full_page=True)
    (tmp_path / "debug.png").write_bytes(shot)
    assert_not_blank(shot)
    # a second click clears it; the tree then runs to its end
    page.click(f'#tree g.node[data-path="{TARGET}"]')
    page.wait_for_selector(f'#tree g.node.has-bp[data-path="{TARGET}"]', state="detached")
    assert not d.target.breaks
    page.fill("#command", "continue")
    page.press("#command", "Enter")
    page.wait_for_function("() => document.getElementById('root-status').textContent == 'SUCCESS'")
    page.click("#debug-bar button[data-cmd=quit]")
    d.thread.join(30)
    assert d.code == [0]
    assert "# from the browser" not in d.out.stream.getvalue()  # piped mode: the debugger echoes every line


def test_a_replay_follows_its_timeline_slider(tmp_path, page):
    session = Session(DEMO, fast=True, out=io.StringIO(), log_path=tmp_path / "ticks.jsonl")
    session.start()
    while session.tick().status.name == "RUNNING":
        session.pace()
    session.close("SUCCESS", show_summary=False)
    log = read_log(tmp_path / "ticks.jsonl")
    view = LiveView("127.0.0.1:0", mode="replay")
    replay = Replay(log, view.tee(io.StringIO()))
    driven = Driven(view, replay, replay.out)
    try:
        page.goto(view.url)
        page.wait_for_function("() => document.body.dataset.index == '-1'")
        assert page.is_visible("#replay-bar") and not page.is_visible("#debug-bar")
        page.locator("#timeline").fill("20")
        page.wait_for_function("() => document.body.dataset.index == '20'")
        expect = {path: replay.statuses.get(entry["outer"], "INVALID")
                  for entry in log.header["yaml"] for path in [entry["path"]]}
        shown = {path: page.get_attribute(f'#tree g.node[data-path="{path}"]', "data-status") for path in expect}
        assert shown == expect and "SUCCESS" in shown.values() and "INVALID" in shown.values()
        assert page.inner_text("#tick") == str(log.records[20]["tick"])
        page.click("#replay-bar button[data-cmd=step]")
        page.wait_for_function("() => document.body.dataset.index == '21'")
        page.locator("#timeline").fill(str(len(log.records) - 1))
        page.wait_for_function("() => document.getElementById('root-status').textContent == 'SUCCESS'")
    finally:
        driven.stop()
    assert driven.code == [0]


def test_the_cloth_shows_the_plans_in_order_and_the_iron_contact(page):
    """The cloth panel of a frame the view's own functions build: plans numbered in order, the sole's contact."""
    import json

    import numpy as np

    from executive.live import scene
    from executive.runner import run_tree
    from skills.planning.actions import IronAction, PullAction
    from skills.planning.ironing import IroningPlan
    from skills.planning.pulls import PullPlan

    view = LiveView("127.0.0.1:0")
    try:
        run_tree(DEMO, fast=True, out=view.tee(io.StringIO()), observers=[view])
        view.flush()
        frame = json.loads(view.latest_frame())
        pulls = PullPlan(tuple(PullAction("left", b, (-0.2, 0.1 * b - 0.1), (-1.0, 0.0), 0.05, 0.01)
                               for b in range(3)), ())
        irons = IroningPlan((IronAction("slide", (0.0, 0.1), (0.1, 0.1), 0.0, 0.01, 1.0, 0.1, wrinkle=0, piece=0),
                             IronAction("static", (0.05, -0.1), (0.05, -0.1), 0.0, 0.01, 1.0, 0.1, wrinkle=1,
                                        piece=0)), travel=0.3)
        sole = np.eye(4)
        sole[:3, 3] = (0.05, -0.1, 0.01)
        page.goto(view.url)
        page.wait_for_function("() => document.body.dataset.state == 'ended'")
        seq = frame["seq"]
        for contact, how in (((True, True), "pressed"), ((True, False), "touching"), ((False, False), "lifted")):
            seq += 1
            rig = scene.RigState(0.0, sole=sole, contact={"touching": contact[0], "pressed": contact[1], "depth": 0.0},
                                 hot=True)
            frame["cloth"].update(pulls=scene.plan_json(pulls), irons=scene.plan_json(irons), **rig.to_json())
            frame["seq"] = seq
            view.server.broadcast("frame", json.dumps(frame))
            page.wait_for_function(f"() => document.body.dataset.seq == '{seq}'")
            sole_class = page.get_attribute("#rig path", "class")
            assert sole_class == ("sole" if how == "lifted" else f"sole {how}")
            assert f"iron {how} at (0.050, -0.100)" in page.inner_text("#cloth-facts")
        assert page.locator("#cloth line.pull").count() == 3 and page.locator("#cloth line.iron-action").count() == 2
        assert page.locator("#cloth .order-text").all_text_contents() == ["1", "2", "3", "1", "2"]
        assert "pull bump 2" in page.inner_text("#plan") and "iron wrinkle" in page.inner_text("#plan")
    finally:
        view.close()
