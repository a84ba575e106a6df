"""The reachability seed grids' file cache (skills/control/seed_cache.py): solved once a machine, never stale."""

from __future__ import annotations

import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from drivers.rig import Rig
from skills.control import BaxterController, reachability, seed_cache
from skills.control.reachability import BaxterReach

STEP = 0.25  # a coarse grid: a few dozen solves, not the mission's hundreds


@pytest.fixture(scope="module")
def ctrl() -> BaxterController:
    return BaxterController(Rig())


@pytest.fixture
def cache(tmp_path, monkeypatch) -> Path:
    monkeypatch.setenv("IRONING_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(reachability, "_GRIDS", {})  # no grid of this process' earlier tests
    return tmp_path / "reach-seeds"


def _build(ctrl, step=STEP) -> dict:
    reach = BaxterReach(ctrl, grid_step=step)
    tool = ctrl.tool("iron")
    reach._build(tool)
    return reach._seeds[(tool.kind, tool.arm)]


def test_a_second_process_reads_the_grid_the_first_solved(ctrl, cache, monkeypatch):
    solved = _build(ctrl)
    files = list(cache.glob("*.npz"))
    assert len(solved) > 10 and len(files) == 1
    assert not list(cache.glob(".*.tmp"))  # the temporary file was renamed into place
    monkeypatch.setattr(reachability, "_GRIDS", {})  # as a fresh process: nothing in memory

    def no_solve(*a, **k):
        raise AssertionError("solved again although the file cache holds the grid")

    monkeypatch.setattr(BaxterReach, "_solve_grid", no_solve)
    loaded = _build(ctrl)
    assert loaded.keys() == solved.keys()
    for k, q in solved.items():  # bit for bit: the planners' choices cannot change
        assert loaded[k].dtype == q.dtype and np.array_equal(loaded[k], q)
        assert not loaded[k].flags.writeable


def test_another_grid_or_another_code_version_is_another_file(ctrl, cache, monkeypatch):
    _build(ctrl)
    _build(ctrl, step=0.3)
    assert len(list(cache.glob("*.npz"))) == 2
    key = (repr(Rig()), "iron", b"\x00", 0.1)
    before = seed_cache.grid_key(key)
    monkeypatch.setattr(seed_cache, "code_hash", lambda: "an edited solver")
    assert seed_cache.grid_key(key) != before


def test_the_key_covers_every_module_the_solve_runs(ctrl, cache):
    """Every skills.control module loaded once a grid is built, and the rig's and URDF's modules, are hashed."""
    _build(ctrl)
    root = Path(seed_cache.__file__).resolve().parents[2]
    hashed = {p.resolve() for p in seed_cache.source_files()}
    loaded = {Path(m.__file__).resolve() for name, m in list(sys.modules.items())
              if name.startswith(("skills.control", "drivers.rig", "drivers.robot_model")) and getattr(m, "__file__", None)}
    assert loaded and loaded <= hashed
    assert root / "drivers" / "robot_model.py" in hashed


def test_an_unreadable_file_is_solved_again_and_replaced(ctrl, cache, monkeypatch):
    solved = _build(ctrl)
    (path,) = cache.glob("*.npz")
    path.write_bytes(b"PK\x03\x04 cut short")  # as a disk-full write by something else would leave it
    monkeypatch.setattr(reachability, "_GRIDS", {})
    again = _build(ctrl)
    assert again.keys() == solved.keys()
    assert seed_cache.load(path.stem).keys() == solved.keys()


def test_an_empty_cache_dir_setting_turns_the_cache_off(ctrl, tmp_path, monkeypatch):
    monkeypatch.setenv("IRONING_CACHE_DIR", "")
    monkeypatch.setattr(reachability, "_GRIDS", {})
    assert seed_cache.cache_dir() is None
    assert _build(ctrl)
    assert seed_cache.store("k", {(0, 0, 0): np.zeros(3)}) is None and seed_cache.load("k") is None


def test_concurrent_writers_never_show_a_reader_half_a_grid(cache):
    grid = {(i, j, k): np.full(15, i + 0.1 * j + 0.01 * k) for i in range(8) for j in range(8) for k in range(8)}
    seen, errors = [], []

    def writer():
        for _ in range(15):
            seed_cache.store("same", grid)

    def reader():
        for _ in range(60):
            g = seed_cache.load("same")
            if g is not None:
                seen.append(len(g))
                if any(not np.array_equal(g[c], grid[c]) for c in grid):
                    errors.append("a loaded grid differs")

    threads = [threading.Thread(target=f) for f in (writer, writer, writer, reader, reader)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors and all(n == len(grid) for n in seen)
    assert [p.name for p in cache.iterdir()] == ["same.npz"]  # no temporary file left behind
