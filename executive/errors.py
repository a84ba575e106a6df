"""Errors the executive shows to the user as one line (exit code 2)."""

from __future__ import annotations


class UsageError(Exception):
    """A user-facing error: printed as it is, exit 2 (a run that cannot start as asked, a bad option)."""
