"""Imported first by the bench scripts, so that they import the project's packages and not bench/ siblings.

``bench/executive.py`` and ``bench/perception.py`` carry the names of the packages they measure, and a script's
own folder comes first on ``sys.path``: importing this module puts the project root there instead.
:func:`sibling` loads another bench script by its path (``sibling("alt_render")``).
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BENCH = Path(__file__).resolve().parent
sys.path[:] = [str(ROOT)] + [p for p in sys.path if Path(p or ".").resolve() not in (BENCH, ROOT)]


def sibling(name: str):
    """The bench script ``bench/<name>.py`` as a module (loaded once)."""
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, BENCH / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module
