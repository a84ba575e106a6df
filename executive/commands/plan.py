"""``ironing plan ANALYSIS.json [--order optimal|greedy] [--figure PNG]``: the pulls and ironing an analysis asks for.

Prints one JSON document: the pulls (bumps above the pulling threshold) and
the ironing actions (wrinkles at or above the ironing threshold) in order,
every rejected item with its reason (slides do not overrun onto the analysis'
bumps), and the travel figures (the chosen
order's lifted travel, the paper's greedy order's, the exact optimum where it
is computable and the ratios). The mission pulls first and re-scans before
ironing; both plans are shown here so that one analysis can be inspected.

Reachability is checked with the PlaCo Baxter model on the hardware
profile's rig (``--hardware``, default ``sim``; about 2 s to prepare), and
each planned action is turned into its joint trajectories from the home
posture (``motions``: robot time per action, what the controller changed or
refused and why; pulls and ironing each from home, as the mission re-scans
between them). ``--no-reach`` checks the work area only, without motions. A missing or malformed analysis,
a bad profile or option gives one line on stderr naming the file, and exit
code 2.
"""

from __future__ import annotations

import json
import math
import os
import sys


def register(subparsers) -> None:
    p = subparsers.add_parser("plan", help="plan the pulls and the ironing of an analysis (JSON)",
                              description=__doc__.splitlines()[0])
    p.add_argument("analysis", metavar="ANALYSIS.json", help="an ironing-analysis/1 file (ironing analyze --out)")
    p.add_argument("--order", choices=("optimal", "greedy"), default="optimal",
                   help="ironing order: the optimiser (default) or the paper's greedy rule")
    p.add_argument("--figure", metavar="PNG", help="also write a figure of the plan (order, direction, pulls)")
    p.add_argument("--hardware", metavar="PROFILE", default="sim", help="hardware profile for the rig (default sim)")
    p.add_argument("--no-reach", action="store_true", help="check the work area only, not the arm's reach")
    p.add_argument("--press-time", type=float, metavar="S", help="static press time (default 1.0 s)")
    p.add_argument("--press-depth", type=float, metavar="M", help="press depth into the foam (default 0.010 m)")
    p.add_argument("--slide-speed", type=float, metavar="M/S", help="slide speed (default 0.10 m/s)")
    p.set_defaults(func=run)


def _read_analysis(path: str) -> dict:
    from executive.cli import UsageError

    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise UsageError(f"{path}: cannot read: {e.strerror or e}") from None
    except UnicodeDecodeError:
        raise UsageError(f"{path}: not a text file (expected ironing-analysis/1 JSON)") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise UsageError(f"{path}:{e.lineno}:{e.colno}: not valid JSON: {e.msg}") from None
    if not isinstance(data, dict):
        raise UsageError(f"{path}: expected a JSON object (ironing-analysis/1), got {type(data).__name__}")
    return data


def _finite(value) -> object:
    """JSON-safe: non-finite floats (none expected) as null."""
    return None if isinstance(value, float) and not math.isfinite(value) else value


def plan_document(analysis: dict, rig, *, order: str = "optimal", reach=None, overrides: dict | None = None,
                  source: str = "") -> tuple[dict, tuple]:
    """The plan of ``analysis`` as a JSON-ready mapping, and (wrinkles, bumps, iron plan, pull plan, area).

    Raises ``skills.planning.AnalysisError`` (naming the key) for a bad analysis and ValueError
    (naming the field) for a bad planner setting.
    """
    from skills.planning import BumpTarget, PlannerConfig, Rect, WrinkleTarget, plan_ironing, plan_pulls

    config = PlannerConfig.for_analysis(analysis, rig, **(overrides or {}))
    wrinkles = WrinkleTarget.from_analysis(analysis)
    bumps = BumpTarget.from_analysis(analysis)
    area = Rect(rig.work_area_min, rig.work_area_max)
    pulls = plan_pulls(bumps, area, config, rig, reach=reach)
    iron = plan_ironing(wrinkles, config, rig, order=order, reach=reach, avoid=bumps)
    doc = {
        "format": "ironing-plan/1",
        "analysis": source,
        "reach_checked": reach is not None,
        "config": {"iron_threshold": config.iron_threshold, "pull_min_height": config.pull_min_height,
                   "press_depth": config.press_depth, "press_time": config.press_time,
                   "slide_speed": config.slide_speed, "slide_overrun": config.overrun, "max_pull": config.max_pull},
        "pulls": pulls.as_dict(),
        "ironing": iron.as_dict(),
        "travel": {"order": iron.order, "travel_m": iron.travel, "greedy_travel_m": iron.greedy_travel,
                   "optimal_travel_m": iron.optimal_travel, "exact": iron.exact,
                   "ratio_to_optimal": _finite(iron.ratio_to_optimal), "greedy_ratio": _finite(iron.greedy_ratio)},
        "counts": {"pulls": len(pulls.actions), "pulls_rejected": len(pulls.rejected),
                   "iron_actions": len(iron.actions), "iron_rejected": len(iron.rejected)},
    }
    return doc, (wrinkles, bumps, iron, pulls, area)


def motions_document(controller, pull_plan, iron_plan) -> dict:
    """Robot time of each planned action from the home posture (pulls, then ironing, each from home)."""
    rows, totals = [], {"pulls": 0.0, "ironing": 0.0}
    for kind, plan in (("pulls", pull_plan), ("ironing", iron_plan)):
        q = controller.home_configuration()
        for action in plan.actions:
            motion = controller.trajectory_for(action, q)
            row = {"action": action.label, "ok": motion.ok}
            if motion.ok:
                row["robot_time_s"] = round(motion.duration, 3)
                row["segments"] = {s.label: round(s.duration, 3) for s in motion.segments}
                if motion.note:
                    row["note"] = motion.note
                totals[kind] += motion.duration
                q = motion.final_positions
            else:
                row["reason"] = motion.reason
            rows.append(row)
    return {"actions": rows, "robot_time_s": {k: round(v, 3) for k, v in totals.items()},
            "refused": sum(not r["ok"] for r in rows)}


def run(args) -> int:
    from drivers.profile import load_profile
    from executive._cli_util import check_figure_path
    from executive.cli import UsageError
    from skills.planning import AnalysisError

    check_figure_path(args.figure)
    analysis = _read_analysis(args.analysis)
    overrides = {k: v for k, v in (("press_time", args.press_time), ("press_depth", args.press_depth),
                                   ("slide_speed", args.slide_speed)) if v is not None}
    rig = load_profile(args.hardware).rig  # ConfigError names the profile file and line
    reach = controller = None
    if not args.no_reach:
        from skills.control import BaxterController

        controller = BaxterController(rig)
        controller.prepare()
        reach = controller.reach
    try:
        doc, (wrinkles, bumps, iron, pulls, area) = plan_document(analysis, rig, order=args.order, reach=reach,
                                                                  overrides=overrides, source=args.analysis)
        if controller is not None:
            doc["motions"] = motions_document(controller, pulls, iron)
    except AnalysisError as e:
        raise UsageError(f"{args.analysis}: {e}") from None
    except ValueError as e:  # a planner setting out of its safe bounds
        raise UsageError(f"{e}") from None
    except Exception as e:  # an analysis no check foresaw must still give one line
        if os.environ.get("IRONING_DEBUG"):
            raise
        raise UsageError(f"{args.analysis}: cannot plan: {type(e).__name__}: {e}".splitlines()[0]) from None
    sys.stdout.write(json.dumps(doc, indent=1) + "\n")
    if args.figure:
        from skills.planning.figure import save_plan_figure

        try:
            save_plan_figure(args.figure, wrinkles, bumps, iron, pulls, area)
        except OSError as e:
            raise UsageError(f"{args.figure}: cannot write: {e.strerror or e}") from None
    return 0
