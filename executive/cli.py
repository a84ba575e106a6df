"""The ``ironing`` command line.

Each module in :mod:`executive.commands` defines ``register(subparsers)``,
adds its parser and sets ``func`` (``args -> exit code``). Errors a user can
fix (bad files, missing devices) are printed as one line each on stderr with
exit code 2; an interrupt exits 130 (SIGINT) or 143 (SIGTERM); any other exception is an internal error (one line, exit 1); no
traceback reaches the user unless ``IRONING_DEBUG=1``. A command module that
cannot be imported is skipped with a warning.
"""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import sys

from drivers.errors import DeviceError
from drivers.yamlsource import ConfigError

from . import commands
from .errors import UsageError
from .signals import exit_code_of


def version() -> str:
    from importlib.metadata import PackageNotFoundError, version as dist_version

    try:
        return dist_version("ironing-executive")
    except PackageNotFoundError:  # run from a checkout that is not installed
        return "unknown (not installed)"


class Parser(argparse.ArgumentParser):
    """argparse, with a suggestion for a mistyped option (``--fats``: did you mean --fast?)."""

    def error(self, message: str):
        if message.startswith("unrecognized arguments: "):
            import difflib

            options = [o for a in self._actions for o in a.option_strings]
            for word in message.split(": ", 1)[1].split():
                close = difflib.get_close_matches(word.split("=")[0], options, n=1, cutoff=0.6)
                if word.startswith("-") and close:
                    message += f"; did you mean {close[0]}?"
                    break
        super().error(message)


def _plain(text: str | None) -> str | None:
    """Help text without reStructuredText's double backticks (docstrings serve Sphinx and --help alike)."""
    return text.replace("``", "") if text else text


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="ironing", description="Robotic ironing executive")
    parser.add_argument("--version", action="version", version=f"ironing {version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=Parser)
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        try:
            module = importlib.import_module(f"{commands.__name__}.{info.name}")
        except Exception as e:  # one broken command must not take the others down
            if os.environ.get("IRONING_DEBUG"):
                raise
            print(f"warning: command {info.name!r} is unavailable: {type(e).__name__}: {e}", file=sys.stderr)
            continue
        register = getattr(module, "register", None)
        if register is not None:
            register(sub)
    for command in sub.choices.values():
        command.description, command.epilog = _plain(command.description), _plain(command.epilog)
        for action in command._actions:
            action.help = _plain(action.help)
    return parser


def exit_status(e: BaseException) -> tuple[int, str]:
    """The exit code and message of an exception a command let escape (``ironing sweep`` records the same).

    130 / 143 for an interrupt (SIGINT / SIGTERM), 2 for an error the user can fix (the message as it is), 1 for a bug.
    """
    if isinstance(e, KeyboardInterrupt):
        return exit_code_of(getattr(e, "signal", None)), "interrupted"
    if isinstance(e, (ConfigError, UsageError, DeviceError)):
        return 2, str(e)
    return 1, f"internal error: {type(e).__name__}: {e}"


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:  # the command's own parser names what it knows (parse_args would say it without a suggestion)
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices[args.command]
        sub.error(f"unrecognized arguments: {' '.join(extra)}")
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt as e:  # 130 for Ctrl-C, 143 for a SIGTERM that interrupted (executive.signals)
        return exit_code_of(getattr(e, "signal", None))
    except BrokenPipeError:  # e.g. `ironing nodes | head -1`: quiet, and no second error at exit's flush
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except Exception as e:  # a user's error: its message; a bug: one line, the traceback on request
        if os.environ.get("IRONING_DEBUG"):
            raise
        code, message = exit_status(e)
        print(message + (" (set IRONING_DEBUG=1 for the traceback)" if code == 1 else ""), file=sys.stderr)
        return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
