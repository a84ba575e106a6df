"""Tick time of the YAML-built demo tree against the same tree built by hand in py_trees, in one run.

    .venv/bin/python bench/executive.py [--ticks N] [--rounds R]

Both trees use the same behaviour and decorator classes and the same
simulated clock (advanced 0.1 s per tick); the demo repeats itself once it
finishes (a finished root restarts on the next tick). The baseline is the
hand-built tree ticked by py_trees' own ``BehaviourTree.tick()``; the
executive's tree is built by the loader from trees/demo.yaml and ticked by
the executive's :class:`~executive.ticker.Ticker` (visited nodes and status
changes of every tick collected, as ``ironing run`` does); a third figure adds
the JSON Lines tick log with blackboard activity, and a stricter baseline
ticks the hand-built root alone (``root.tick_once()``, no tree manager, no
change tracking). Rounds alternate the
variants so that drift on a shared machine hits both alike. Prints JSON:
medians in ms per tick, the overhead ratio (target <= 1.10) and whether the
executive stays under 1 ms per tick.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import py_trees  # noqa: E402
from py_trees.common import ParallelPolicy  # noqa: E402
from py_trees.composites import Parallel, Selector, Sequence  # noqa: E402
from py_trees.decorators import Inverter  # noqa: E402

from drivers.clock import SimClock  # noqa: E402
from executive import conditions  # noqa: E402
from executive.builder import build_tree  # noqa: E402
from executive.decorators import (BlackboardCondition, ClockTimeout, ConditionNode, Guard, Hooks, Loop,  # noqa: E402
                                  Retry, SkipIf)
from executive.loader import load_document  # noqa: E402
from executive.ticker import Ticker  # noqa: E402
from executive.ticklog import TickLog  # noqa: E402
from skills.common import FailTimes, Increment, Log, SetValue, Wait  # noqa: E402
from skills.ports import Binding  # noqa: E402

DEMO = ROOT / "trees" / "demo.yaml"


def key(k: str) -> Binding:
    return Binding(key=k)


def cond(owner: str, text_key: str, op: str, value, absolute: str) -> BlackboardCondition:
    return BlackboardCondition(owner, conditions.Compare(text_key, False, (), op, value), lambda c: absolute)


def hand_built() -> tuple[py_trees.behaviour.Behaviour, list]:
    """trees/demo.yaml written directly against py_trees (same classes, same keys)."""
    scan_ns = "/main/iteration/scan"
    init = Sequence("init", memory=True, children=[
        SetValue("wrinkles", value=3, key=key("/wrinkles")),
        SetValue("estop", value=False, key=key("/estop")),
        Log("hello", message="dry run: 3 wrinkles to iron")])
    home = Selector("home", memory=True, children=[
        ClockTimeout("slow_home@timeout", Wait("slow_home", seconds=5.0), 1.0),
        Wait("quick_home", seconds=0.2)])
    home = SkipIf("home@skip_if", home, cond("s", "homed", "==", True, f"{scan_ns}/homed"))
    home = Hooks("home@hooks", home, {"on_success": {"set": {f"{scan_ns}/homed": True}, "unset": [],
                                                     "log": "mount homed"}}, "h")
    capture_all = Parallel("capture_all", policy=ParallelPolicy.SuccessOnAll(synchronise=True), children=[
        Retry("capture@retry", FailTimes("capture", times=1, ticks=2), 3),
        Wait("lights", seconds=0.3)])
    scan = Sequence("scan", memory=True, children=[
        home, capture_all, SetValue("mark_done", value=True, key=key(f"{scan_ns}/done"))])
    iron_one = Sequence("iron_one", memory=True, children=[
        ConditionNode("has_wrinkles", cond("c1", "wrinkles", ">", 0, "/wrinkles")),
        Inverter("estop_clear", ConditionNode("estopped", cond("c2", "estop", "==", True, "/estop"))),
        ClockTimeout("press@timeout", Wait("press", seconds=0.5), 2.0),
        Increment("ironed", step=-1, value=key("/wrinkles"), result=key("/wrinkles"))])
    act = Selector("act", memory=True, children=[iron_one, Log("nothing_to_do", message="no wrinkle left")])
    iteration = Sequence("iteration", memory=True, children=[
        scan, act, Increment("count_pass", value=key("/passes"), result=key("/passes"))])
    iteration = Loop("iteration@loop", iteration, 6, cond("u", "wrinkles", "<=", 0, "/wrinkles"))
    iteration = Guard("iteration@while", iteration, cond("w", "estop", "==", False, "/estop"))
    both = conditions.Combine("all", (conditions.Compare("passes", False, (), ">=", 1),
                                      conditions.Compare("wrinkles", True, (), "==", 0)))
    report = Sequence("report", memory=True, children=[
        ConditionNode("clear", BlackboardCondition("r", both, lambda c: "/" + c.key)),
        Log("done", message="cloth clear")])
    root = Sequence("main", memory=True, children=[init, iteration, report])
    initial = [(f"{scan_ns}/frames", 4)]
    return root, initial


def write_initial(initial) -> None:
    client = py_trees.blackboard.Client(name="bench")
    for k, v in initial:
        client.register_key(k, py_trees.common.Access.WRITE)
        client.set(k, v)


def time_ticks(tick, clock: SimClock, ticks: int, warmup: int = 100) -> list[float]:
    for _ in range(warmup):
        tick()
        clock.advance(0.1)
    out = []
    perf = time.perf_counter_ns
    for _ in range(ticks):
        t0 = perf()
        tick()
        out.append((perf() - t0) / 1e6)
        clock.advance(0.1)
    return out


def run_hand(ticks: int, bare: bool = False) -> tuple[list[float], list[str]]:
    """The hand-built tree, ticked by BehaviourTree.tick() (or, bare, by root.tick_once(): no tree manager)."""
    py_trees.blackboard.Blackboard.clear()
    root, initial = hand_built()
    clock = SimClock()
    tree = py_trees.trees.BehaviourTree(root)
    tree.setup(clock=clock)
    write_initial(initial)
    tick = root.tick_once if bare else tree.tick
    statuses = []
    for _ in range(80):
        tick()
        statuses.append(root.status.name)
        clock.advance(0.1)
    return time_ticks(tick, clock, ticks), statuses


def run_yaml(ticks: int, log_dir: str | None = None) -> tuple[list[float], list[str]]:
    py_trees.blackboard.Blackboard.clear()
    built = build_tree(load_document(DEMO))
    clock = SimClock()
    py_trees.trees.setup(built.root, clock=clock)
    write_initial(built.initial_values)
    ticker = Ticker(built, clock, activity=log_dir is not None)
    log = TickLog(Path(log_dir) / "ticks.jsonl", built) if log_dir else None

    def tick():
        record = ticker.tick()
        if log is not None:
            log.write(record)

    statuses = []
    for _ in range(80):
        tick()
        statuses.append(built.root.status.name)
        clock.advance(0.1)
    times = time_ticks(tick, clock, ticks)
    if log is not None:
        log.close()
    return times, statuses


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=3000, help="timed ticks per variant and round")
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()

    t0 = time.perf_counter()
    document = load_document(DEMO)
    build_tree(document)
    load_ms = (time.perf_counter() - t0) * 1e3

    hand, bare, yaml_, logged = [], [], [], []
    same = None
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.rounds):
            h, hs = run_hand(args.ticks)
            b, _ = run_hand(args.ticks, bare=True)
            y, ys = run_yaml(args.ticks)
            g, _ = run_yaml(args.ticks, log_dir=tmp)
            same = (hs == ys) if same is None else (same and hs == ys)
            hand.append(statistics.median(h))
            bare.append(statistics.median(b))
            yaml_.append(statistics.median(y))
            logged.append(statistics.median(g))
    hand_ms, yaml_ms, log_ms = statistics.median(hand), statistics.median(yaml_), statistics.median(logged)
    bare_ms = statistics.median(bare)
    nodes = len(build_tree(document).behaviours)
    ratio = yaml_ms / hand_ms
    print(json.dumps({
        "tree": "trees/demo.yaml",
        "behaviours": nodes,
        "yaml_nodes": len(build_tree(document).nodes),
        "ticks_per_round": args.ticks, "rounds": args.rounds,
        "baseline_hand_built_ms_per_tick_median": round(hand_ms, 5),
        "baseline_bare_tick_once_ms_per_tick_median": round(bare_ms, 5),
        "yaml_executive_ms_per_tick_median": round(yaml_ms, 5),
        "yaml_executive_with_tick_log_ms_per_tick_median": round(log_ms, 5),
        "overhead_ratio": round(ratio, 3),
        "overhead_ratio_vs_bare_tick_once": round(yaml_ms / bare_ms, 3),
        "overhead_ratio_with_tick_log": round(log_ms / hand_ms, 3),
        "load_and_build_ms": round(load_ms, 2),
        "same_statuses_first_80_ticks": same,
        "targets": {"overhead_ratio_max": 1.10, "ms_per_tick_max": 1.0},
        "meets_targets": bool(ratio <= 1.10 and yaml_ms < 1.0),
    }, indent=2))


if __name__ == "__main__":
    main()
