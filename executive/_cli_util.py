"""Helpers the interactive commands share."""

from __future__ import annotations

from .prompt import PROMPT  # noqa: F401  (its home is executive.prompt; the live view reads it here)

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


