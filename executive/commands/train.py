"""``ironing train-classifier --scans DIR... [--labels PATH...] --out MODEL``: train the wrinkle classifier.

Each scan is paired, in order, with one label: a PNG mask over the light images (wrinkle pixels non-zero),
or a directory holding ``<scan name>.png`` or ``label.png``. A single ``--labels`` directory serves all scans;
without ``--labels`` each scan directory's own ``label.png`` is used (``ironing sim render`` writes one).
Progress goes to stderr (a bar on a terminal, one line per scan elsewhere); the summary is JSON on stdout. The model is written to
``--out``; use it with ``model: PATH`` in an analysis config. Errors (a missing label, no wrinkle pixel, a bad
scan, an output that cannot be written) are one line naming the file; exit 2.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def register(subparsers) -> None:
    p = subparsers.add_parser("train-classifier", help="train the per-pixel wrinkle classifier on labelled scans",
                              description=__doc__.splitlines()[0])
    p.add_argument("--scans", nargs="+", required=True, metavar="DIR", help="scan directories")
    p.add_argument("--labels", nargs="+", metavar="PATH",
                   help="label PNGs or directories, one per scan, or one directory for all "
                        "(default: label.png in each scan directory)")
    p.add_argument("--out", required=True, metavar="MODEL", help="model file to write (.npz)")
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(func=run)


def _check_out(path: Path) -> None:
    from executive.cli import UsageError

    if path.is_dir():
        raise UsageError(f"{path}: --out names a directory, not a model file")
    if not path.parent.is_dir():
        raise UsageError(f"{path}: cannot write: no directory {path.parent}")


def run(args) -> int:
    from executive.cli import UsageError
    from perception.errors import PerceptionError
    from perception.training import ScanProgress, train_on_scans

    scans = [Path(s) for s in args.scans]
    labels = [Path(x) for x in args.labels] if args.labels else [None] * len(scans)
    if len(labels) == 1 and len(scans) > 1:
        labels = labels * len(scans)
    if len(labels) != len(scans):
        raise UsageError(f"train-classifier: {len(scans)} scans but {len(labels)} labels (give one per scan, "
                         "or one directory)")
    out = Path(args.out)
    _check_out(out)  # before the work, so a long training is not lost to a typo

    from executive.progress import ItemProgress

    with ItemProgress(len(scans), "train") as bar:
        def progress(p: ScanProgress) -> None:
            bar.done(f"{p.scan}: {p.samples} samples, {p.positives} on wrinkles ({p.seconds:.1f} s)")
            if p.index == p.total:
                bar.note("fitting the classifier ...")

        try:
            model, summary = train_on_scans(scans, labels, seed=args.seed, progress=progress)
            try:
                model.save(out)
            except OSError as e:
                raise UsageError(f"{out}: cannot write: {e.strerror}") from None
        except PerceptionError as e:
            raise UsageError(str(e)) from None
    print(json.dumps({"model": str(out), **summary}))
    return 0
