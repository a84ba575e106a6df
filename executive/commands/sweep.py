"""``ironing sweep TREE (--random N [--seed S] | --seeds LIST | SCENARIO...) --out DIR [options]``.

Runs one mission per scenario in the simulator on the fast clock, exactly as ``ironing run TREE
--scenario S --fast`` would, on a local process pool (``--jobs``, default: the number of cores) or
a Ray cluster (``--ray auto|HOST:PORT``), and writes ``DIR/sweep.json`` (format ironing-sweep/1),
``DIR/sweep.csv`` and ``DIR/records.jsonl``; drawn scenarios go to ``DIR/scenarios``, the reports
kept to ``DIR/reports``. Exit 0 if every mission passed, 1 if one did not, 130 after Ctrl-C and
143 after SIGTERM (what finished is written), 2 for bad input. docs/sweeps.md explains the records.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
from contextlib import contextmanager
from pathlib import Path

from .run import positive_int


def _seed_list(text: str) -> list[int]:
    try:
        seeds = [int(s) for s in text.replace(",", " ").split()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"a comma-separated list of seeds, not {text!r}") from None
    if not seeds or min(seeds) < 0:
        raise argparse.ArgumentTypeError(f"seeds are numbers >= 0, not {text!r}")
    return seeds


def _seconds(text: str) -> float:
    value = float(text)
    if not (value >= 0 and value != float("inf")):
        raise argparse.ArgumentTypeError(f"a number of seconds >= 0 (0: no limit), not {text}")
    return value


@contextmanager
def _sigterm_stops():
    """SIGTERM stops the sweep as Ctrl-C does (what finished is written; exit 143)."""
    from ..signals import Interrupted

    def stop(signum, frame):
        raise Interrupted("SIGTERM")

    old = signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def register(subparsers) -> None:
    p = subparsers.add_parser("sweep", help="run a tree on many simulated scenarios (process pool or Ray)",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("tree", help="the tree file (format ironing-tree/1)")
    p.add_argument("scenarios", nargs="*", metavar="SCENARIO", help="scenario files to run as they are (right after TREE)")
    p.add_argument("--random", type=positive_int, metavar="N",
                   help="draw N scenarios from `ironing sim random`'s generator, seeds S..S+N-1")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="the first seed of --random (default 0); "
                   "with listed files and --faults random, the first fault's seed")
    p.add_argument("--seeds", type=_seed_list, metavar="LIST", help="draw these seeds (e.g. 14,27,33)")
    p.add_argument("--hardware", default=None,
                   help="hardware profile, as for ironing run (default: the tree's hardware:, else sim); "
                        "sim_direct gives the same records run after run")
    p.add_argument("--jobs", type=positive_int, default=None,
                   help="missions at once (default: the number of cores, or the Ray cluster's CPUs)")
    p.add_argument("--ray", metavar="auto|HOST:PORT",
                   help="run on a Ray cluster: auto joins the running one, HOST:PORT a given head")
    p.add_argument("--timeout", type=_seconds, default=600.0, metavar="S",
                   help="wall seconds a mission may take before it is halted and recorded as a timeout "
                        "(default 600; 0: no limit)")
    p.add_argument("--faults", choices=("none", "random"), default="none",
                   help="random: one fault of a random kind at a random time in each mission")
    p.add_argument("--reports", choices=("none", "failures", "all"), default="failures",
                   help="which missions' report directories (summary, figures, tick log) to keep "
                        "(default failures)")
    p.add_argument("--out", required=True, metavar="DIR", help="where to write sweep.json, sweep.csv, ...")
    p.set_defaults(func=_sweep)


def _sweep(args: argparse.Namespace) -> int:
    from ..sweep.backends import RayUnreachable

    try:
        return _run(args)
    except RayUnreachable as e:  # ray.init may still be blocked in its thread: leave at once
        print(str(e), file=sys.stderr, flush=True)
        sys.stdout.flush()
        os._exit(2)


def _run(args: argparse.Namespace) -> int:
    from drivers.profile import load_profile

    from ..errors import UsageError
    from ..loader import load_document
    from ..sweep.backends import ProcessBackend, RayBackend, exclude_of
    from ..sweep.driver import check_out, prepare_out, run_sweep
    from ..sweep.jobs import plan_missions
    from ..sweep.progress import Progress, plural, summary_lines

    if args.seed < 0:
        raise UsageError(f"--seed must be >= 0, not {args.seed}")
    seeds = list(args.seeds or []) + (list(range(args.seed, args.seed + args.random)) if args.random else [])
    if not seeds and not args.scenarios:
        raise UsageError("ironing sweep: give --random N, --seeds LIST or scenario files")
    document = load_document(args.tree)  # a bad tree is one error now, not one per mission
    profile = load_profile(args.hardware or document.hardware or "sim")
    if profile.clock != "sim":
        raise UsageError(f"{profile.path}: a sweep runs in the simulator, but this profile has clock: wall")
    out = Path(args.out)
    check_out(out)
    # the cluster first: an address that does not answer fails before any work
    backend = RayBackend(args.ray, args.jobs, exclude=exclude_of(out)) if args.ray else \
        ProcessBackend(args.jobs or os.cpu_count() or 1)
    try:
        prepare_out(out)
        timeout = args.timeout or None
        jobs = plan_missions(args.tree, seeds=seeds, files=list(args.scenarios), out=out, hardware=args.hardware,
                             faults=args.faults, fault_seed=args.seed, reports=args.reports, timeout_s=timeout)
    except BaseException:
        backend.close(wait=False)
        raise
    print(f"sweep: {plural(len(jobs), 'mission')} of {args.tree} on {backend.kind} ({backend.slots} at once)"
          + (f" at {args.ray}" if args.ray else ""), flush=True)
    settings = {"tree": args.tree, "hardware": args.hardware, "faults": args.faults, "seeds": seeds,
                "scenarios": list(args.scenarios), "timeout_s": timeout, "reports": args.reports}
    progress = Progress(len(jobs))
    with _sigterm_stops():
        outcome = run_sweep(jobs, backend, out, settings, progress)
    for line in summary_lines(outcome.document, outcome.written):
        print(line)
    return outcome.exit_code
