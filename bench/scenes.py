"""The rendered scenes the perception benches train and measure on: two renderers, condition classes, a cache.

Sources: ``sim`` (the simulator: ``drivers.sim.random_scenario`` + ``render_scan``, which also writes
``label.png``) and ``alt`` (``bench/alt_render.py``, independent of the simulator). A scene is a scan
directory with ``truth.json`` and ``label.png``.

Condition classes (issue 13), each asked of each renderer in its own terms:

====================  ==========================================  ======================================
class                 simulator (``random_scenario`` keywords)    alt_render (``conditions``)
====================  ==========================================  ======================================
``mixed``             the whole envelope (defaults)               a random mix
``dark``              base albedo 0.15-0.3                        ``dark`` (0.15-0.3)
``striped``           ``stripes`` texture (+-5-30%)               ``striped`` (+-10-30%)
``plaid``             ``plaid`` texture                           ``plaid`` (tartan of thin dark lines)
``print``             ``print`` texture (up to 70%)               ``print`` (60-90% darker motifs)
``subtle``            wrinkles 1.0-1.5 mm high                    ``subtle`` (1.0-1.5 mm)
``curved``            every wrinkle of 8 cm or more an arc        ``curved`` (arcs bulging 1-2 cm)
``askew``             a 40-50 x 30-40 cm cloth, turned, shifted   ``askew`` (turned 5-15 deg, shifted)
``unequal_lamps``     lamp 2 at 70-130% of lamp 1                 ``unequal_lamps``
====================  ==========================================  ======================================

Seeds: evaluation uses seeds below 1000 (``mixed`` from 0, class ``k`` of ``CLASSES`` from 100 + 50 k),
at most :data:`EVAL_SEEDS` of them a class (``mixed``: 100);
training 1000 and above (:data:`TRAIN_SEED`), so no evaluation scene is ever trained on.

A scene directory carries ``render.json`` (renderer, seed, keywords and a fingerprint of the renderer's
source); a cached scene whose stamp differs is rendered again.
"""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

from _project import ROOT, sibling as _sibling  # noqa: E402  (first: the package, not this file)

CLASSES = ("dark", "striped", "plaid", "print", "subtle", "curved", "askew", "unequal_lamps")
SOURCES = ("sim", "alt")
TRAIN_SEED = {"sim": 1000, "alt": 2000}
EVAL_SEEDS = 50  # evaluation seeds of a condition class (100 + 50 k ... 100 + 50 k + 49); mixed: 0-99

SIM_CLASS = {
    "mixed": {},
    "dark": {"albedo_base": (0.15, 0.3)},
    "striped": {"textures": ("stripes",)},
    "plaid": {"textures": ("plaid",)},
    "print": {"textures": ("print",)},
    "subtle": {"wrinkle_height": (0.001, 0.0015)},
    "curved": {"curved_probability": 1.0, "wrinkle_length": (0.08, 0.30)},
    "askew": {"cloth_size": ((0.40, 0.50), (0.30, 0.40)), "max_angle_deg": 15.0},
    "unequal_lamps": {"unequal_lamps_probability": 1.0},
}


def add_scene_arguments(ap, mixed: int, per_class: int) -> None:
    """The evaluation scenes a bench reads: ``--mixed``, ``--per-class``, ``--classes``, ``--sources``, ``--data``."""
    ap.add_argument("--mixed", type=int, default=mixed, help="scenes of the whole envelope, per renderer")
    ap.add_argument("--per-class", type=int, default=per_class, help="scenes of each condition class, per renderer")
    ap.add_argument("--classes", nargs="+", choices=CLASSES, default=list(CLASSES))
    ap.add_argument("--sources", nargs="+", choices=SOURCES, default=list(SOURCES))
    ap.add_argument("--min-wrinkles", type=int, default=0,
                    help="more scenes of a class (in seed order) until it holds this many true wrinkles")
    ap.add_argument("--data", default="/tmp/ironing-bench", help="where rendered scenes are cached")


def overrides(source: str, name: str) -> dict:
    """The renderer keywords that make a scene of class ``name``."""
    if source == "sim":
        return dict(SIM_CLASS[name])
    return {} if name == "mixed" else {"conditions": [name]}


def eval_seed(name: str, i: int) -> int:
    return i if name == "mixed" else 100 + 50 * CLASSES.index(name) + i


RENDERER_FILES = {"sim": ("drivers/sim/*.py", "drivers/scanfile.py", "drivers/mount_model.py", "drivers/rig.py"),
                  "alt": ("bench/alt_render.py",)}


def _fingerprint(source: str) -> str:
    files = sorted(f for pattern in RENDERER_FILES[source] for f in ROOT.glob(pattern))
    h = hashlib.sha1()
    for f in files:
        h.update(f.read_bytes())
    return h.hexdigest()[:12]


_PRINTS: dict = {}


def scene(source: str, seed: int, out: Path, **kw) -> Path:
    """Render scene ``seed`` of ``source`` with renderer keywords ``kw`` into ``out``, unless it is cached."""
    if source not in _PRINTS:
        _PRINTS[source] = _fingerprint(source)
    stamp = {"source": source, "seed": seed, "keywords": {k: list(v) if isinstance(v, tuple) else v
                                                          for k, v in sorted(kw.items())},
             "renderer": _PRINTS[source]}
    f = out / "render.json"
    if f.is_file() and (out / "label.png").is_file() and json.loads(f.read_text()) == json.loads(json.dumps(stamp)):
        return out
    if out.exists():
        shutil.rmtree(out)
    if source == "sim":
        import yaml

        from drivers.sim.scan import render_scan
        from drivers.sim.scenario import random_scenario

        sc = random_scenario(seed, **kw)
        render_scan(sc, out)
        (out / "scenario.yaml").write_text(yaml.safe_dump(sc.to_dict(), sort_keys=False))
    else:
        _sibling("alt_render").render(seed, out, **kw)
    f.write_text(json.dumps(stamp))
    return out


def eval_scenes(data: Path, source: str, name: str, n: int, min_wrinkles: int = 0) -> list[Path]:
    """The ``n`` evaluation scenes of class ``name`` (or ``mixed``) from ``source``, then (``min_wrinkles``) the
    next ones in seed order until the scenes hold at least ``min_wrinkles`` true permanent wrinkles as
    ``bench/scoring.py`` counts them (:data:`EVAL_SEEDS` scenes at most; ``mixed`` 100): with 26, one wrinkle
    is at most 1 / 51 = 0.02 of a class's F1 where the others are all found and nothing false is reported.
    No scene is ever chosen by what the analysis makes of it, only by its truth."""
    permanent = _sibling("scoring").permanent
    out, held, cap = [], 0, 2 * EVAL_SEEDS if name == "mixed" else EVAL_SEEDS
    for i in range(cap):
        if i >= n and held >= min_wrinkles:
            break
        d = scene(source, eval_seed(name, i), data / f"{source}_{name}_{eval_seed(name, i):03d}",
                  **overrides(source, name))
        out.append(d)
        held += len(permanent(json.loads((d / "truth.json").read_text())))
    return out


def train_scenes(data: Path, source: str, name: str, n: int) -> list[Path]:
    """``n`` training scenes (seeds from :data:`TRAIN_SEED`) of class ``name`` (or ``mixed``)."""
    base = TRAIN_SEED[source] + (0 if name == "mixed" else 100 + 50 * CLASSES.index(name))
    return [scene(source, base + i, data / f"{source}_{name}_{base + i}", **overrides(source, name))
            for i in range(n)]
