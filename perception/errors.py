"""Errors of the perception layer: each one is a single line that names the file (or the in-memory input)."""

from __future__ import annotations


class PerceptionError(Exception):
    """Base class: ``str(e)`` is ``"<where>: <message>"``, one line, ready for a user."""

    def __init__(self, where: str, message: str):
        self.where = str(where)
        self.message = message
        super().__init__(f"{self.where}: {message}")


class ScanError(PerceptionError):
    """A recorded scan (or an in-memory :class:`perception.scan.Scan`) that cannot be analysed."""


class ConfigFileError(PerceptionError):
    """An analysis configuration file (``--config``) with a bad key or value."""


class ModelError(PerceptionError):
    """A classifier model file that is missing, unreadable or of the wrong kind."""


class TrainingError(PerceptionError):
    """Training data that cannot train a classifier (missing labels, no positive pixel, ...)."""
