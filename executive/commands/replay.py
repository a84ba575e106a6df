"""ironing replay FILE [--tick N]: the tree as it stood at a tick of a tick log; step through it like the debugger."""

from __future__ import annotations

import argparse
import sys



def replay(args: argparse.Namespace) -> int:
    from ..errors import UsageError
    from ..prompt import read_commands
    from ..replay import Replay
    from ..ticklog import read_log

    log = read_log(args.file)
    try:
        r = Replay(log, sys.stdout)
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
    r.run(read_commands(sys.stdin, interactive, r.completer()), echo=not interactive, repeat=interactive)
    return 0


def register(subparsers) -> None:
    from ..replay import help_text

    parser = subparsers.add_parser("replay", help="step through a tick log", description=__doc__,
                                   epilog="commands at the prompt (or one per line from a pipe):\n\n" + help_text(),
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("file", help="a tick log (ironing run --log FILE)")
    parser.add_argument("--tick", type=int, default=None, help="show the tree as it stood after tick N")
    parser.set_defaults(func=replay)
