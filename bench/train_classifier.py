"""Train the shipped wrinkle classifier (``perception/models/wrinkle_svm.npz``) on varied rendered scans.

The training is the user's: every scene is a scan directory with its ``label.png`` (``ironing sim render``
writes it for the simulator, ``bench/alt_render.py`` for the independent renderer), and the model is fitted
by :func:`perception.training.train_on_scans`, the function behind ``ironing train-classifier``. The shipped
model (SIFT of both images and a finer descriptor of the log ratio, docs/perception.md "A finer descriptor of
the ratio") was made by (its ``info["trained_by"]``)::

    python bench/train_classifier.py --mixed 4 --per-class 2 --sift-source both
        --more sim/striped=3 sim/askew=3 sim/subtle=3 alt/subtle=3 --extra-sift ratio:6
        --data /tmp/ironing-train --out perception/models/wrinkle_svm.npz         (52 scenes; one line)

``--extra-sift`` given with no value trains without the extra descriptor (the models before it). The first
shipped model (SIFT of the combined image) predates the recording of its training. The two candidates of SIFT
of both images measured in docs/perception.md were made by (each file's ``info["trained_by"]``; today add
``--extra-sift`` with no value for the same features)::

    python bench/train_classifier.py --mixed 4 --per-class 2 --sift-source both
        --more sim/striped=3 sim/askew=3 sim/subtle=3 --data DIR                  (49 scenes; one line)
    python bench/train_classifier.py --mixed 4 --per-class 2 --sift-source both
        --more sim/striped=3 sim/askew=3 sim/subtle=3 --residual 8 --data DIR     (57 scenes; one line)

Scenes (``bench/scenes.py``, training seeds only): ``--mixed`` scenes of the whole envelope and
``--per-class`` scenes of every condition class, from each renderer, ``--more SOURCE/CLASS=N`` more
scenes of the classes named (the next training seeds), and ``--residual N`` simulator scenes in which some
wrinkles are what the iron left of them (:func:`residual_scene`; after every ironing the mission scans such
a cloth). In every scene, the wrinkles standing below the label's 0.5 mm are given to the training as known
negatives (:func:`negatives_of`). ``--mine N``: N rounds of hard-example mining on the training scenes
(:func:`perception.training.mined_from_scan`; measured, not kept: docs/perception.md).

    python bench/train_classifier.py [--mixed 16] [--per-class 3] [--more SOURCE/CLASS=N ...] [--residual N]
                                     [--mine N [--mine-cells 300] [--mine-false-cells M]]
                                     [--out perception/models/wrinkle_svm.npz]
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

from _project import ROOT, sibling as _sibling  # noqa: E402  (first: the package, not this file)

from perception.training import train_on_scans  # noqa: E402


def parse_more(specs: list[str]) -> dict[tuple[str, str], int]:
    """``SOURCE/CLASS=N`` (``sim/striped=3``): N more training scenes of that class from that renderer."""
    sc = _sibling("scenes")
    out: dict[tuple[str, str], int] = {}
    for spec in specs:
        key, sep, n = spec.partition("=")
        source, _, name = key.partition("/")
        if not sep or source not in sc.SOURCES or name not in ("mixed",) + sc.CLASSES or not n.isdigit():
            raise SystemExit(f"--more {spec!r}: expected SOURCE/CLASS=N, SOURCE one of {sc.SOURCES}, "
                             f"CLASS mixed or one of {sc.CLASSES}")
        out[(source, name)] = out.get((source, name), 0) + int(n)
    return out


def training_scenes(data: Path, mixed: int, per_class: int, more: dict | None = None) -> list[Path]:
    """The training scan directories (rendered on first use): ``mixed`` and ``per_class`` scenes per renderer,
    plus ``more[(source, class)]`` scenes of the classes named there (the next training seeds)."""
    sc = _sibling("scenes")
    more = more or {}
    dirs = []
    for source in sc.SOURCES:
        dirs += sc.train_scenes(data, source, "mixed", mixed + more.get((source, "mixed"), 0))
        for name in sc.CLASSES:
            dirs += sc.train_scenes(data, source, name, per_class + more.get((source, name), 0))
    return dirs


RESIDUAL_SEED = 1700  # training seeds of the residual scenes (bench/scenes.py: training seeds are >= 1000)
# what the iron leaves of a wrinkle, as a fraction of its height: one slide pass multiplies it by 0.08, a
# 0.6-1.2 s press by 0.37-0.14 (drivers/sim/scenario.py, slide_pass_factor, press_tau_s 0.6 s)
RESIDUAL_FRACTION = (0.04, 0.15)


def residual_scene(data: Path, seed: int) -> Path:
    """A simulator scene of the whole envelope (``random_scenario(seed)``) in which each wrinkle, with
    probability 1/2 (at least one), is what the iron left of it: its height times a fraction drawn from
    :data:`RESIDUAL_FRACTION` (``sim_residual_SEED`` under ``data``, rendered on first use). The renderer's
    label marks only what still stands 0.5 mm; the rest is the scene's negatives (:func:`negatives_of`)."""
    import dataclasses

    import numpy as np
    import yaml

    from drivers.sim.generator import random_scenario
    from drivers.sim.scan import render_scan

    sc = _sibling("scenes")
    out = data / f"sim_residual_{seed}"
    stamp = {"source": "sim", "seed": seed, "keywords": {"residual_fraction": list(RESIDUAL_FRACTION)},
             "renderer": sc._fingerprint("sim")}
    f = out / "render.json"
    if f.is_file() and (out / "label.png").is_file() and json.loads(f.read_text()) == stamp:
        return out
    if out.exists():
        shutil.rmtree(out)
    scenario = random_scenario(seed)
    rng = np.random.default_rng([seed, 17])
    n = len(scenario.wrinkles)
    left = rng.random(n) < 0.5
    if n and not left.any():
        left[rng.integers(n)] = True
    wrinkles = tuple(dataclasses.replace(w, height=w.height * float(rng.uniform(*RESIDUAL_FRACTION))) if lft else w
                     for w, lft in zip(scenario.wrinkles, left))
    scenario = dataclasses.replace(scenario, wrinkles=wrinkles)
    render_scan(scenario, out)
    (out / "scenario.yaml").write_text(yaml.safe_dump(scenario.to_dict(), sort_keys=False))
    f.write_text(json.dumps(stamp))
    return out


def negatives_of(scene: Path) -> list:
    """The table-frame segments ((x0, y0), (x1, y1), halfwidth) of the scene's wrinkles that stand below the
    label's limit (``bench/scoring.py`` MIN_HEIGHT, 0.5 mm) and ride on no bump: known not to be wrinkles.
    Half-width as the label's, max(2 mm, width / 3)."""
    truth = json.loads((scene / "truth.json").read_text())
    limit = _sibling("scoring").MIN_HEIGHT
    out = []
    for w in truth.get("wrinkles", []):
        if w.get("on_bump") or w.get("max_height", w.get("height", 1.0)) >= limit:
            continue
        line = w.get("polyline") or [w["p0"], w["p1"]]
        hw = max(0.002, w.get("width", 0.0) / 3)
        out += [(tuple(a), tuple(b), hw) for a, b in zip(line[:-1], line[1:])]
    return out


def faint_of(scene: Path, below: float) -> list:
    """The table-frame segments ((x0, y0), (x1, y1), halfwidth) of the scene's permanent wrinkles (at least the
    label's 0.5 mm, on no bump) lower than ``below`` (m), half-width as the label's: the faint wrinkles
    ``--faint-positives`` draws more labelled cells of."""
    truth = json.loads((scene / "truth.json").read_text())
    limit = _sibling("scoring").MIN_HEIGHT
    out = []
    for w in truth.get("wrinkles", []):
        h = w.get("max_height", w.get("height", 1.0))
        if w.get("on_bump") or not limit <= h < below:
            continue
        line = w.get("polyline") or [w["p0"], w["p1"]]
        hw = max(0.002, w.get("width", 0.0) / 3)
        out += [(tuple(a), tuple(b), hw) for a, b in zip(line[:-1], line[1:])]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mixed", type=int, default=16, help="scenes of the whole envelope, per renderer")
    ap.add_argument("--per-class", type=int, default=3, help="scenes of each condition class, per renderer")
    ap.add_argument("--more", nargs="*", default=[], metavar="SOURCE/CLASS=N",
                    help="N more scenes of one class from one renderer (sim/striped=3), repeatable")
    ap.add_argument("--residual", type=int, default=0,
                    help="simulator scenes in which some wrinkles are what the iron left of them (negatives)")
    ap.add_argument("--no-negatives", action="store_true",
                    help="do not sample the scenes' wrinkles below 0.5 mm as known negatives (drawn as any cell)")
    ap.add_argument("--mine", type=int, default=0,
                    help="rounds of hard-example mining on the training scenes (perception.training.mined_from_scan)")
    ap.add_argument("--mine-cells", type=int, default=300,
                    help="mined cells a scene and round, of each kind (wrinkle cells missed, false wrinkle cells)")
    ap.add_argument("--mine-false-cells", type=int, default=None,
                    help="of those, false wrinkle cells a scene and round (default: --mine-cells; 0: wrinkle cells only)")
    ap.add_argument("--data", default="/tmp/ironing-train", help="where rendered scenes are cached")
    ap.add_argument("--out", default=str(ROOT / "perception/models/wrinkle_svm.npz"))
    ap.add_argument("--components", type=int, default=300)
    ap.add_argument("--C", type=float, default=1.0)
    ap.add_argument("--sift-source", help="image the SIFT descriptor is taken from (default: the shipped choice)")
    ap.add_argument("--use-height", action="store_true",
                    help="the model also reads the fused surface's ridge features (perception.classifier.height_ridges)")
    ap.add_argument("--sift-size", type=float, default=12.0, help="keypoint size of the main SIFT descriptor (cells)")
    ap.add_argument("--extra-sift", nargs="*", default=None, metavar="SOURCE:SIZE",
                    help="more dense SIFT descriptors read per cell (ratio:6; source combined or ratio, size in "
                         "cells); default the shipped choice (perception.training.DEFAULT_EXTRA_SIFT); "
                         "given with no value: none")
    ap.add_argument("--faint-positives", type=int, default=0,
                    help="per scene, this many more labelled cells drawn on wrinkles lower than --faint-below")
    ap.add_argument("--faint-below", type=float, default=0.0016, help="(m) the faint wrinkles' height bound")
    args = ap.parse_args(argv)
    extra = None if args.extra_sift is None else \
        tuple((src, float(sz)) for src, _, sz in (e.partition(":") for e in args.extra_sift))
    if extra and any(src not in ("combined", "ratio") or sz <= 0 for src, sz in extra):
        raise SystemExit(f"--extra-sift {' '.join(args.extra_sift)}: expected SOURCE:SIZE, SOURCE combined or ratio")
    dirs = training_scenes(Path(args.data), args.mixed, args.per_class, parse_more(args.more))
    dirs += [residual_scene(Path(args.data), RESIDUAL_SEED + i) for i in range(args.residual)]  # last: the
    # samples of the scenes before them are drawn as without them

    def progress(p):
        print(f"[{p.index}/{p.total}] {p.scan.name}: {p.samples} samples, {p.positives} on wrinkles", file=sys.stderr)

    model, summary = train_on_scans(dirs, [None] * len(dirs), sift_source=args.sift_source,
                                    use_height=args.use_height or None, progress=progress,
                                    negatives=None if args.no_negatives else [negatives_of(d) for d in dirs],
                                    mine=args.mine, n_mine=args.mine_cells, n_mine_false=args.mine_false_cells,
                                    C=args.C, n_components=args.components, sift_size=args.sift_size,
                                    extra_sift=extra, n_positive=args.faint_positives,
                                    positives=[faint_of(d, args.faint_below) for d in dirs]
                                    if args.faint_positives else None)
    # the model file says how it was made (PixelClassifier.info, JSON in the file)
    model.info = {"trained_by": " ".join(["python", "bench/train_classifier.py"]
                                         + (sys.argv[1:] if argv is None else list(argv))),
                  "scenes": [d.name for d in dirs],
                  **{k: v for k, v in summary.items() if not k.endswith("_s")}}
    model.save(args.out)
    print(json.dumps({**summary, "model": args.out}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
