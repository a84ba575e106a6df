"""A file cache of the reachability seed grids, shared by the processes of one machine.

A seed grid (:meth:`skills.control.reachability.BaxterReach._solve_grid`) is ~1-2 s of IK per tool that every
process used to redo (each mission of a sweep, each test worker, each ``ironing run``). It is a function of
the robot model, the grid's parameters and the code that solves it, so it is kept in a file named by a hash
of all of them (:func:`grid_key`):

- the key of the in-process cache (rig, tool, IK frame, nominal posture and weight, home posture, grid axes,
  height);
- the URDF text the model is built from, and the versions of PlaCo, NumPy and Python and the machine type
  (the solver's floating point);
- the source of every module of :mod:`skills.control` and of ``drivers/rig.py`` and
  ``drivers/robot_model.py`` (any edit there is a new key: a changed solver never reads an old grid).

A file is written to a temporary name in the same directory and renamed into place, so a reader sees a whole
grid or none, and concurrent writers of the same key write the same bytes. A file that cannot be read is
rebuilt; a directory that cannot be written leaves the cache off for that grid.

Where: ``$IRONING_CACHE_DIR/reach-seeds``, else ``$XDG_CACHE_HOME/ironing/reach-seeds``, else
``~/.cache/ironing/reach-seeds``; ``IRONING_CACHE_DIR=`` (empty) turns the cache off. Clearing it is
deleting that directory (docs/control.md, "Reachability").
"""

from __future__ import annotations

import functools
import hashlib
import os
import platform
import sys
import tempfile
import zipfile
from pathlib import Path

import numpy as np

FORMAT = "ironing-reach-seeds/1"
_ROOT = Path(__file__).resolve().parents[2]
# besides skills/control/*.py: the rig's geometry and where the URDF comes from
_OTHER_SOURCES = ("drivers/rig.py", "drivers/robot_model.py")


def cache_dir() -> Path | None:
    """The cache's directory, or None when it is turned off (``IRONING_CACHE_DIR`` set empty)."""
    env = os.environ.get("IRONING_CACHE_DIR")
    if env is not None:
        return Path(env) / "reach-seeds" if env.strip() else None
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "ironing" / "reach-seeds"


def source_files() -> list[Path]:
    """The source files in the key: skills/control's modules, the rig's and the URDF's."""
    return sorted((_ROOT / "skills" / "control").glob("*.py")) + [_ROOT / p for p in _OTHER_SOURCES]


@functools.lru_cache(maxsize=1)
def code_hash() -> str:
    """sha256 over the source files a grid's solve runs, the URDF text and the numeric libraries' versions."""
    import placo  # noqa: F401  (its version is part of the key)
    from importlib.metadata import version

    from drivers.robot_model import baxter_urdf_text

    h = hashlib.sha256()
    for f in source_files():
        h.update(f.relative_to(_ROOT).as_posix().encode() + b"\0" + f.read_bytes() + b"\0")
    h.update(baxter_urdf_text().encode())
    for part in (version("placo"), np.__version__, sys.version, platform.machine()):
        h.update(b"\0" + part.encode())
    return h.hexdigest()


def grid_key(parts: tuple) -> str:
    """The file key of a grid: ``parts`` (the in-process key: str, bytes, numbers) with :func:`code_hash`."""
    h = hashlib.sha256(FORMAT.encode() + b"\0" + code_hash().encode())
    for p in parts:
        h.update(b"\0" + (p if isinstance(p, bytes) else repr(p).encode()))
    return h.hexdigest()[:40]


def load(key: str) -> dict | None:
    """The grid stored under ``key`` ({(i, j, yaw index): read-only q}), or None (absent, off or unreadable)."""
    d = cache_dir()
    if d is None:
        return None
    try:
        with np.load(d / f"{key}.npz", allow_pickle=False) as f:
            if str(f["format"]) != FORMAT or str(f["key"]) != key:
                return None
            cells, qs = f["cells"], f["q"]
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):  # absent, or not a whole npz (not ours)
        return None
    out = {}
    for c, q in zip(cells.tolist(), qs):
        q = q.copy()
        q.setflags(write=False)
        out[tuple(c)] = q
    return out


def store(key: str, grid: dict) -> Path | None:
    """Write ``grid`` under ``key`` (temporary file, then an atomic rename); the path, or None if not written."""
    d = cache_dir()
    if d is None:
        return None
    keys = sorted(grid)
    cells = np.array(keys, np.int64).reshape(-1, 3)
    qs = np.array([grid[k] for k in keys], np.float64) if keys else np.zeros((0, 0))
    path = d / f"{key}.npz"
    tmp = None
    try:
        d.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=d, prefix=f".{key}.", suffix=".tmp")
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, format=np.array(FORMAT), key=np.array(key), cells=cells, q=qs)
        os.chmod(tmp, 0o644)  # readable by others sharing IRONING_CACHE_DIR (mkstemp makes it 0600)
        os.replace(tmp, path)
        return path
    except OSError:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
        return None
