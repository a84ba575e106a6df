"""Mission bookkeeping: one record per iteration (what was found, planned, done, left) and the outcome.

``BeginIteration`` clears the previous iteration's plans and results;
``EndIteration`` writes the iteration's record into ``iterations`` (root
scope, so the run's report can read it) and decides whether the loop is
``finished``: the cloth is clear, or nothing more can be done (everything
left was refused by the planners or the controller, each with its reason).
``MissionOutcome`` turns the last record into the mission's status.
"""

from __future__ import annotations

import math
import re

from py_trees.common import Status

from .base import Skill
from .planning import Left, Targets
from .ports import Port

_RESET = ("plan", "pull_plan", "iron_plan", "pulled", "pull_skipped", "ironed", "iron_skipped")


def _split_left(left: list[dict]) -> tuple[list[dict], list[dict]]:
    """An iteration's ``left`` items (the planner's {what, why, check}) as (bumps, wrinkles); other items
    ("cloth beyond the scan") are in ``left`` only."""
    def of(kind: str) -> list[dict]:
        return [x for x in left if str(x.get("what", "")).startswith(kind)]
    return of("bump"), of("wrinkle")


class BeginIteration(Skill):
    """Count the iteration and clear the last one's plans and results. Always SUCCESS."""

    PORTS = (
        Port("iteration", "in", int, 0, "iterations so far"),
        Port("next", "out", int, doc="this iteration's number (1-based)"),
    ) + tuple(Port(k, "out", object, doc="cleared") for k in _RESET)

    def update(self) -> Status:
        n = int(self.read("iteration") or 0) + 1
        self.write("next", n)
        for key in _RESET:
            self.write(key, None)
        self.feedback_message = f"iteration {n}"
        return Status.SUCCESS


def _target_of(label: str) -> str:
    """The target an action label names ("iron wrinkle 3.1" -> "wrinkle 3", "pull bump 0" -> "bump 0")."""
    m = re.match(r"^(?:iron (wrinkle)|pull (bump)) (\d+)", label)
    return f"{m.group(1) or m.group(2)} {m.group(3)}" if m else label


def _deferred(targets: Targets, plan) -> list[Left]:
    """The wrinkles an iteration that pulls leaves for the next one (bumps first, then a new scan)."""
    return [Left(f"wrinkle {k}", "not ironed yet: the bumps are pulled first and the cloth scanned again",
                 "pull_first") for k in targets.wrinkles_to_iron()] if plan is not None and plan.kind == "pull" else []


def _unseen(targets: Targets) -> list[Left]:
    """The cloth the scan did not see, when the analysis' outline says it runs on past the work area's border or
    into cells no light image saw (:func:`perception.outline.cloth_beyond`): what lies there was not analysed,
    so the cloth is never "clear" (issue 12, item 7)."""
    cloth = targets.cloth
    if cloth is None or not cloth.beyond:
        return []
    n = len(cloth.polygon)
    length = sum(math.dist(cloth.polygon[i], cloth.polygon[(i + 1) % n]) for i in cloth.beyond_edges)
    return [Left("cloth beyond the scan", f"the cloth runs on past the work area, or where the camera did not "
                 f"see it or the lamps did not light it, along {length:.2f} m of its outline: what lies beyond "
                 "was not scanned", "work_area")]


class EndIteration(Skill):
    """Record the iteration and decide whether the loop is finished. Always SUCCESS.

    ``finished`` is True when the analysis is clear, or when this iteration did nothing although
    something is left (every pull and ironing action was refused): another scan would see the same.
    ``outcome`` is ``"clear"`` or ``"left: N"``: N items still to pull or iron, each in the record's
    ``left`` with why and which check refused it (:class:`skills.planning.Left`). The thresholds are
    the analysis' own (:mod:`perception.thresholds`), read from the typed analysis. A cloth running past
    the work area or the camera's view is never clear: the part beyond is left (check ``work_area``).
    """

    PORTS = (
        Port("iteration", "in", int, 0, "this iteration's number"),
        Port("analysis", "in", object, doc="the analysis of this iteration's scan"),
        Port("plan", "in", object, None, "the iteration's plan (skills.planning.IterationPlan)"),
        Port("pulled", "in", list, None, "pulls done"),
        Port("pull_skipped", "in", list, None, "pulls the controller could not do"),
        Port("ironed", "in", list, None, "ironing actions done"),
        Port("iron_skipped", "in", list, None, "ironing actions the controller could not do"),
        Port("contacts", "in", int, 0, "planned contacts of the iron made so far"),
        Port("iterations", "in", list, [], "records so far"),
        Port("details", "in", list, [], "analysis and plans of the iterations so far (for the report's figures)"),
        Port("records", "out", list, doc="records with this iteration's appended"),
        Port("details_out", "out", list, doc="details with this iteration's appended"),
        Port("finished", "out", bool, doc="True: stop iterating"),
        Port("outcome", "out", str, doc="clear | left: N"),
    )

    def update(self) -> Status:
        analysis = self.read("analysis")
        targets = Targets.of(analysis)
        plan = self.read("plan")
        to_pull, to_iron = targets.bumps_to_pull(), targets.wrinkles_to_iron()
        pull_plan = plan.pulls if plan is not None and plan.kind == "pull" else None
        iron_plan = plan.ironing if plan is not None and plan.kind == "iron" else None
        done = list(self.read("pulled") or []) + list(self.read("ironed") or [])
        skipped = list(self.read("pull_skipped") or []) + list(self.read("iron_skipped") or [])
        unseen = _unseen(targets)
        clear = not to_pull and not to_iron and not unseen
        left = [] if clear else (list(plan.left) if plan is not None else []) + [
            Left(_target_of(s["action"]), s["reason"], "motion") for s in skipped] + _deferred(targets, plan) + unseen
        rejected = [] if plan is None else [
            {"what": r.what, "reason": r.reason, "check": r.check}
            for p in (plan.pulls, plan.ironing) if p is not None for r in p.rejected]
        record = {
            "iteration": int(self.read("iteration") or 0),
            "kind": plan.kind if plan is not None else "none",
            "bumps_found": len(targets.bumps), "bumps_to_pull": len(to_pull),
            "wrinkles_found": len(targets.wrinkles), "wrinkles_to_iron": len(to_iron),
            "pulls_planned": len(pull_plan.actions) if pull_plan is not None else 0,
            "iron_actions_planned": len(iron_plan.actions) if iron_plan is not None else 0,
            "done": done, "skipped": skipped, "rejected": rejected,
            "left": [item.as_dict() for item in left],
            # what this iteration left, with why (not what its scan found to do)
            **dict(zip(("bumps_left", "wrinkles_left"), _split_left([item.as_dict() for item in left]))),
            "robot_time_s": round(sum(d.get("robot_time", 0.0) for d in done), 3),
            "travel_m": float(iron_plan.travel) if iron_plan is not None else 0.0,
            "planned_contacts": int(self.read("contacts") or 0),
            "clear": clear,
        }
        records = list(self.read("iterations") or []) + [record]
        finished = clear or (not done and bool(left))
        # acted on but not seen since: until the next scan, everything this analysis asked for may be left
        outcome = "clear" if clear else \
            f"left: {len(left) if finished else max(len(left), len(to_pull) + len(to_iron) + len(unseen))}"
        self.write("records", records)
        self.write("details_out", list(self.read("details") or []) + [  # the plans behind the record, for figures
            {"iteration": record["iteration"], "analysis": analysis, "plan": plan, "done": done,
             "pull_plan": plan.pulls if plan is not None else None,
             "iron_plan": plan.ironing if plan is not None and plan.kind != "pull" else None}])
        self.write("finished", finished)
        self.write("outcome", outcome)
        self.feedback_message = f"iteration {record['iteration']}: {outcome}" + \
            (" (nothing more can be done)" if finished and not clear else "")
        return Status.SUCCESS


class MissionOutcome(Skill):
    """SUCCESS if the last iteration left the cloth clear, else FAILURE with what is left."""

    PORTS = (Port("outcome", "in", str, "not started", "clear | left: N"),)

    def update(self) -> Status:
        outcome = self.read("outcome")
        self.feedback_message = outcome
        return Status.SUCCESS if outcome == "clear" else Status.FAILURE
