"""A seeded mutation fuzzer over the files users write: trees, hardware profiles, scenarios.

Each case mutates a shipped, valid file (drop a key, a value of the wrong type,
an unknown node type, a subtree that calls itself, a renamed key, a line cut,
binary junk, truncation, an empty file) and loads it the way ``ironing`` does.
The only acceptable outcomes are: it loads, or it raises ConfigError /
UsageError whose every line names the mutated (or an included) file. Any other
exception is a traceback a user would see, and fails with the mutant's text.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import py_trees
import pytest

from drivers.profile import build_drivers, load_profile, make_clock
from drivers.sim.scenario import load_scenario
from drivers.yamlsource import ConfigError
from executive.builder import build_tree
from executive.cli import main
from executive.errors import UsageError
from executive.loader import load_document

ROOT = Path(__file__).resolve().parents[2]
TREES = sorted((ROOT / "trees").glob("*.yaml"))
PROFILES = sorted((ROOT / "trees" / "hardware").glob("*.yaml"))
SCENARIOS = sorted((ROOT / "tests" / "scenarios").glob("*.yaml")) + [ROOT / "trees" / "scenarios" / "default.yaml"]
SCENARIOS = [p for p in SCENARIOS if not p.name.endswith(".expect.yaml")]

CASES_PER_KIND = 120


def expect_clean(load, path: Path, files: set[str], text: bytes) -> None:
    """``load(path)`` succeeds or fails with one-line problems naming one of ``files``."""
    try:
        load(path)
    except (ConfigError, UsageError) as e:
        lines = str(e).strip().splitlines()
        assert lines, f"an empty error message for:\n{text[:2000]!r}"
        for line in lines:
            assert any(line.startswith(f) for f in files), f"{line!r} names no file; mutant:\n{text[:2000]!r}"
    except Exception as e:
        pytest.fail(f"{type(e).__name__}: {e}\nmutant of {path.name}:\n{text[:2000]!r}")


# ------------------------------------------------------------ the fuzzers
def test_mutated_trees_load_or_fail_with_file_lines(tmp_path, mutations):
    for src in TREES:  # includes resolve next to the mutant
        shutil.copy(src, tmp_path / src.name)
    files = {str(tmp_path / p.name) for p in TREES}

    def load(path):
        document = load_document(path, require_main=False)
        if document.main is not None:
            build_tree(document)
        py_trees.blackboard.Blackboard.clear()

    for i, src, text in mutations.mutants(TREES, seed=1, n=CASES_PER_KIND):
        target = tmp_path / src.name
        target.write_bytes(text)
        expect_clean(load, target, files, text)
        shutil.copy(src, target)


def test_mutated_profiles_load_or_fail_with_file_lines(tmp_path, mutations):
    def load(path):
        profile = load_profile(path)
        try:
            build_drivers(profile, make_clock(profile), None)
        except (ConfigError, UsageError):
            raise
        except Exception as e:  # as the runner reports a driver that rejects its params
            raise UsageError(f"{profile.path}: cannot build the drivers: {type(e).__name__}: {e}") from None

    for i, src, text in mutations.mutants(PROFILES, seed=2, n=CASES_PER_KIND):
        target = tmp_path / f"p{i}.yaml"
        target.write_bytes(text)
        expect_clean(load, target, {str(target)}, text)


def test_mutated_scenarios_load_or_fail_with_file_lines(tmp_path, mutations):
    for i, src, text in mutations.mutants(SCENARIOS, seed=3, n=CASES_PER_KIND):
        target = tmp_path / f"s{i}.yaml"
        target.write_bytes(text)
        expect_clean(load_scenario, target, {str(target)}, text)


@pytest.mark.parametrize("seed", range(12))
def test_ironing_validate_on_a_mutant_exits_0_or_2_naming_the_file(tmp_path, capsys, mutations, seed):
    for src in TREES:
        shutil.copy(src, tmp_path / src.name)
    _, src, text = next(mutations.mutants(TREES, seed=100 + seed, n=1))
    (tmp_path / src.name).write_bytes(text)
    code = main(["validate", str(tmp_path / src.name)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code in (0, 2), err
    if code == 2:
        assert err[-1].endswith("problem") or err[-1].endswith("problems")
        assert all(line.startswith(str(tmp_path)) for line in err[:-1]), err
