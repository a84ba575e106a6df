"""A seeded mutation fuzzer over the files users write: trees, hardware profiles, scenarios.

Each case mutates a shipped, valid file (drop a key, a value of the wrong type,
an unknown node type, a subtree that calls itself, a renamed key, a line cut,
binary junk, truncation, an empty file) and loads it the way ``ironing`` does.
The only acceptable outcomes are: it loads, or it raises ConfigError /
UsageError whose every line names the mutated (or an included) file. Any other
exception is a traceback a user would see, and fails with the mutant's text.
"""

from __future__ import annotations

import copy
import random
import shutil
from pathlib import Path

import py_trees
import pytest
import yaml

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

WRONG_VALUES = [None, -1, 0, 1e308, float("nan"), "text", "", [], {}, [1, "a"], {"x": 1}, True, "{@}", "{nope}"]
CASES_PER_KIND = 120


# ------------------------------------------------------------ mutations
def _paths(data, prefix=()):
    """Every (path, value) in a YAML document, depth first."""
    yield prefix, data
    if isinstance(data, dict):
        for k, v in data.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            yield from _paths(v, prefix + (i,))


def _parent(data, path):
    for key in path[:-1]:
        data = data[key]
    return data


def mutate_data(data, rng: random.Random):
    """A copy of ``data`` with one structural change; None when nothing could be changed."""
    data = copy.deepcopy(data)
    paths = [p for p, _ in _paths(data) if p]
    if not paths:
        return None
    path = rng.choice(paths)
    parent, key = _parent(data, path), path[-1]
    kind = rng.choice(["drop", "wrong", "wrong", "rename", "unknown_type", "self_call", "duplicate"])
    if kind == "drop":
        del parent[key]
    elif kind == "wrong":
        parent[key] = copy.deepcopy(rng.choice(WRONG_VALUES))
    elif kind == "rename" and isinstance(parent, dict):
        parent[f"{key}x"] = parent.pop(key)
    elif kind == "unknown_type" and isinstance(parent, dict) and key == "type":
        parent[key] = "NoSuchSkill"
    elif kind == "self_call" and isinstance(data, dict) and isinstance(data.get("trees"), dict):
        name = rng.choice(list(data["trees"]))
        data["trees"][name]["root"] = {"type": "subtree", "tree": name}
    elif kind == "duplicate" and isinstance(parent, list):
        parent.append(copy.deepcopy(parent[key]))
    else:
        parent[key] = copy.deepcopy(rng.choice(WRONG_VALUES))
    return data


def mutate_text(text: bytes, rng: random.Random) -> bytes:
    kind = rng.choice(["truncate", "junk", "delete_line", "swap_lines", "indent", "empty", "tab"])
    lines = text.split(b"\n")
    if kind == "truncate":
        return text[: rng.randrange(len(text))]
    if kind == "junk":
        at = rng.randrange(len(text))
        return text[:at] + bytes(rng.randrange(256) for _ in range(rng.randint(1, 40))) + text[at:]
    if kind == "delete_line":
        del lines[rng.randrange(len(lines))]
    elif kind == "swap_lines" and len(lines) > 1:
        i = rng.randrange(len(lines) - 1)
        lines[i], lines[i + 1] = lines[i + 1], lines[i]
    elif kind == "indent":
        i = rng.randrange(len(lines))
        lines[i] = b"   " + lines[i]
    elif kind == "tab":
        i = rng.randrange(len(lines))
        lines[i] = b"\t" + lines[i]
    else:
        return b""
    return b"\n".join(lines)


def mutants(sources: list[Path], seed: int, n: int):
    rng = random.Random(seed)
    for i in range(n):
        src = rng.choice(sources)
        raw = src.read_bytes()
        if rng.random() < 0.5:
            data = mutate_data(yaml.safe_load(raw), rng)
            if data is not None:
                yield i, src, yaml.safe_dump(data, sort_keys=False).encode()
                continue
        yield i, src, mutate_text(raw, rng)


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
def test_mutated_trees_load_or_fail_with_file_lines(tmp_path):
    for src in TREES:  # includes resolve next to the mutant
        shutil.copy(src, tmp_path / src.name)
    files = {str(tmp_path / p.name) for p in TREES}

    def load(path):
        document = load_document(path, require_main=False)
        if document.main is not None:
            build_tree(document)
        py_trees.blackboard.Blackboard.clear()

    for i, src, text in mutants(TREES, seed=1, n=CASES_PER_KIND):
        target = tmp_path / src.name
        target.write_bytes(text)
        expect_clean(load, target, files, text)
        shutil.copy(src, target)


def test_mutated_profiles_load_or_fail_with_file_lines(tmp_path):
    def load(path):
        profile = load_profile(path)
        try:
            build_drivers(profile, make_clock(profile), None)
        except (ConfigError, UsageError):
            raise
        except Exception as e:  # as the runner reports a driver that rejects its params
            raise UsageError(f"{profile.path}: cannot build the drivers: {type(e).__name__}: {e}") from None

    for i, src, text in mutants(PROFILES, seed=2, n=CASES_PER_KIND):
        target = tmp_path / f"p{i}.yaml"
        target.write_bytes(text)
        expect_clean(load, target, {str(target)}, text)


def test_mutated_scenarios_load_or_fail_with_file_lines(tmp_path):
    for i, src, text in mutants(SCENARIOS, seed=3, n=CASES_PER_KIND):
        target = tmp_path / f"s{i}.yaml"
        target.write_bytes(text)
        expect_clean(load_scenario, target, {str(target)}, text)


@pytest.mark.parametrize("seed", range(12))
def test_ironing_validate_on_a_mutant_exits_0_or_2_naming_the_file(tmp_path, capsys, seed):
    for src in TREES:
        shutil.copy(src, tmp_path / src.name)
    _, src, text = next(mutants(TREES, seed=100 + seed, n=1))
    (tmp_path / src.name).write_bytes(text)
    code = main(["validate", str(tmp_path / src.name)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code in (0, 2), err
    if code == 2:
        assert err[-1].endswith("problem") or err[-1].endswith("problems")
        assert all(line.startswith(str(tmp_path)) for line in err[:-1]), err
