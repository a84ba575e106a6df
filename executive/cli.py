"""The ``ironing`` command line.

Each module in :mod:`executive.commands` defines ``register(subparsers)``,
adds its parser and sets ``func`` (``args -> exit code``). Errors a user can
fix (bad files, missing devices) are printed as one line each on stderr with
exit code 2; no traceback reaches the user unless ``IRONING_DEBUG=1``.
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


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="ironing", description="Robotic ironing executive")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        register = getattr(module, "register", None)
        if register is not None:
            register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        return 130
    except (ConfigError, UsageError, DeviceError) as e:
        if os.environ.get("IRONING_DEBUG"):
            raise
        print(str(e), file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
