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


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="ironing", description="Robotic ironing executive")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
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
    args = parser.parse_args(argv)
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
