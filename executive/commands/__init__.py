"""``ironing`` subcommands: one module per command (or group), each with ``register(subparsers)``.

A new command is a new module here; :mod:`executive.cli` finds it.
"""
