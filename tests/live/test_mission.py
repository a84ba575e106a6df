"""One mission run (trees/ironing.yaml, default scenario, --fast) watched in Chromium and recorded as MCAP.

The run goes in a thread; a gate observer holds its tick thread at chosen
ticks so the page is checked at known moments (no wall-clock timing). The
recording is read back with the ``mcap`` reader and every message is checked
against its own schema and against Foxglove's SDK message types.
"""

from __future__ import annotations

import ast
import base64
import io
import json
import threading
import time
from pathlib import Path
from types import SimpleNamespace

import cv2
import jsonschema
import numpy as np
import py_trees
import pytest

from executive.live import LiveView, scene
from executive.recording import McapRecorder
from executive.runner import run_tree

from .conftest import ROOT, assert_not_blank

pytestmark = pytest.mark.xdist_group("live-mission")  # one mission run and one Chromium for the whole module

MISSION = ROOT / "trees" / "ironing.yaml"
EARLY = 5  # the first sweep runs at tick 5
PLANNED = "planned"  # the tick on which the first pull plan appears (tick 67 today)
PULL_PLAN = "/Mission/run/iteration/pull_plan"
MAX_TICKS = 80


def _yaml_nodes(tree: Path) -> int:
    from executive.builder import build_tree
    from executive.loader import load_document

    return len(build_tree(load_document(tree)).nodes)


NODES = _yaml_nodes(MISSION)  # YAML nodes of trees/ironing.yaml, as the page must draw them


def _planned() -> bool:
    plan = py_trees.blackboard.Blackboard.storage.get(PULL_PLAN)
    return bool(getattr(plan, "actions", None))


class Gate:
    """Holds the tick thread after the given ticks (PLANNED: the first tick that made a pull plan) until released."""

    def __init__(self, view: LiveView, ticks):
        self.view = view
        self.events = {t: (threading.Event(), threading.Event()) for t in ticks}
        self.planned_at: int | None = None

    def record(self, record) -> None:
        if record.event != "tick":
            return
        events = self.events.get(record.tick)
        if events is None and self.planned_at is None and _planned():
            self.planned_at = record.tick
            storage = py_trees.blackboard.Blackboard.storage  # what the page shows now, for the replay's test
            self.planned = {"analysis": scene.analysis_json(storage["/Mission/run/iteration/analysis"]),
                            "pulls": scene.plan_json(storage[PULL_PLAN])}
            events = self.events.get(PLANNED)
        if events is not None:
            self.view.capture("running", force=True)  # a frame of exactly this tick
            events[0].set()
            events[1].wait(120)

    def reached(self, tick) -> None:
        assert self.events[tick][0].wait(180), f"the run did not reach tick {tick}"

    def release(self, tick=None) -> None:
        for t, (_, go) in self.events.items():
            if tick is None or t == tick:
                go.set()


@pytest.fixture(scope="module")
def mission(tmp_path_factory, browser):
    out = tmp_path_factory.mktemp("mission")
    view = LiveView("127.0.0.1:0")
    recorder = McapRecorder(out / "run.mcap")
    gate = Gate(view, (EARLY, PLANNED))
    console = view.tee(recorder.tee(io.StringIO()))
    done: dict = {}

    def run() -> None:
        done["result"] = run_tree(MISSION, fast=True, max_ticks=MAX_TICKS, out=console,
                                  observers=[recorder, view, gate], log_path=out / "ticks.jsonl")

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    m = SimpleNamespace(view=view, gate=gate, mcap=out / "run.mcap", dir=out, done=done, thread=thread,
                        console=console)

    def finish() -> None:
        gate.release()
        thread.join(300)
        assert "result" in done, "the run did not end"

    m.finish = finish
    yield m
    gate.release()
    thread.join(300)
    view.close()


def test_the_page_follows_the_mission(mission, page):
    page.goto(mission.view.url)
    mission.gate.reached(EARLY)
    page.wait_for_function(f"() => document.body.dataset.tick == '{EARLY}'")
    assert page.locator("#tree g.node").count() == NODES
    early = {n: page.get_attribute(f'#tree g.node[data-path="{n}"]', "data-status")
             for n in ("Mission/run/iteration/scan/sweep", "Mission/run/iteration/analyse")}
    assert early == {"Mission/run/iteration/scan/sweep": "RUNNING", "Mission/run/iteration/analyse": "INVALID"}
    assert page.locator("#tree g.node.on-path").count() == 5  # Mission > run > iteration > scan > sweep
    session = mission.view.source.session
    sweep = "Mission/run/iteration/scan/sweep"
    assert page.inner_text("#feedback") == "— " + session.ticker.message(session.built.by_path[sweep].outer)
    assert page.inner_text("#clock") == f"{session.clock.now():.2f}"

    mission.gate.release(EARLY)
    mission.gate.reached(PLANNED)
    planned = mission.gate.planned_at
    page.wait_for_function(f"() => document.body.dataset.tick == '{planned}'")
    late = {n: page.get_attribute(f'#tree g.node[data-path="{n}"]', "data-status") for n in early}
    assert late == {"Mission/run/iteration/scan/sweep": "SUCCESS", "Mission/run/iteration/analyse": "SUCCESS"}
    # the cloth: what the analysis and the plan on the blackboard hold (read while the tick thread is held)
    storage = py_trees.blackboard.Blackboard.storage
    analysis = storage["/Mission/run/iteration/analysis"]
    plan = storage[PULL_PLAN]
    page.wait_for_selector("#cloth-base image.height-map")
    assert page.locator("#cloth line.wrinkle").count() == len(analysis.wrinkles)
    assert page.locator("#cloth ellipse.bump").count() == len(analysis.bumps)
    assert page.locator("#cloth line.pull").count() == len(plan.actions) > 0
    assert page.locator("#rig .sole").count() == 1
    world = mission.view.source.session.world
    assert page.locator("#cloth .truth-wrinkle").count() == len(world.truth()["wrinkles"]) > 0
    p_labels = page.locator("#cloth text", has_text="P=").all_text_contents()
    assert sorted(p_labels) == sorted(f"W{i} P={w.probability:.2f}" for i, w in enumerate(analysis.wrinkles))
    assert page.locator(".light img").count() == 2
    page.wait_for_function("() => [...document.querySelectorAll('.light img')].every(i => i.naturalWidth > 0)")
    contact = world.iron_contact()  # the iron is lifted while the scan's plan is made
    assert not contact.touching and page.get_attribute("#rig path", "class") == "sole"
    assert page.locator("#cloth .order-text").all_text_contents() == [str(i + 1) for i in range(len(plan.actions))]
    frame = json.loads(mission.view.latest_frame())
    changed = page.locator("#bb tr.changed td:first-child").all_inner_texts()
    assert changed == [row["key"] for row in frame["blackboard"] if row["changed"] == planned]
    assert PULL_PLAN in changed and "/Mission/run/iteration/analysis" in changed  # both made on this tick
    page.check("#bb-changed")
    page.wait_for_function(f"() => document.querySelectorAll('#bb tbody tr').length == {len(changed)}")
    page.uncheck("#bb-changed")
    page.fill("#bb-filter", "pull_plan")
    page.wait_for_function("() => document.querySelectorAll('#bb tbody tr').length == 1")
    shot = page.screenshot(full_page=True)
    (mission.dir / "mission.png").write_bytes(shot)
    assert_not_blank(shot)
    mission.gate.release(PLANNED)


def test_a_browser_that_stops_reading_does_not_hold_the_run(mission):
    """An event stream nobody reads: its frames pile up in the server, never in the tick loop."""
    import socket

    s = socket.create_connection(("127.0.0.1", mission.view.server.port))
    s.sendall(b"GET /events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    try:
        mission.finish()
        assert mission.done["result"].outcome == "MAX_TICKS"
    finally:
        s.close()


def test_a_replay_of_the_tick_log_shows_the_same_cloth(mission):
    """`ironing replay LOG --serve`: the detections and the plan rebuilt from the logged JSON at the tick they were made."""
    from executive.replay import Replay
    from executive.ticklog import read_log

    mission.finish()
    view = LiveView("127.0.0.1:0", mode="replay")
    try:
        replay = Replay(read_log(mission.dir / "ticks.jsonl"), view.tee(io.StringIO()))
        tick = mission.gate.planned_at
        assert replay.run(view.commands(iter([f"tick {tick}", "quit"]), replay, replay.out, echo=False), echo=False) == 0
        view.flush()
        frame = json.loads(view.latest_frame())
    finally:
        view.close()
    assert frame["tick"] == tick and frame["cloth"]["height_map"] is None  # a tick log holds no pictures
    live, replayed = mission.gate.planned, frame["cloth"]
    assert _rounded(replayed["analysis"]) == _rounded(live["analysis"]) and live["analysis"]["bumps"]
    assert _rounded(replayed["pulls"]) == _rounded(live["pulls"]) and live["pulls"]["actions"]


def _rounded(x):
    """JSON with its floats to 6 digits (a tick log's numbers round-trip through JSON)."""
    if isinstance(x, float):
        return round(x, 6)
    if isinstance(x, (list, tuple)):
        return [_rounded(v) for v in x]
    if isinstance(x, dict):
        return {k: _rounded(v) for k, v in x.items()}
    return x


# ------------------------------------------------------------ the recording
EXPECTED = {
    "/tree": "ironing.TreeStatus", "/log": "foxglove.Log", "/tf": "foxglove.FrameTransforms",
    "/joint_states": "foxglove.JointStates", "/camera/light_1": "foxglove.CompressedImage",
    "/camera/light_2": "foxglove.CompressedImage", "/camera/light_1/detections": "foxglove.ImageAnnotations",
    "/scan/height_map": "foxglove.CompressedImage", "/scan/height_map/detections": "foxglove.ImageAnnotations",
    "/scan/height_grid": "foxglove.Grid", "/scene/detections": "foxglove.SceneUpdate",
    "/scene/plan/pulls": "foxglove.SceneUpdate", "/scene/truth": "foxglove.SceneUpdate",
}


@pytest.fixture(scope="module")
def recording(mission):
    from mcap.reader import make_reader

    mission.finish()
    with open(mission.mcap, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        messages = [(schema, channel, message) for schema, channel, message in reader.iter_messages(log_time_order=False)]
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    return SimpleNamespace(summary=summary, messages=messages, metadata=metadata, result=mission.done["result"])


def by_topic(recording, topic: str) -> list[tuple[int, dict]]:
    return [(m.log_time, json.loads(m.data)) for _, c, m in recording.messages if c.topic == topic]


def test_the_recording_has_every_channel_with_foxglove_schemas(recording):
    topics = {c.topic: recording.summary.schemas[c.schema_id] for c in recording.summary.channels.values()}
    for topic, name in EXPECTED.items():
        assert topic in topics, f"no channel {topic}"
        assert topics[topic].name == name and topics[topic].encoding == "jsonschema"
    assert all(c.message_encoding == "json" for c in recording.summary.channels.values())
    assert recording.metadata["outcome"]["outcome"] == "MAX_TICKS"
    assert recording.metadata["ironing"]["tree"].endswith("ironing.yaml")


def test_every_message_matches_its_schema(recording):
    validators = {}
    for schema, channel, message in recording.messages:
        v = validators.get(schema.id)
        if v is None:
            v = validators[schema.id] = jsonschema.Draft7Validator(json.loads(schema.data))
        v.validate(json.loads(message.data))


def test_the_foxglove_sdk_accepts_every_message(recording):
    """Each JSON message becomes the SDK's own message object (field names and types are Foxglove's)."""
    build = FoxgloveTypes()
    seen = set()
    for schema, channel, message in recording.messages:
        if schema.name.startswith("foxglove."):
            obj = build(schema.name.split(".", 1)[1], json.loads(message.data))
            assert obj.encode()  # serialises as Foxglove's protobuf message
            seen.add(schema.name)
    assert seen == {n for n in EXPECTED.values() if n.startswith("foxglove.")}


def test_timestamps_follow_the_clock(recording):
    ticks = by_topic(recording, "/tree")
    times = [t for t, _ in ticks]
    assert times == sorted(times)
    tick_records = [d for _, d in ticks if d["event"] == "tick"]
    assert [d["tick"] for d in tick_records] == list(range(1, MAX_TICKS + 1))
    t0, clock0 = ticks[0][0], ticks[0][1]["time"]  # setup may take simulated time before the first tick
    for t, d in ticks:  # log time = start + the simulated clock: 0.1 s a tick under --fast
        assert abs((t - t0) / 1e9 - (d["time"] - clock0)) < 1e-6
        assert d["timestamp"]["sec"] * 10**9 + d["timestamp"]["nsec"] == t
        assert len(d["nodes"]) == NODES
    assert abs(t0 / 1e9 - time.time()) < 3600  # a real date, not 1970
    for topic in EXPECTED:
        for t, d in by_topic(recording, topic):
            stamp = d.get("timestamp") or (d.get("transforms") or [{}])[0].get("timestamp")
            if stamp is not None:
                assert stamp["sec"] * 10**9 + stamp["nsec"] == t, topic
            assert t0 <= t <= times[-1] + 10**9, topic
    stats = recording.summary.statistics
    assert stats.message_start_time == t0 and stats.message_count == len(recording.messages)


def test_the_recording_holds_the_scan_and_the_run(recording, mission):
    lights = by_topic(recording, "/camera/light_1")
    assert len(lights) == 1
    img = cv2.imdecode(np.frombuffer(base64.b64decode(lights[0][1]["data"]), np.uint8), cv2.IMREAD_UNCHANGED)
    assert img.shape == (480, 640) and img.dtype == np.uint16  # as the camera captured it
    (_, grid), = by_topic(recording, "/scan/height_grid")
    data = np.frombuffer(base64.b64decode(grid["data"]), dtype=np.uint8)
    rows = len(data) // grid["row_stride"]
    heights = np.frombuffer(data.tobytes(), dtype=[("rgba", "u1", 4), ("z", "<f4")]).reshape(rows, -1)["z"]
    assert heights.shape[1] == grid["column_count"] and np.nanmax(heights) > 0.005  # the bumps stand out
    (_, det), = by_topic(recording, "/scene/detections")
    wrinkles = [e for e in det["entities"] if e["id"].startswith("wrinkle")]
    bumps = [e for e in det["entities"] if e["id"].startswith("bump")]
    (_, ann), = by_topic(recording, "/scan/height_map/detections")
    assert len(ann["points"]) == len(wrinkles) > 0 and len(ann["circles"]) == len(bumps) > 0
    (_, pulls), = by_topic(recording, "/scene/plan/pulls")
    assert len(pulls["entities"]) == len(bumps)
    states = by_topic(recording, "/joint_states")
    assert len(states) > 10 and len(states[0][1]["joints"]) == 14
    for light in ("/camera/light_1/detections", "/camera/light_2/detections"):
        (_, ann), = by_topic(recording, light)
        assert len(ann["points"]) == len(wrinkles) and len(ann["circles"]) == len(bumps)
    frames = [tf for _, m in by_topic(recording, "/tf") for tf in m["transforms"]]
    assert {tf["parent_frame_id"] for tf in frames} == {"table"}
    assert {"iron_sole", "gripper", "camera"} <= {tf["child_frame_id"] for tf in frames}
    gripper = [tf for tf in frames if tf["child_frame_id"] == "gripper"]
    assert len({(round(t["translation"]["x"], 4), round(t["translation"]["y"], 4)) for t in gripper}) > 5  # it moved
    log = [d["message"] for _, d in by_topic(recording, "/log")]
    assert any("Mission/run/iteration/analyse: INVALID -> SUCCESS" in line for line in log)
    printed = [line for line in mission.console.stream.stream.getvalue().splitlines() if line]
    assert log == printed


class FoxgloveTypes:
    """Builds foxglove-sdk message objects from JSON, reading field types from the SDK's type stubs."""

    def __init__(self):
        import foxglove
        from foxglove import messages

        self.m = messages
        stubs = Path(foxglove.__file__).parent / "_foxglove_py"
        self.fields: dict[str, dict[str, str]] = {}
        for name in ("messages.pyi", "schemas_wkt.pyi"):
            tree = ast.parse((stubs / name).read_text())
            for cls in (n for n in tree.body if isinstance(n, ast.ClassDef)):
                for f in cls.body:
                    if isinstance(f, ast.FunctionDef) and f.name in ("__new__", "__init__"):
                        self.fields[cls.name] = {a.arg: ast.unparse(a.annotation) for a in f.args.kwonlyargs + f.args.args
                                                 if a.annotation is not None}

    def __call__(self, type_name: str, data: dict):
        fields = self.fields[type_name]
        unknown = set(data) - set(fields)
        assert not unknown, f"{type_name} has no fields {unknown}"
        return getattr(self.m, type_name)(**{k: self.value(fields[k], v) for k, v in data.items()})

    def value(self, annotation: str, v):
        kind = annotation.replace(" | None", "")
        if kind.startswith("list["):
            return [self.value(kind[5:-1], x) for x in v]
        if kind == "bytes":
            return base64.b64decode(v)
        if kind in ("float", "int", "str", "bool"):
            return v
        cls = getattr(self.m, kind)
        if isinstance(v, int) and not isinstance(v, bool):  # an enum, by its number
            return next(getattr(cls, n) for n in dir(cls) if not n.startswith("_") and
                        getattr(getattr(cls, n), "value", None) == v)
        return self(kind, v)
