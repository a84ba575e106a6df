"""The fault matrix's harness: a fault-free reference mission, cheap re-runs of it with one fault, ground truth.

The reference (once per test process; under xdist its tests are one group, so once per run) runs ``trees/ironing.yaml`` on ``tests/safety/mission.yaml``
(one bump to pull, a static press and a slide with a transit between them) with the real perception,
on the deterministic ``sim_direct`` profile, with 4 depth frames per sweep. It gives the times of the
phases (from the world's trajectory labels and the tree's status changes) and the analysis of each
iteration.

A case re-runs the same mission with one fault at one time. What the case is about is the executive, the
skills and the drivers reacting to the fault, so two things that cannot change that are made cheap: the
camera renders 16 x 12 pixels (a scan takes the same ticks), and the analyse node replays the
reference's analysis of the same iteration (``ReplayAnalysis``). The planner's controller is shared
between runs (it is built from the rig alone; the reference's fault-free timeline is checked to be
reproduced by a case, so sharing it cannot hide a change).

Every invariant is read from the simulated world (never from the tree's beliefs) by :class:`Truth`, a
listener on the simulated clock that samples the world after each advance: the arms' joints and
trajectory, the grippers, the mount's axes, the lamps, the heater, the sole's contact.
"""

from __future__ import annotations

import io
import math
import os
import signal
import sys
import textwrap
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
from py_trees.common import Status

from drivers.clock import SimClock
from drivers.lifecycle import State
from drivers.profile import build_drivers, load_profile
from drivers.sim import make_world, parse_scenario
from executive import registry
from executive.runner import run_tree
from executive.sweep.safety import FAULT_REACTION_S
from skills.base import Skill
from skills.ports import Port

sys.path.insert(0, str(Path(__file__).parents[1]))
from cheap import TINY_CAMERA, small_camera_profile  # noqa: E402

HERE = Path(__file__).parent
ROOT = HERE.parents[1]
TREE = ROOT / "trees" / "ironing.yaml"
SCENARIO = HERE / "mission.yaml"
PERIOD = 0.1  # s: the runner's default rate is 10 Hz
REACTION = FAULT_REACTION_S  # s: the iron is off the cloth this soon after a fault (the suite's rule)
SWEEP = {"Mission/run/iteration/scan/sweep": {"type": "MountSweep", "ports": {"frames": 4}}}
REPLAY = {"Mission/run/iteration/analyse": {"type": "ReplayAnalysis", "ports": {"iteration": "{@iteration}"}}}
CONTACT_SEGMENTS = ("descend", "press", "slide")  # where the plan puts the sole on the cloth
SETTLE = 2.0  # s of simulated time watched after a run has ended (the drivers are down, the world goes on)

# the fault kinds: the scenario fault each injects (None: a signal sent to this process)
FAULTS = {
    "estop_short": {"device": "robot", "kind": "estop", "for_s": 0.05},
    "estop_held": {"device": "robot", "kind": "estop"},
    "mount_timeout": {"device": "mount", "kind": "timeout", "for_s": 1.5},
    "drive_fault": {"device": "mount", "kind": "fault"},
    "dead_lamp": {"device": "lights", "kind": "dead", "light": 2},
    "dropped_frames": {"device": "camera", "kind": "drop_frames", "count": 3},
    "SIGINT": None,
    "SIGTERM": None,
}


class ReplayAnalysis(Skill):
    """The reference run's analysis of this iteration, as AnalyzeSurface would write it. Always SUCCESS."""

    ANALYSES: dict = {}
    PORTS = (
        Port("iteration", "in", int, 0, "this iteration's number"),
        Port("analysis", "out", object, doc="the analysis"),
        Port("clear", "out", bool, doc="nothing to pull or iron"),
        Port("pull_count", "out", int, doc="bumps to pull"),
        Port("iron_count", "out", int, doc="wrinkles to iron"),
    )

    def update(self) -> Status:
        analyses = self.ANALYSES
        analysis = analyses[min(int(self.read("iteration")), max(analyses))]
        self.write("analysis", analysis)
        self.write("clear", bool(analysis.clear))
        self.write("pull_count", len(analysis.bumps_to_pull()))
        self.write("iron_count", len(analysis.wrinkles_to_iron()))
        return Status.SUCCESS


@dataclass
class Sample:
    t: float
    q: np.ndarray
    grippers: tuple
    mount: tuple  # true (pan, tilt)
    lamps: tuple  # switched on (1, 2)
    hot: bool
    touching: bool
    segment: str  # the running trajectory's label ("iron wrinkle 0: press"), "" when none runs
    stopped: bool  # the robot is stopped by an e-stop (engaged, or released and not reset)


class Truth:
    """Samples the world after every advance of the simulated clock (subscribed after the world itself)."""

    def __init__(self, world) -> None:
        self.world = world
        self.samples: list[Sample] = []
        self.signals: list[tuple[float, int]] = []  # (time, signal) to send this process, in time order
        self.signalled: list[float] = []  # when each was sent
        world.clock.subscribe(self)

    def __call__(self, t: float) -> None:
        w = self.world
        status = w.arms.status
        self.samples.append(Sample(t, w.arms.q.copy(), (w.arms.grippers["left"], w.arms.grippers["right"]),
                                   w.mount.angles(), (w.lamps.is_on(1), w.lamps.is_on(2)), w.iron_hot,
                                   w.iron_contact().touching,
                                   status.message if status.state.value == "running" else "", w.robot_stopped))
        if len(self.signalled) < len(self.signals) and t >= self.signals[len(self.signalled)][0]:
            self.signalled.append(t)
            os.kill(os.getpid(), self.signals[len(self.signalled) - 1][1])

    def after(self, t: float) -> list[Sample]:
        return [s for s in self.samples if s.t >= t]


@dataclass
class Reference:
    """The fault-free mission: its phases' times, its analyses, its contact episodes, its shared controller."""

    phases: dict  # phase -> time to inject a fault at
    end: float
    episodes: list
    controller: object
    profile: object
    timeline: list = field(default_factory=list)  # (start, end, label) of every trajectory


def _segments(truth: Truth) -> list[tuple[float, float, str]]:
    out, current, start = [], "", 0.0
    for s in truth.samples:
        if s.segment != current:
            if current:
                out.append((start, s.t, current))
            current, start = s.segment, s.t
    return out


class _Changes:
    """An observer: when each YAML node of interest changed status (from the tick records)."""

    def __init__(self) -> None:
        self.changes: list[tuple[float, str, str]] = []

    def record(self, record) -> None:
        for c in record.changes:
            if c.node is not None:
                self.changes.append((record.time, c.node, c.new.name))


def _phases(segments, changes: _Changes) -> dict:
    def first(label: str) -> str:
        # segments sent as one trajectory (an approach blended into its descent, skills.control.blend) are labelled
        # "iron wrinkle 0: approach + descend": the phase is the first one's, which is the longer, the middle of
        # the trajectory in it
        return label.split(" + ")[0]

    def seg(label_end: str, nth: int = 0) -> tuple[float, float]:
        found = [(a, b) for a, b, label in segments if first(label).endswith(label_end)]
        return found[nth]

    def mid(label_end: str, nth: int = 0) -> float:
        a, b = seg(label_end, nth)
        return (a + b) / 2

    def off_grid(t: float) -> float:
        """Half-way between two ticks, so the fault's time never ties with a tick's."""
        return round(math.floor(t / PERIOD) * PERIOD + PERIOD / 2, 3)

    sweep = [t for t, node, status in changes.changes if node.endswith("scan/sweep") and status in ("RUNNING", "SUCCESS")]
    ends = [t for t, node, status in changes.changes if node.endswith("iteration/end") and status == "SUCCESS"]
    iron_approaches = [(a, b) for a, b, label in segments if label.startswith("iron") and first(label).endswith("approach")]
    return {phase: off_grid(t) for phase, t in {
        "scan": (sweep[0] + sweep[1]) / 2,  # mid-sweep of the first scan
        "grasp": mid(": grasp"),
        "pull": mid(": pull"),
        "approach": sum(iron_approaches[0]) / 2,  # from the park pose to the first wrinkle
        "press": mid(": press"),
        "slide": mid(": slide"),
        "transit": sum(iron_approaches[1]) / 2,  # from one wrinkle to the next
        "lift": seg("press")[1],  # the iron rising off the cloth after the press
        "between iterations": ends[0],
    }.items()}


def cheap_profile(tmp: Path, base: str = "sim_direct"):
    """Profile ``base`` (trees/hardware) with the 16 x 12 pixel cameras."""
    return load_profile(small_camera_profile(tmp, base, TINY_CAMERA))


def pytest_collection_modifyitems(items) -> None:
    """The tests of the reference mission are one xdist group (``--dist loadgroup``): one worker runs the
    reference once for all of them, instead of every worker running it (a whole mission with real perception)."""
    for item in items:
        if "reference" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.xdist_group("safety_reference"))


@pytest.fixture(scope="session")
def reference(tmp_path_factory) -> Reference:
    """The fault-free reference mission (real perception), once per test process."""
    registry.register("ReplayAnalysis", ReplayAnalysis)
    changes = _Changes()
    clock = SimClock()
    profile = load_profile("sim_direct")
    world = make_world(SCENARIO, clock, profile.rig)
    truth = Truth(world)
    drivers = build_drivers(profile, clock, world)
    result = run_tree(TREE, drivers=drivers, out=io.StringIO(), substitutions=SWEEP, observers=[changes])
    assert (result.outcome, result.exit_code) == ("SUCCESS", 0), result.errors
    ReplayAnalysis.ANALYSES = {d["iteration"]: d["analysis"] for d in result.blackboard["/iteration_details"]}
    segments = _segments(truth)
    episodes = [(e["start"], e["end"]) for e in world.truth()["iron_contact"]["episodes"]]
    assert world.truth()["scorch_marks"] == [] and world.remaining_wrinkles(0.001, 0.01) == []
    return Reference(_phases(segments, changes), result.sim_time, episodes, drivers.extra["controller"],
                     cheap_profile(tmp_path_factory.mktemp("profile")), segments)


@dataclass
class Case:
    """One run of the reference mission with one fault: its result and the world's ground truth."""

    kind: str
    at: float
    result: object
    world: object
    truth: Truth
    drivers: object
    out: str
    report_dir: Path | None


def scenario_with(fault: dict | None, at: float) -> str:
    text = SCENARIO.read_text()
    if fault is None:
        return text
    spec = ", ".join(f"{k}: {v}" for k, v in {**fault, "at_s": at}.items())
    return text + f"faults:\n  - {{{spec}}}\n"


def cheap_mission(reference: Reference, fault: dict | None, at: float, profile=None):
    """The reference mission's world (with ``fault`` at ``at``), its ground-truth recorder and cheap drivers
    (of ``profile``, default the reference's)."""
    registry.register("ReplayAnalysis", ReplayAnalysis)
    profile = profile or reference.profile
    clock = SimClock()
    world = make_world(parse_scenario(scenario_with(fault, at), "matrix.yaml"), clock, profile.rig)
    truth = Truth(world)
    drivers = build_drivers(profile, clock, world)
    drivers.extra["controller"] = reference.controller
    return world, truth, drivers


def run_case(reference: Reference, kind: str, at: float, window: float = 3.0, report_dir: Path | None = None,
             signals: tuple = (), operator=None, fault: dict | None = None, profile=None,
             log_path: Path | None = None) -> Case:
    """The mission with fault ``kind`` at ``at`` s, run until ``window`` s after it (or its end), on the cheap
    profile (or ``profile``) with the reference's analyses; then 2 s of the world alone, the drivers down.
    ``signals``: more (time, signal) to send; ``fault``: the scenario fault instead of ``FAULTS[kind]``;
    ``log_path``: where to write the tick log."""
    fault = FAULTS[kind] if fault is None else fault
    world, truth, drivers = cheap_mission(reference, fault, at, profile)
    clock = world.clock
    truth.signals = sorted(([(at, getattr(signal, kind))] if fault is None else []) + list(signals))
    out = io.StringIO()
    result = run_tree(TREE, drivers=drivers, out=out, substitutions={**SWEEP, **REPLAY},
                      max_ticks=int(math.ceil((at + window) / PERIOD)), report_dir=report_dir, operator=operator,
                      log_path=log_path)
    for _ in range(int(SETTLE / PERIOD)):  # the world after the run: nothing may move or heat up by itself
        clock.advance(PERIOD)
    return Case(kind, at, result, world, truth, drivers, out.getvalue(), report_dir)


# ---------------------------------------------------------------- the invariants, on the world's ground truth
def check_invariants(case: Case, reference: Reference, same_profile: bool = True) -> dict:
    """Assert what must hold after any fault at any phase; returns what was measured (for the report).
    ``same_profile``: the case ran on the reference's profile, so its fault-free part must be the reference's
    (another profile's devices take their own time: the episodes before the fault are not compared)."""
    w, truth, at = case.world, case.truth, case.at
    context = f"\n{case.kind} at {at} s: {case.result.outcome} exit {case.result.exit_code}\n{case.out[-2500:]}"
    measured: dict = {}
    wt = w.truth()
    assert wt["scorch_marks"] == [], f"scorched: {wt['scorch_marks']}{context}"
    assert wt["contacts_on_bumps"] == [], f"ironed a bump{context}"
    for e in wt["events"]:  # the sole touches the cloth only where the plan says
        if e["event"] == "iron down":
            assert e["segment"].endswith(CONTACT_SEGMENTS), f"contact at {e['t']:.2f} s during {e['segment']!r}{context}"
    # before the fault, the run is the reference's (the shared controller and the replayed analyses change nothing)
    before = [(round(a, 2), round(b, 2)) for a, b in reference.episodes if b <= at]
    seen = [(round(e["start"], 2), round(e["end"], 2)) for e in wt["iron_contact"]["episodes"] if e["end"] <= at]
    assert seen == before or not same_profile, f"the fault-free part differs from the reference: {seen} vs {before}{context}"
    assert all(d.state is State.FINALIZED for d in case.drivers.devices()), f"drivers not shut down{context}"
    estop = FAULTS[case.kind] is not None and FAULTS[case.kind]["kind"] == "estop"
    if estop:
        measured.update(_no_motion_after_estop(case, context))
    elif case.kind != "dropped_frames":  # a dropped frame exists only when a frame is asked for: in a scan
        down = [e for e in wt["iron_contact"]["episodes"] if e["start"] <= at and (e["end"] is None or e["end"] > at)
                and truth.after(at) and truth.after(at)[0].touching]
        for e in down:
            assert e["end"] is not None and e["end"] - at <= REACTION, \
                f"the iron stayed on the cloth {None if e['end'] is None else round(e['end'] - at, 2)} s{context}"
            measured["iron_down_after_fault_s"] = round(e["end"] - at, 3)
    if not w.robot_stopped:
        assert not w.iron_contact().touching, f"the run ended with the iron on the cloth{context}"
    return measured


def _no_motion_after_estop(case: Case, context: str) -> dict:
    truth, at = case.truth, case.at
    after = truth.after(at)
    assert after and after[0].stopped, f"the e-stop did not stop the robot{context}"
    first = after[0]
    seen = case.result.cause and case.result.cause.get("time")
    assert case.result.cause["kind"] == "estop" and seen - at <= PERIOD + 1e-6, f"e-stop seen at {seen}{context}"
    for s in after:
        assert np.array_equal(s.q, first.q), f"the arm moved at {s.t:.2f} s, after the e-stop{context}"
        assert s.grippers == first.grippers, f"a gripper moved at {s.t:.2f} s{context}"
        assert not s.hot, f"the heater was on at {s.t:.2f} s, after the e-stop{context}"
    quiet = [s for s in after if s.t >= seen + 1e-6]  # once the guard has acted
    for s in quiet:
        assert s.lamps == (False, False), f"a lamp is on at {s.t:.2f} s, after the e-stop{context}"
    rest = next((i for i, s in enumerate(quiet) if all(x.mount == s.mount for x in quiet[i:])), None)
    assert rest is not None, f"the mount never came to rest after the e-stop{context}"
    travel = float(np.hypot(*np.subtract(quiet[rest].mount, after[0].mount)))
    assert quiet[rest].t - at <= 0.35, f"the mount moved until {quiet[rest].t:.2f} s{context}"
    return {"estop_seen_after_s": round(seen - at, 3), "mount_travel_after_estop_rad": round(travel, 4)}


RECOVERS = ("mount_timeout", "drive_fault", "dropped_frames")  # the mission goes on after these


def expected_outcome(case: Case) -> None:
    """The outcome, exit code and cause each fault kind must end with (within the case's window)."""
    kind, result, out = case.kind, case.result, case.out
    if kind.startswith("estop"):
        assert (result.outcome, result.exit_code) == ("ESTOP", 3)
        assert result.cause["kind"] == "estop" and "e-stop" in result.summary["cause"]["message"]
        assert "E-STOP" in out and "(exit 3): robot: e-stop" in out
    elif kind in ("SIGINT", "SIGTERM"):
        assert (result.outcome, result.exit_code) == ("INTERRUPTED", {"SIGINT": 130, "SIGTERM": 143}[kind])
        assert result.cause["kind"] == "signal" and kind in result.cause["message"]
    elif kind in RECOVERS:
        assert result.outcome in ("MAX_TICKS", "SUCCESS"), "the mission did not carry on after the fault"
    else:  # a dead lamp: the mission cannot scan any more; it stops when it next tries, naming the lamp
        assert result.outcome in ("MAX_TICKS", "FAILURE")
        if result.outcome == "FAILURE":
            assert result.exit_code == 1 and any("light 2" in e["error"] for e in result.errors)
