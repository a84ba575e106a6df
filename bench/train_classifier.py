"""Train the shipped wrinkle classifier (``perception/models/wrinkle_svm.npz``) on varied rendered scans.

The training is the user's: every scene is a scan directory with its ``label.png`` (``ironing sim render``
writes it for the simulator, ``bench/alt_render.py`` for the independent renderer), and the model is fitted
by :func:`perception.training.train_on_scans`, the function behind ``ironing train-classifier``. The same
model comes out of::

    ironing train-classifier --scans /tmp/ironing-train/* --out perception/models/wrinkle_svm.npz

Scenes come from both renderers, with their textures, lights, noise, cloth sizes and poses drawn at random,
plus scenes of each condition class of ``bench/perception.py`` (``--per-class``).

    python bench/train_classifier.py [--sim 24] [--alt 24] [--per-class 3] [--out perception/models/wrinkle_svm.npz]

Seeds: training uses seeds 1000+ (sim) and 2000+ (alt); ``bench/perception.py`` evaluates on seeds below
1000, so no evaluation scene is ever trained on.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from _project import ROOT, sibling as _sibling  # noqa: E402  (first: the package, not this file)

from perception.training import train_on_scans  # noqa: E402

TRAIN_SEEDS = {"sim": 1000, "alt": 2000}


def sim_scene(seed: int, out: Path, **kw) -> Path:
    """Render simulator scene ``seed`` (``random_scenario`` overrides ``kw``) into ``out`` (kept if there)."""
    if not (out / "label.png").is_file():
        from drivers.sim.scan import render_scan
        from drivers.sim.scenario import random_scenario

        render_scan(random_scenario(seed, **kw), out)
    return out


def alt_scene(seed: int, out: Path, **kw) -> Path:
    """Render alt_render scene ``seed`` (``render`` overrides ``kw``) into ``out`` (kept if there)."""
    if not (out / "label.png").is_file():
        _sibling("alt_render").render(seed, out, **kw)
    return out


def training_scenes(data: Path, n_sim: int, n_alt: int, per_class: int) -> list[Path]:
    """The training scan directories (rendered on first use)."""
    dirs = [sim_scene(TRAIN_SEEDS["sim"] + i, data / f"sim_{TRAIN_SEEDS['sim'] + i}") for i in range(n_sim)]
    dirs += [alt_scene(TRAIN_SEEDS["alt"] + i, data / f"alt_{TRAIN_SEEDS['alt'] + i}") for i in range(n_alt)]
    if per_class:
        classes = _sibling("conditions")
        for source, render in (("sim", sim_scene), ("alt", alt_scene)):
            for name in classes.CLASSES:
                for i in range(per_class):
                    seed = TRAIN_SEEDS[source] + 500 + i
                    dirs.append(render(seed, data / f"{source}_{name}_{seed}", **classes.overrides(source, name)))
    return dirs


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sim", type=int, default=24, help="simulator scenes drawn from the whole envelope")
    ap.add_argument("--alt", type=int, default=24, help="alt_render scenes drawn from the whole envelope")
    ap.add_argument("--per-class", type=int, default=0, help="scenes of each condition class, per renderer")
    ap.add_argument("--data", default="/tmp/ironing-train", help="where rendered scenes are cached")
    ap.add_argument("--out", default=str(ROOT / "perception/models/wrinkle_svm.npz"))
    ap.add_argument("--components", type=int, default=300)
    ap.add_argument("--C", type=float, default=1.0)
    ap.add_argument("--sift-source", help="image the SIFT descriptor is taken from (default: the shipped choice)")
    args = ap.parse_args(argv)
    dirs = training_scenes(Path(args.data), args.sim, args.alt, args.per_class)

    def progress(p):
        print(f"[{p.index}/{p.total}] {p.scan.name}: {p.samples} samples, {p.positives} on wrinkles", file=sys.stderr)

    model, summary = train_on_scans(dirs, [None] * len(dirs), sift_source=args.sift_source, progress=progress,
                                    C=args.C, n_components=args.components)
    model.save(args.out)
    print(json.dumps({**summary, "model": args.out}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
