"""Helpers the interactive commands share."""

from __future__ import annotations

from typing import IO, Iterator

PROMPT = "(ironing) "
FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


def check_figure_path(path: str | None, option: str = "--figure") -> None:
    """Refuse (UsageError) a figure path matplotlib would mangle: a directory, or no known suffix.

    Checked before any work, so a long analysis is not lost to a typo.
    """
    if path is None:
        return
    from pathlib import Path

    from .errors import UsageError

    p = Path(path)
    if p.is_dir() or p.suffix.lower() not in FIGURE_SUFFIXES:
        # matplotlib would append .png to a name without a suffix, and refuse .txt with a traceback
        raise UsageError(f"{path}: {option} names a figure file ending in {', '.join(FIGURE_SUFFIXES)}")


def command_lines(commands) -> Iterator[str]:
    """The commands of a script or prompt, stripped, without blank lines and ``#`` comments."""
    for line in commands:
        line = line.strip()
        if line and not line.startswith("#"):
            yield line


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
