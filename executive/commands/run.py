"""ironing run TREE.yaml [--scenario FILE] [--hardware PROFILE] [--max-ticks N] [--rate HZ | --fast] [--report DIR] [--log FILE] [--quiet] [--serve [HOST:]PORT [--serve-rate FPS]] [--record FILE.mcap]: run a tree to its end.

Exit codes: 0 the tree succeeded, 1 it failed, 2 invalid input, 3 an e-stop stopped the mission, 130 Ctrl-C,
143 SIGTERM. After an e-stop that left the iron on the cloth, a run on a terminal offers the operator's step
at an ``e-stop>`` prompt: ``reset`` (once the e-stop is released: reset the robot, then lift the iron) or ``quit``.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Iterator


def positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, not {value}")
    return value


def positive_float(text: str) -> float:
    """A finite number > 0 (``inf`` would make a tick take no time: a --fast run would never advance)."""
    value = float(text)
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, not {text}")
    return value


def add_run_options(parser: argparse.ArgumentParser) -> None:
    """The options ``run`` and ``debug`` share."""
    parser.add_argument("tree", help="the tree file (format ironing-tree/1)")
    parser.add_argument("--scenario", help="the simulated world's scenario (default trees/scenarios/default.yaml)")
    parser.add_argument("--hardware", default=None,
                        help="hardware profile: a file, or a name under trees/hardware "
                             "(default: the tree's hardware:, else sim)")
    parser.add_argument("--max-ticks", type=positive_int, default=None, help="stop (exit 1) after N ticks")
    parser.add_argument("--rate", type=positive_float, default=None,
                        help="ticks per second (default 10); paced in real time unless --fast")
    parser.add_argument("--fast", action="store_true",
                        help="simulated clock advancing 1/rate s per tick, as fast as the machine goes")
    parser.add_argument("--report", metavar="DIR", help="write summary.json and the tick log there")
    parser.add_argument("--log", metavar="FILE", help="write the JSON Lines tick log there")
    parser.add_argument("--substitute", metavar="PATTERN=TYPE", action="append", default=[],
                        help="replace the nodes whose path matches PATTERN (wildcards allowed) by a TYPE node "
                             "(repeatable)")
    parser.add_argument("--substitutions", metavar="FILE",
                        help="replace nodes as a substitutions file says (format ironing-substitutions/1)")
    parser.add_argument("--serve", metavar="[HOST:]PORT", default=None,
                        help="serve a live view of the session on a web page there (host 127.0.0.1 unless given; "
                             "port 0 picks a free one); see docs/live.md")
    add_serve_rate(parser)


def add_serve_rate(parser: argparse.ArgumentParser) -> None:
    """``--serve-rate FPS``: the live view's frames a second in all, shared by the browsers open."""
    from ..live.view import MAX_RATE, MIN_RATE

    def fps(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = float("nan")
        if not MIN_RATE <= value <= 60.0:
            raise argparse.ArgumentTypeError(f"{text!r}: frames a second from {MIN_RATE:g} to 60")
        return value

    parser.add_argument("--serve-rate", metavar="FPS", type=fps, default=MAX_RATE,
                        help=f"with --serve: frames a second the view sends in all, shared by the browsers open, "
                             f"each at least {MIN_RATE:g} (default {MAX_RATE:g}; a browser on this machine costs "
                             "the run CPU for every frame it draws)")


def substitutions_of(args: argparse.Namespace):
    """The substitution rules the options ask for (a file's first, then --substitute's)."""
    from ..substitution import load_substitutions

    rules = load_substitutions(args.substitutions) if args.substitutions else []
    return rules + (load_substitutions(list(args.substitute)) if args.substitute else [])


def operator_lines(stream) -> Iterator[str] | None:
    """The operator's commands after an e-stop: a terminal's lines (prompt ``e-stop>``), None without a terminal."""
    if not stream.isatty():
        return None

    def lines() -> Iterator[str]:
        while True:
            try:
                yield input("e-stop> ")
            except EOFError:
                return

    return lines()


def run_options(args: argparse.Namespace) -> dict:
    """The keyword arguments of :func:`~executive.runner.run_tree` that ``ironing run``'s options ask for
    (``ironing sweep`` runs each mission through this too, so a record reproduces with one ``ironing run``)."""
    return dict(tree_path=args.tree, scenario=args.scenario, hardware=args.hardware, max_ticks=args.max_ticks,
                rate=args.rate or 10.0, fast=args.fast, report_dir=args.report, log_path=args.log,
                substitutions=substitutions_of(args), quiet=getattr(args, "quiet", False))


def run(args: argparse.Namespace) -> int:
    from ..runner import run_tree

    observers, out, view = [], sys.stdout, None
    if args.record:
        from ..recording import McapRecorder

        recorder = McapRecorder(args.record)
        observers.append(recorder)
        out = recorder.tee(out)
    if args.serve is not None:
        from ..live import LiveView

        view = LiveView(args.serve, mode="run", max_rate=args.serve_rate)
        view.announce()
        observers.append(view)
        out = view.tee(out)
    try:
        return run_tree(**run_options(args), operator=operator_lines(sys.stdin), out=out,
                        observers=observers).exit_code
    finally:
        if view is not None:
            view.close()


def register(subparsers) -> None:
    parser = subparsers.add_parser("run", help="run a behaviour tree", description=__doc__)
    add_run_options(parser)
    parser.add_argument("-q", "--quiet", action="store_true",
                        help="print only errors, warnings and the closing summary (the log and report keep all)")
    parser.add_argument("--record", metavar="FILE.mcap", default=None,
                        help="record the run as MCAP for Foxglove: scans, detections, plans, poses, joint "
                             "states, the tree's status per tick, the log (see docs/live.md)")
    parser.set_defaults(func=run)
