"""Train the shipped wrinkle classifier (``perception/models/wrinkle_svm.npz``) on varied rendered scans.

The training is the user's: every scene is a scan directory with its ``label.png`` (``ironing sim render``
writes it for the simulator, ``bench/alt_render.py`` for the independent renderer), and the model is fitted
by :func:`perception.training.train_on_scans`, the function behind ``ironing train-classifier``. The shipped
model was made by this command (its ``info["trained_by"]``; run again on the same machine, it gave the same
arrays bit for bit)::

    python bench/train_classifier.py --mixed 4 --per-class 2 --sift-source both
        --more sim/striped=3 sim/askew=3 sim/subtle=3 --data /tmp/perc13-train    (one line)

Scenes (``bench/scenes.py``, training seeds only): ``--mixed`` scenes of the whole envelope and
``--per-class`` scenes of every condition class, from each renderer, and ``--more SOURCE/CLASS=N`` more
scenes of the classes named (the next training seeds).

    python bench/train_classifier.py [--mixed 16] [--per-class 3] [--more SOURCE/CLASS=N ...]
                                     [--out perception/models/wrinkle_svm.npz]
"""

from __future__ import annotations

import argparse
import json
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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mixed", type=int, default=16, help="scenes of the whole envelope, per renderer")
    ap.add_argument("--per-class", type=int, default=3, help="scenes of each condition class, per renderer")
    ap.add_argument("--more", nargs="*", default=[], metavar="SOURCE/CLASS=N",
                    help="N more scenes of one class from one renderer (sim/striped=3), repeatable")
    ap.add_argument("--data", default="/tmp/ironing-train", help="where rendered scenes are cached")
    ap.add_argument("--out", default=str(ROOT / "perception/models/wrinkle_svm.npz"))
    ap.add_argument("--components", type=int, default=300)
    ap.add_argument("--C", type=float, default=1.0)
    ap.add_argument("--sift-source", help="image the SIFT descriptor is taken from (default: the shipped choice)")
    ap.add_argument("--use-height", action="store_true",
                    help="the model also reads the fused surface's ridge features (perception.classifier.height_ridges)")
    args = ap.parse_args(argv)
    dirs = training_scenes(Path(args.data), args.mixed, args.per_class, parse_more(args.more))

    def progress(p):
        print(f"[{p.index}/{p.total}] {p.scan.name}: {p.samples} samples, {p.positives} on wrinkles", file=sys.stderr)

    model, summary = train_on_scans(dirs, [None] * len(dirs), sift_source=args.sift_source,
                                    use_height=args.use_height or None, progress=progress,
                                    C=args.C, n_components=args.components)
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
