"""``ironing train-classifier --scans DIR... --labels DIR... [--out MODEL]``: train the wrinkle classifier.

Each scan is paired, in order, with one label: a PNG mask over the light images (wrinkle pixels non-zero),
or a directory holding ``<scan name>.png`` or ``label.png``. A single ``--labels`` directory serves all scans.
The model is written to ``--out`` (default ``wrinkle_svm.npz``); use it with ``model: PATH`` in an analysis
config. Errors (a missing label, no wrinkle pixel, a bad scan) are one line naming the file; exit 2.
"""

from __future__ import annotations

import json
from pathlib import Path


def register(subparsers) -> None:
    p = subparsers.add_parser("train-classifier", help="train the per-pixel wrinkle classifier on labelled scans",
                              description=__doc__.splitlines()[0])
    p.add_argument("--scans", nargs="+", required=True, metavar="DIR", help="scan directories")
    p.add_argument("--labels", nargs="+", required=True, metavar="DIR",
                   help="label PNGs or directories, one per scan (or one directory for all)")
    p.add_argument("--out", default="wrinkle_svm.npz", metavar="MODEL", help="model file to write (.npz)")
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(func=run)


def run(args) -> int:
    import numpy as np

    from executive.cli import UsageError
    from perception.errors import PerceptionError
    from perception.scan import load_scan
    from perception.training import (find_label_file, label_from_image, load_label_png, prepare, samples_from_scan,
                                     train_from_samples)

    scans = [Path(s) for s in args.scans]
    labels = [Path(x) for x in args.labels]
    if len(labels) == 1 and len(scans) > 1:
        labels = labels * len(scans)
    if len(labels) != len(scans):
        raise UsageError(f"train-classifier: {len(scans)} scans but {len(labels)} labels (give one per scan, "
                         "or one directory)")
    rng = np.random.default_rng(args.seed)
    try:
        samples = []
        for scan_dir, lab in zip(scans, labels):
            scan = load_scan(scan_dir)
            mask = load_label_png(find_label_file(lab, scan_dir), scan.image_shape)
            hm, disc, cloth, fm = prepare(scan)
            samples.append(samples_from_scan(scan, label_from_image(mask, hm, scan), hm, disc, cloth, fm, rng))
        model = train_from_samples(samples, seed=args.seed)
        try:
            model.save(args.out)
        except OSError as e:
            raise UsageError(f"{args.out}: cannot write: {e.strerror}") from None
    except PerceptionError as e:
        raise UsageError(str(e)) from None
    print(json.dumps({"model": str(args.out), "scans": len(scans), "samples": int(sum(len(s.y) for s in samples)),
                      "positives": int(sum(int(s.y.sum()) for s in samples)),
                      "candidate_threshold": model.candidate_threshold}))
    return 0
