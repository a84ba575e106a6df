"""Mission bookkeeping: one record per iteration (what was found, planned, done, left) and the outcome.

``BeginIteration`` clears the previous iteration's plans and results;
``EndIteration`` writes the iteration's record into ``iterations`` (root
scope, so the run's report can read it) and decides whether the loop is
``finished``: the cloth is clear, or nothing more can be done (everything
left was dropped by the planners or found unreachable by the controller).
``MissionOutcome`` turns the last record into the mission's status.
"""

from __future__ import annotations

from py_trees.common import Status

from .base import Skill
from .ports import Port
from .resources import analysis_dict

_RESET = ("pull_plan", "iron_plan", "pulled", "pull_skipped", "ironed", "iron_skipped")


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


def _targets_left(iron_plan, skipped: list) -> int:
    """Wrinkles the plan could not act on: rejected targets (duplicate detections of one wrinkle counted once,
    those below the threshold not at all) and actions the controller skipped."""
    rejected = {r.what for r in iron_plan.rejected
                if not r.reason.startswith(("the same wrinkle as", "probability"))}
    return len(rejected) + len(skipped)


def _wrinkle_left(w: dict) -> dict:
    return {"p0": w["p0"], "p1": w["p1"], "probability": w["probability"]}


class EndIteration(Skill):
    """Record the iteration and decide whether the loop is finished. Always SUCCESS.

    ``finished`` is True when the analysis is clear, or when this iteration
    did nothing although something is left (every pull and ironing action
    was dropped or unreachable): another scan would see the same.
    ``outcome`` is ``"clear"`` or ``"left: N"`` (N = bumps to pull plus
    wrinkles to iron that remain), with the reasons in ``iterations``.
    """

    PORTS = (
        Port("iteration", "in", int, 0, "this iteration's number"),
        Port("analysis", "in", object, doc="the analysis of this iteration's scan"),
        Port("pull_plan", "in", object, None, "the pull plan, if pulls were planned"),
        Port("iron_plan", "in", object, None, "the ironing plan, if ironing was planned"),
        Port("pulled", "in", list, None, "pulls done"),
        Port("pull_skipped", "in", list, None, "pulls the controller could not do"),
        Port("ironed", "in", list, None, "ironing actions done"),
        Port("iron_skipped", "in", list, None, "ironing actions the controller could not do"),
        Port("iterations", "in", list, [], "records so far"),
        Port("details", "in", list, [], "analysis and plans of the iterations so far (for the report's figures)"),
        Port("records", "out", list, doc="records with this iteration's appended"),
        Port("details_out", "out", list, doc="details with this iteration's appended"),
        Port("finished", "out", bool, doc="True: stop iterating"),
        Port("outcome", "out", str, doc="clear | left: N"),
    )

    def update(self) -> Status:
        analysis = self.read("analysis")
        data = analysis_dict(analysis)
        threshold = data["threshold"]
        to_iron = [w for w in data["wrinkles"] if w["probability"] >= threshold]
        pull_height = data.get("pull_height", 0.005)
        to_pull = [b for b in data["bumps"] if b["height"] > pull_height]
        pull_plan, iron_plan = self.read("pull_plan"), self.read("iron_plan")
        done = list(self.read("pulled") or []) + list(self.read("ironed") or [])
        skipped = list(self.read("pull_skipped") or []) + list(self.read("iron_skipped") or [])
        rejected = [{"what": r.what, "reason": r.reason}
                    for plan in (pull_plan, iron_plan) if plan is not None for r in plan.rejected]
        clear = bool(data["clear"])
        left = len(to_pull) + (_targets_left(iron_plan, skipped) if iron_plan is not None else len(to_iron))
        record = {
            "iteration": int(self.read("iteration") or 0),
            "bumps_found": len(data["bumps"]), "bumps_to_pull": len(to_pull),
            "wrinkles_found": len(data["wrinkles"]), "wrinkles_to_iron": len(to_iron),
            "pulls_planned": len(pull_plan.actions) if pull_plan is not None else 0,
            "iron_actions_planned": len(iron_plan.actions) if iron_plan is not None else 0,
            "done": done, "skipped": skipped, "rejected": rejected,
            "robot_time_s": round(sum(d.get("robot_time", 0.0) for d in done), 3),
            "travel_m": float(iron_plan.travel) if iron_plan is not None else 0.0,
            "wrinkles_left": [_wrinkle_left(w) for w in to_iron],
            "clear": clear,
        }
        records = list(self.read("iterations") or []) + [record]
        finished = clear or (not done and left > 0)
        outcome = "clear" if clear else f"left: {left}"
        self.write("records", records)
        self.write("details_out", list(self.read("details") or []) + [
            {"iteration": record["iteration"], "analysis": analysis, "pull_plan": pull_plan, "iron_plan": iron_plan}])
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
