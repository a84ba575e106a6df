"""ironing debug TREE.yaml [run options]: tick a tree step by step from a prompt or a pipe (see help)."""

from __future__ import annotations

import argparse
import signal
import sys

from .run import add_run_options, substitutions_of


def debug(args: argparse.Namespace) -> int:
    from py_trees.common import Status

    from ..debugger import Debugger
    from ..prompt import read_commands
    from ..runner import Session

    def new_session() -> Session:
        nonlocal session
        session = Session(args.tree, scenario=args.scenario, hardware=args.hardware, rate=args.rate or 10.0,
                          fast=args.fast, log_path=args.log, report_dir=args.report, out=sys.stdout, activity=True,
                          substitutions=substitutions_of(args))
        session.start()  # a session that fails to start is aborted below
        return session

    interactive = sys.stdin.isatty()
    debugger = None
    busy = False

    def on_term(signum, frame):
        raise KeyboardInterrupt

    def on_int(signum, frame):
        # gdb and pdb: Ctrl-C stops what runs and returns to the prompt; at a terminal's prompt, a new prompt
        if busy and debugger is not None:
            debugger.request_pause()
        else:
            raise KeyboardInterrupt

    old_term = signal.signal(signal.SIGTERM, on_term)
    old_int = signal.signal(signal.SIGINT, on_int)
    session = None
    try:
        session = new_session()
        debugger = Debugger(session, sys.stdout, max_ticks=args.max_ticks, restart=new_session)
        if interactive:
            print(f"debugging {args.tree}: {len(session.built.nodes)} nodes; `help` lists the commands, "
                  "Tab completes, Ctrl-C stops a continue")

        def commands():
            nonlocal busy
            for line in read_commands(sys.stdin, interactive, debugger.completer()):
                busy = True
                yield line
                busy = False

        debugger.run(commands(), echo=not interactive, repeat=interactive)
        finished = debugger.finished
        outcome = finished.name if finished in (Status.SUCCESS, Status.FAILURE) else "QUIT"
    except KeyboardInterrupt:
        session = debugger.s if debugger is not None else session
        if session is not None and session.up:
            session.halt_if_running()
        outcome = "INTERRUPTED"
    except BaseException:
        session = debugger.s if debugger is not None else session
        if session is not None:
            session.abort()
        raise
    finally:
        signal.signal(signal.SIGTERM, old_term)
        signal.signal(signal.SIGINT, old_int)
    return debugger.s.close(outcome).exit_code if debugger is not None else session.close(outcome).exit_code


def register(subparsers) -> None:
    from ..debugger import help_text

    parser = subparsers.add_parser("debug", help="step through a tree tick by tick", description=__doc__,
                                   epilog="commands at the prompt (or one per line from a pipe):\n\n" + help_text(),
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    add_run_options(parser)
    parser.set_defaults(func=debug)
