"""``ironing replay FILE [--tick N] [--serve [HOST:]PORT]``: the tree as it stood at a tick of a tick log; step through it like the debugger."""

from __future__ import annotations

import argparse
import sys

from ..prompt import read_commands
from .run import add_serve_rate


def replay(args: argparse.Namespace) -> int:
    from ..errors import UsageError
    from ..ticklog import read_log

    log = read_log(args.file)
    if args.serve is None:
        return _replay(args, log, None, sys.stdout)
    if not log.header.get("yaml"):
        raise UsageError(f"{args.file}: this tick log has no YAML node list (an older format): the live view "
                         "cannot draw its tree")
    from ..live import LiveView

    view = LiveView(args.serve, mode="replay", max_rate=args.serve_rate)
    try:
        return _replay(args, log, view, view.tee(sys.stdout))
    finally:
        view.close()


def _replay(args: argparse.Namespace, log, view, out) -> int:
    from ..errors import UsageError
    from ..replay import Replay

    try:
        r = Replay(log, out)
    except (KeyError, TypeError, ValueError) as e:
        raise UsageError(f"{args.file}: not a readable tick log header ({type(e).__name__}: {e})") from None
    end = log.end
    outcome = f"{end['outcome']} after {end['ticks']} tick(s)" if end else "no end record (the run did not finish)"
    torn = "; the last line was cut off" if log.torn else ""
    print(f"replay of {log.header.get('tree')}: {len(log.records)} record(s), {outcome}{torn}")
    if args.tick is not None:
        index = -1 if args.tick == 0 else r.index_of_tick(args.tick)
        if index is None:
            raise UsageError(f"{args.file}: no tick {args.tick} in the log (ticks 1..{r.last_tick()})")
        r.goto(index)
        r.do_tree([])
    else:
        print(f"at {r.where()} (ticks 1..{r.last_tick()}); `help` lists the commands")
    interactive = sys.stdin.isatty()
    commands = read_commands(sys.stdin, interactive, r.completer())
    if view is not None:  # the browser's commands (and its timeline slider) join the terminal's
        view.announce()
        commands = view.commands(commands, r, out, echo=not interactive)
    r.run(commands, echo=not interactive, repeat=interactive)
    return 0


def register(subparsers) -> None:
    from ..replay import help_text

    parser = subparsers.add_parser("replay", help="step through a tick log", description=__doc__.replace("``", ""),
                                   epilog="commands at the prompt (or one per line from a pipe):\n\n" + help_text(),
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("file", help="a tick log (ironing run --log FILE)")
    parser.add_argument("--tick", type=int, default=None, help="show the tree as it stood after tick N")
    parser.add_argument("--serve", metavar="[HOST:]PORT", default=None,
                        help="serve the replay on a web page there, with a timeline slider (host 127.0.0.1 "
                             "unless given); see docs/live.md")
    add_serve_rate(parser)
    parser.set_defaults(func=replay)
