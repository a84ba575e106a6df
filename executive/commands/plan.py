"""``ironing plan ANALYSIS.json [--tree TREE] [--figure PNG]``: what the mission would do with an analysis.

Prints one JSON document (``ironing-plan/1``): the iteration's plan as the mission makes it
(``skills.planning.plan_iteration``, the same function ``PlanActions`` calls, with the settings of
the tree's ``PlanActions`` node -- ``--tree``, default ``trees/ironing.yaml`` -- and the analysis'
own thresholds): ``iteration.kind`` (pull, iron or none) and ``iteration.left`` (what it will not
act on, each with why and which check refused it), the pulls or the ironing actions in order with
every rejected item and its reason, the travel figures of the ironing (the chosen order's lifted
travel, the paper's greedy order's, the exact optimum where it is computable and the ratios), and
``motions``: every step the robot would take from its home posture (the pulls and the iron set on
its rest and taken back around pulls by the iron arm; the ironing and the iron's park), its robot
time per segment, what the controller changed (``note``).

Reachability and motions use the PlaCo Baxter model on the hardware profile's rig (``--hardware``,
default ``sim``; about 3 s to prepare). ``--no-reach`` checks the work area only, without motions.
``--press-time`` and the other settings override the tree's. A missing or malformed analysis, tree
or profile, a setting out of its bounds or an unwritable figure is one line on stderr naming the
file, and exit code 2.
"""

from __future__ import annotations

import json
import math
import os
import sys
from pathlib import Path

DEFAULT_TREE = Path(__file__).resolve().parents[2] / "trees" / "ironing.yaml"


def register(subparsers) -> None:
    p = subparsers.add_parser("plan", help="what the mission would do with an analysis: its plan (JSON)",
                              description=__doc__.splitlines()[0])
    p.add_argument("analysis", metavar="ANALYSIS.json", help="an ironing-analysis/1 file (ironing analyze --out)")
    p.add_argument("--tree", metavar="TREE", default=str(DEFAULT_TREE),
                   help="the mission tree whose PlanActions settings are used (default trees/ironing.yaml)")
    p.add_argument("--order", choices=("optimal", "greedy"), help="ironing order (default: the tree's)")
    p.add_argument("--figure", metavar="PNG", help="also write a figure of the plan (order, direction, pulls)")
    p.add_argument("--hardware", metavar="PROFILE", default="sim", help="hardware profile for the rig (default sim)")
    p.add_argument("--no-reach", action="store_true", help="check the work area only, not the arm's reach")
    p.add_argument("--press-time", type=float, metavar="S", help="static press time (default: the tree's)")
    p.add_argument("--press-depth", type=float, metavar="M", help="press depth into the foam (default: the tree's)")
    p.add_argument("--slide-speed", type=float, metavar="M/S", help="slide speed (default: the tree's)")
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


def tree_planner_params(path) -> dict:
    """The params of the first ``PlanActions`` node of a tree file (its includes too); {} without one.
    ConfigError for a tree that does not load."""
    from executive.loader import load_document

    document = load_document(path, require_main=False)

    def find(spec):
        if spec.kind == "action" and spec.type == "PlanActions":
            return spec
        return next((found for found in map(find, spec.children) if found is not None), None)

    for tree in document.trees.values():
        found = find(tree.root)
        if found is not None:
            return {k: v for k, v in found.ports.items() if isinstance(v, (int, float, str, bool))}
    return {}


def _finite(value) -> object:
    """JSON-safe: non-finite floats (none expected) as null."""
    return None if isinstance(value, float) and not math.isfinite(value) else value


def plan_document(analysis: dict, rig, *, params: dict | None = None, controller=None, overrides: dict | None = None,
                  source: str = "") -> tuple[dict, tuple]:
    """What the mission would do with ``analysis`` as a JSON-ready mapping, and (targets, iteration plan).

    ``params``: a ``PlanActions`` node's (:func:`tree_planner_params`); ``controller``: a prepared
    ``BaxterController`` (None: no reach, no motions; the robot starts at its home posture).
    Raises ``skills.planning.AnalysisError`` (naming the key) for a bad analysis and ValueError
    (naming the setting) for a bad planner setting.
    """
    from skills.act import planner_settings
    from skills.planning import Targets, plan_iteration

    targets = Targets.of(analysis)
    config, options = planner_settings(params or {}, rig, targets.thresholds, **(overrides or {}))
    plan = plan_iteration(targets, config, rig, order=options["order"],
                          reach=controller.reach if controller is not None else None, motions=controller,
                          park=options["park"])
    iron = plan.ironing if plan.kind == "iron" else None
    pulls = plan.pulls if plan.kind == "pull" else None
    doc = {
        "format": "ironing-plan/1",
        "analysis": source,
        "reach_checked": controller is not None,
        "config": {**config.thresholds.to_json(), "order": options["order"], "press_depth": config.press_depth,
                   "press_time": config.press_time, "slide_speed": config.slide_speed,
                   "slide_overrun": config.overrun, "max_pull": config.max_pull,
                   "iron_arm_pulls": config.iron_arm_pulls, "iron_tries": config.iron_tries, "park": options["park"]},
        "iteration": plan.as_dict(),
        "pulls": pulls.as_dict() if pulls is not None else None,
        "ironing": iron.as_dict() if iron is not None else None,
        "counts": {"pulls": len(pulls.actions) if pulls else 0,
                   "iron_actions": len(iron.actions) if iron else 0, "left": len(plan.left)},
    }
    if iron is not None:
        doc["travel"] = {"order": iron.order, "travel_m": iron.travel, "greedy_travel_m": iron.greedy_travel,
                         "optimal_travel_m": iron.optimal_travel, "exact": iron.exact,
                         "ratio_to_optimal": _finite(iron.ratio_to_optimal),
                         "greedy_ratio": _finite(iron.greedy_ratio)}
    if controller is not None:
        doc["motions"] = motions_document(pulls or iron)
    return doc, (targets, plan)


def motions_document(plan) -> dict:
    """Every step of ``plan`` (a pull or ironing plan with its motions): robot time, per segment, notes."""
    rows, total = [], 0.0
    for action, motion in (plan.steps if plan is not None else ()):
        row = {"action": action.label, "robot_time_s": round(motion.duration, 3),
               "segments": {s.label: round(s.duration, 3) for s in motion.segments}}
        if motion.note:
            row["note"] = motion.note
        total += motion.duration
        rows.append(row)
    return {"steps": rows, "robot_time_s": round(total, 3)}


def run(args) -> int:
    from drivers.profile import load_profile
    from drivers.yamlsource import ConfigError
    from executive._cli_util import check_figure_path
    from executive.cli import UsageError
    from skills.planning import AnalysisError

    check_figure_path(args.figure)
    analysis = _read_analysis(args.analysis)
    overrides = {k: v for k, v in (("press_time", args.press_time), ("press_depth", args.press_depth),
                                   ("slide_speed", args.slide_speed), ("order", args.order)) if v is not None}
    try:
        params = tree_planner_params(args.tree)
    except ConfigError as e:
        raise UsageError(str(e.problems[0]) if getattr(e, "problems", None) else str(e)) from None
    rig = load_profile(args.hardware).rig  # ConfigError names the profile file and line
    controller = None
    if not args.no_reach:
        from skills.control import BaxterController

        controller = BaxterController(rig)
        controller.prepare()
    try:
        doc, (targets, plan) = plan_document(analysis, rig, params=params, controller=controller,
                                             overrides=overrides, source=args.analysis)
    except AnalysisError as e:
        raise UsageError(f"{args.analysis}: {e}") from None
    except ValueError as e:  # a planner setting out of its safe bounds
        raise UsageError(f"{e}") from None
    except Exception as e:  # an analysis no check foresaw must still give one line
        if os.environ.get("IRONING_DEBUG"):
            raise
        raise UsageError(f"{args.analysis}: cannot plan: {type(e).__name__}: {e}".splitlines()[0]) from None
    doc["tree"] = str(args.tree)
    sys.stdout.write(json.dumps(doc, indent=1) + "\n")
    if args.figure:
        from skills.planning import Rect
        from skills.planning.figure import save_plan_figure

        try:
            save_plan_figure(args.figure, list(targets.wrinkles), list(targets.bumps),
                             plan.ironing if plan.kind == "iron" else None, plan.pulls,
                             Rect(rig.work_area_min, rig.work_area_max))
        except OSError as e:
            raise UsageError(f"{args.figure}: cannot write: {e.strerror or e}") from None
    return 0
