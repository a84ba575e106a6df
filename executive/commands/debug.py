"""ironing debug TREE.yaml [run options]: tick a tree step by step from a prompt or a pipe (see help)."""

from __future__ import annotations

import argparse
import sys

from .run import add_run_options, substitutions_of


def debug(args: argparse.Namespace) -> int:
    if args.serve is None:
        return _debug(args, None, sys.stdout)
    from ..live import LiveView

    view = LiveView(args.serve, mode="debug", max_rate=args.serve_rate)
    view.announce()
    try:
        return _debug(args, view, view.tee(sys.stdout))
    finally:
        view.close()


def _debug(args: argparse.Namespace, view, out) -> int:
    from py_trees.common import Status

    from ..debugger import Debugger
    from ..prompt import read_commands
    from ..runner import Session
    from ..signals import Interrupted, RunSignals, exit_code_of

    def new_session() -> Session:
        made = Session(args.tree, scenario=args.scenario, hardware=args.hardware, rate=args.rate or 10.0,
                       fast=args.fast, log_path=args.log, report_dir=args.report, out=out,
                       activity=True, substitutions=substitutions_of(args), observers=[view] if view else None)
        made.signals = signals
        return made

    def restart() -> Session:  # the debugger's `restart`: a fresh session, started
        nonlocal session
        session = new_session()
        session.start()
        return session

    def interrupted() -> bool:
        """Ctrl-C while a command runs: stop it after the tick and return to the prompt (gdb, pdb); SIGTERM ends
        the session."""
        if signals.requested == "SIGINT":
            signals.requested, signals.count = None, 0
            return True
        if signals.requested:
            raise Interrupted(signals.requested)
        return False

    def forget() -> None:  # Ctrl-C at a terminal's prompt: a new prompt, and nothing to stop later
        signals.requested, signals.count = None, 0

    def prompt(lines):
        """A signal at the prompt interrupts (a terminal gives a new prompt); while a command runs, it stops it."""
        for line in lines:
            signals.phase = "running"
            yield line
            signals.phase = "interactive"

    signals = RunSignals()  # a signal at the prompt or in a tick interrupts; once stopping, none does
    with signals.installed():
        try:
            session = new_session()
        except Interrupted as e:
            return exit_code_of(e.signal)
        interactive = sys.stdin.isatty()
        try:
            session.start()
            signals.phase = "interactive"
            debugger = Debugger(session, out, max_ticks=args.max_ticks, restart=restart)
            debugger.interrupted = interrupted
            if interactive:
                print(f"debugging {args.tree}: {len(session.built.nodes)} nodes; `help` lists the commands, "
                      "Tab completes, Ctrl-C stops a continue")
            commands = prompt(read_commands(sys.stdin, interactive, debugger.completer(), on_interrupt=forget))
            if view is not None:  # the browser's commands join the terminal's
                commands = view.commands(commands, debugger, out, echo=not interactive)
            debugger.run(commands, echo=not interactive, repeat=interactive)
            finished = debugger.finished
            outcome = session.ended or (finished.name if finished in (Status.SUCCESS, Status.FAILURE) else "QUIT")
        except KeyboardInterrupt:
            signals.phase = "stopping"
            signals.requested = signals.requested or "SIGINT"
            if session.up:
                session.halt_if_running()
            outcome = "INTERRUPTED"
        except BaseException as e:
            signals.phase = "stopping"
            session.abort(e)
            raise
        signals.phase = "stopping"
        return session.close(outcome).exit_code


def register(subparsers) -> None:
    from ..debugger import help_text

    parser = subparsers.add_parser("debug", help="step through a tree tick by tick", description=__doc__,
                                   epilog="commands at the prompt (or one per line from a pipe):\n\n" + help_text(),
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    add_run_options(parser)
    parser.set_defaults(func=debug)
