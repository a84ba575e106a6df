"""``ironing analyze SCAN_DIR [--out FILE] [--figure PNG] [--config FILE]``: a recorded scan to an analysis.

Writes the ``ironing-analysis/1`` JSON (stdout without ``--out``) and, on request, the Fig. 5-like figure.
A scan that cannot be analysed (missing files, wrong image sizes, all-zero depth, saturated light image),
a bad config or a bad model file gives one line on stderr naming the file, and exit code 2.
"""

from __future__ import annotations

import json
import os
import sys


def register(subparsers) -> None:
    p = subparsers.add_parser("analyze", help="analyse a recorded scan: bumps and wrinkles (JSON)",
                              description=__doc__.splitlines()[0])
    p.add_argument("scan_dir", metavar="SCAN_DIR", help="scan directory (ironing-scan/1)")
    p.add_argument("--out", metavar="FILE", help="write the analysis JSON here instead of stdout")
    p.add_argument("--figure", metavar="PNG", help="also write a figure like the paper's Fig. 5")
    p.add_argument("--config", metavar="FILE", help="YAML thresholds (see perception.config.AnalysisConfig)")
    p.set_defaults(func=run)


def run(args) -> int:
    from executive.cli import UsageError
    from perception import AnalysisConfig, analyze, load_scan
    from perception.errors import PerceptionError

    from executive._cli_util import check_figure_path

    check_figure_path(args.figure)

    try:
        cfg = AnalysisConfig.from_file(args.config) if args.config else AnalysisConfig()
        analysis = analyze(load_scan(args.scan_dir), cfg)
        doc = json.dumps(analysis.to_json(), indent=1)
        if args.out:
            try:
                with open(args.out, "w", encoding="utf-8") as f:
                    f.write(doc + "\n")
            except OSError as e:
                raise UsageError(f"{args.out}: cannot write: {e.strerror}") from None
        else:
            sys.stdout.write(doc + "\n")
        if args.figure:
            from perception.figure import save_figure

            try:
                save_figure(analysis, args.figure)
            except OSError as e:
                raise UsageError(f"{args.figure}: cannot write: {e.strerror}") from None
    except PerceptionError as e:
        raise UsageError(str(e)) from None
    except (UsageError, KeyboardInterrupt, BrokenPipeError):
        raise
    except Exception as e:  # a scan no check foresaw must still give one line, not a traceback
        if os.environ.get("IRONING_DEBUG"):
            raise
        raise UsageError(f"{args.scan_dir}: cannot analyse: {type(e).__name__}: {e}".splitlines()[0]) from None
    return 0
