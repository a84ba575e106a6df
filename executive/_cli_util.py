"""Helpers the interactive commands share."""

from __future__ import annotations

from typing import IO, Iterator

PROMPT = "(ironing) "


def read_commands(stream: IO[str], interactive: bool) -> Iterator[str]:
    """Commands from a terminal (with a prompt and line editing) or a pipe, until the end of input."""
    if interactive:
        try:
            import readline  # noqa: F401  (line editing and history for input())
        except ImportError:
            pass
        while True:
            try:
                yield input(PROMPT)
            except EOFError:
                return
    else:
        yield from stream
