"""Shared by the QA fuzzers: seeded mutations of YAML documents and of raw file bytes.

The test modules here are imported by path (pytest's importlib mode), so the
helpers reach them as the ``mutations`` fixture rather than by import.
"""

from __future__ import annotations

import copy
import random
from types import SimpleNamespace

import pytest
import yaml

WRONG_VALUES = [None, -1, 0, 1e308, float("nan"), "text", "", [], {}, [1, "a"], {"x": 1}, True, "{@}", "{nope}"]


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



@pytest.fixture
def mutations() -> SimpleNamespace:
    """``data(doc, rng)``, ``text(bytes, rng)`` and ``mutants(sources, seed, n)`` (see above)."""
    return SimpleNamespace(data=mutate_data, text=mutate_text, mutants=mutants)
