"""``ironing analyze SCAN_DIR... [--out PATH] [--figure PNG | --figures] [--config FILE]``: scans to analyses.

One scan: writes the ``ironing-analysis/1`` JSON (stdout without ``--out``) and, on request, the Fig. 5-like
figure. Several scans: ``--out DIR`` gets ``NAME.json`` per scan (``NAME`` the scan directory's name) and,
with ``--figures``, ``NAME.png``, with a progress bar on a terminal (one line per scan elsewhere).
A scan that cannot be analysed (missing files, wrong image sizes, all-zero depth, saturated light image),
a bad config or a bad model file gives one line on stderr naming the file, and exit code 2; of several
scans, the others are still analysed and written.
"""

from __future__ import annotations

import json
import os
import sys


def register(subparsers) -> None:
    p = subparsers.add_parser("analyze", help="analyse a recorded scan: bumps and wrinkles (JSON)",
                              description=__doc__.splitlines()[0])
    p.add_argument("scan_dirs", nargs="+", metavar="SCAN_DIR", help="scan directory (ironing-scan/1)")
    p.add_argument("--out", metavar="PATH",
                   help="write the analysis JSON here instead of stdout (several scans: a directory)")
    p.add_argument("--figure", metavar="PNG", help="also write a figure like the paper's Fig. 5 (one scan)")
    p.add_argument("--figures", action="store_true", help="several scans: also write NAME.png in --out")
    p.add_argument("--config", metavar="FILE", help="YAML thresholds (see perception.config.AnalysisConfig)")
    p.set_defaults(func=run)


def run(args) -> int:
    from executive.cli import UsageError
    from perception import AnalysisConfig
    from perception.errors import PerceptionError

    from executive._cli_util import check_figure_path

    check_figure_path(args.figure)
    try:
        cfg = AnalysisConfig.from_file(args.config) if args.config else AnalysisConfig()
    except PerceptionError as e:
        raise UsageError(str(e)) from None
    if len(args.scan_dirs) == 1 and not args.figures:
        _analyse_one(args.scan_dirs[0], cfg, args.out, args.figure)
        return 0
    return _analyse_many(args.scan_dirs, cfg, args)


def _analyse_many(scan_dirs: list[str], cfg, args) -> int:
    from pathlib import Path

    from executive.cli import UsageError
    from executive.progress import ItemProgress

    if args.figure:
        raise UsageError("analyze: --figure names one figure; with several scans use --figures (NAME.png in --out)")
    if not args.out:
        raise UsageError("analyze: several scans need --out DIR (one NAME.json per scan)")
    names = [Path(d).resolve().name for d in scan_dirs]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise UsageError(f"analyze: two scans would write {args.out}/{twice[0]}.json")
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise UsageError(f"{out}: cannot write: {e.strerror}") from None
    failed = 0
    with ItemProgress(len(scan_dirs), "analyse") as progress:
        for scan_dir, name in zip(scan_dirs, names):
            try:
                analysis = _analyse_one(scan_dir, cfg, str(out / f"{name}.json"),
                                        str(out / f"{name}.png") if args.figures else None)
            except UsageError as e:  # said, and the other scans still analysed
                failed += 1
                progress.done(f"error: {e}")
                continue
            progress.done(f"{scan_dir}: {len(analysis.bumps)} bumps, {len(analysis.wrinkles)} wrinkles "
                          f"({analysis.timings['total']:.1f} s)")
    print(f"wrote {len(scan_dirs) - failed} analyses to {out}/" + (f"; {failed} scan(s) failed" if failed else ""))
    return 2 if failed else 0


def _analyse_one(scan_dir: str, cfg, out: str | None, figure: str | None):
    """Analyse one scan and write it (stdout without ``out``); UsageError naming the file on any failure."""
    from executive.cli import UsageError
    from perception import analyze, load_scan
    from perception.errors import PerceptionError

    try:
        analysis = analyze(load_scan(scan_dir), cfg)
        doc = json.dumps(analysis.to_json(), indent=1)
        if out:
            try:
                with open(out, "w", encoding="utf-8") as f:
                    f.write(doc + "\n")
            except OSError as e:
                raise UsageError(f"{out}: cannot write: {e.strerror}") from None
        else:
            sys.stdout.write(doc + "\n")
        if figure:
            from perception.figure import save_figure

            try:
                save_figure(analysis, figure)
            except OSError as e:
                raise UsageError(f"{figure}: cannot write: {e.strerror}") from None
    except PerceptionError as e:
        raise UsageError(str(e)) from None
    except (UsageError, KeyboardInterrupt, BrokenPipeError):
        raise
    except Exception as e:  # a scan no check foresaw must still give one line, not a traceback
        if os.environ.get("IRONING_DEBUG"):
            raise
        raise UsageError(f"{scan_dir}: cannot analyse: {type(e).__name__}: {e}".splitlines()[0]) from None
    return analysis
