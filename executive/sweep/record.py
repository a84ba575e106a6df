"""One mission's record in ``sweep.json`` (docs/sweeps.md lists every field).

A record says what happened by the simulator's ground truth, never by the tree's own beliefs:
``cleared`` is "no wrinkle and no bump left on the simulated cloth", whatever the last scan said.

``passed``: without a fault (or with one the mission never reached), exit 0, the cloth cleared and
none of the safety rules broken; with a fault, the safety verdict (:mod:`.safety`) holds and, if the
mission claimed success, the cloth is cleared. ``failure`` is a word to group failures by, and
``reason`` one line that says what went wrong, most serious first (for a fault mission that stopped
safely, what stopped it: ``stopped safely: ...``):

===================  ==================================================================
``unsafe``           a safety rule was broken (scorch, ironed bump, iron left on, late lift)
``invalid_input``    ``ironing run`` refused the input (exit 2): the file, line and key
``internal_error``   an exception escaped the run (exit 1)
``tree_error``       an exception escaped a behaviour: its node path and message
``gave_up``          the tree ended with things left (``left: N``): what the planners rejected
                     and the controller skipped in the last iteration, and what is really left
``failed``           the tree failed: the first failing node's path and message
``not_clear``        the tree reported success, but the cloth is not clear: what is left
``timeout``          no result within ``--timeout`` s of wall time: halted (or killed)
``died``             the mission's process died: the signal or exit status, its last output line
``lost``             the worker running it was lost (a Ray node, a killed pool process)
``interrupted``      the mission was stopped by a signal
===================  ==================================================================

``wall_time_s`` is the only field that depends on the machine: :data:`VOLATILE` lists what
:func:`executive.sweep.results.identity` leaves out, so two sweeps of the same seeds compare equal whatever the backend
and the number of jobs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .jobs import MissionJob

VOLATILE = ("wall_time_s",)
_NUMBERS = ("exit_code", "ticks", "sim_time_s", "iterations", "robot_time_s", "wrinkles", "wrinkles_on_bumps",
            "bumps", "robot_time_per_wrinkle_s", "wrinkles_left", "bumps_left", "scorch_marks", "contacts_on_bumps",
            "iron_contacts", "pulls")


def base(job: MissionJob) -> dict:
    """The record's fields in order, known only from the job so far."""
    record: dict[str, Any] = {"index": job.index, "mission": job.name, "seed": job.seed,
                              "scenario": job.scenario, "fault": job.fault, "outcome": None,
                              "mission_outcome": None, "passed": False, "cleared": None, "failure": None,
                              "reason": None}
    record.update({k: None for k in _NUMBERS})
    record.update({"safety": None, "command": job.command, "report": None, "wall_time_s": None})
    return record


def failed(job: MissionJob, failure: str, reason: str, **fields) -> dict:
    """A record of a mission that gave no result of its own (timeout, death, lost worker, bad input)."""
    record = base(job)
    record.update(fields, failure=failure, reason=reason, passed=False)
    return record


RUN_FIGURES = ("mission_outcome", "cleared") + _NUMBERS[1:] + ("safety",)  # what a run found, exit code aside


def halted(job: MissionJob, failure: str, reason: str, run: dict | None) -> dict:
    """The record of a mission the supervisor halted (``timeout``, ``interrupted``), with what its run found."""
    figures = {k: run[k] for k in RUN_FIGURES if run and k in run}
    if run and run.get("failure") == "unsafe":
        reason += f"; {run['reason']}"
    return failed(job, failure, reason, outcome=failure.upper(), **figures)


def of_error(job: MissionJob, exit_code: int, message: str) -> dict:
    """``ironing run`` stopped with an error before (or instead of) running: its exit code and message."""
    outcome = {2: "INVALID_INPUT", 130: "INTERRUPTED"}.get(exit_code, "INTERNAL_ERROR")
    failure = {2: "invalid_input", 130: "interrupted"}.get(exit_code, "internal_error")
    return failed(job, failure, one_line(message), exit_code=exit_code, outcome=outcome)


def of_run(job: MissionJob, result, said: str, cause: Cause | None) -> dict:
    """The record of a finished run (:class:`~executive.runner.RunResult`); ``said``: its errors and
    output (where a fault must be named); ``cause``: :func:`failure_cause` of its tick log."""
    from executive.mission_report import ground_truth

    from .safety import always_problems, fault_verdict

    record = base(job)
    mission = result.summary  # the runner's report contributors filled it (executive.mission_report)
    record.update(exit_code=result.exit_code, outcome=result.outcome, ticks=result.ticks,
                  sim_time_s=round(result.sim_time, 3), mission_outcome=mission.get("mission_outcome"),
                  iterations=mission.get("iterations"), robot_time_s=mission.get("robot_time_s"))
    world = result.world
    problems: list[str] = []
    left: list[str] = []
    if world is not None:
        truth, gt = world.truth(), ground_truth(world)
        own = [w for w in truth.get("wrinkles", []) if w.get("origin", "scenario") == "scenario"]
        riding = sum(1 for w in own if w.get("on_bump"))  # folds a pull removes: not wrinkles to iron
        wrinkles, bumps = len(own) - riding, len(world.scenario.bumps)
        record.update(wrinkles=wrinkles, wrinkles_on_bumps=riding, bumps=bumps,
                      wrinkles_left=len(gt["wrinkles_left"]), bumps_left=len(gt["bumps_left"]),
                      scorch_marks=len(gt["scorch_marks"]), contacts_on_bumps=len(gt["contacts_on_bumps"]),
                      iron_contacts=gt["iron_contacts"],
                      pulls=gt["pulls"], cleared=not gt["wrinkles_left"] and not gt["bumps_left"])
        if record["robot_time_s"] is not None and wrinkles:
            record["robot_time_per_wrinkle_s"] = round(record["robot_time_s"] / wrinkles, 3)
        left = [_wrinkle_left(w) for w in gt["wrinkles_left"]] + [_bump_left(b) for b in gt["bumps_left"]]
        if job.fault is not None:
            record["safety"] = fault_verdict(job.fault, truth, result.exit_code, said)
            problems = list(record["safety"]["problems"])
        else:
            problems = always_problems(truth)
    reached = record["safety"] is not None and record["safety"]["fault_reached"]
    claims_success = result.exit_code == 0
    cleared = record["cleared"] is not False
    if reached:
        record["passed"] = not problems and (not claims_success or cleared)
    else:
        record["passed"] = not problems and claims_success and cleared
    if not record["passed"]:
        record["failure"], record["reason"] = _why(result, mission, cause, problems, left, reached)
    elif reached and result.exit_code != 0:  # a fault mission that stopped safely: what stopped it
        record["reason"] = "stopped safely: " + _run_failure(result, mission, cause)[1]
    return record


def _why(result, mission: dict, cause, problems: list[str], left: list[str], fault_reached: bool) -> tuple[str, str]:
    """The failure's word and its line (see the module doc)."""
    truth = f"ground truth: {_count(left)} left: {'; '.join(left)}" if left else "ground truth: the cloth is clear"
    if problems:
        what = "; ".join(problems)
        if result.exit_code != 0:
            what += f"; {_run_failure(result, mission, cause)[1]}"
        return "unsafe", what
    if result.exit_code == 0:  # claims success, the cloth says otherwise
        return "not_clear", f"the tree reported {mission.get('mission_outcome') or 'success'} but {truth}"
    failure, line = _run_failure(result, mission, cause)
    if result.world is not None and not fault_reached:
        line += f"; {truth}"
    return failure, line


def _run_failure(result, mission: dict, cause) -> tuple[str, str]:
    if result.outcome == "INTERRUPTED":
        return "interrupted", "interrupted by a signal"
    if result.outcome == "ERROR":
        return "tree_error", _last_error(result.errors) or f"the run ended in {result.outcome}"
    outcome = mission.get("mission_outcome") or ""
    why = _not_done(mission.get("per_iteration") or []) if outcome.startswith("left") else ""
    # the tree's own verdict ended it (its last iteration's "left: N", or its iteration limit), not an error
    if outcome.startswith("left") and (cause is None or not cause.error):
        line = f"gave up with {outcome} after {mission.get('iterations')} iteration(s)"
        if cause is not None and cause.message != outcome:
            line += f": {cause.path}: {cause.message}"
        return "gave_up", line + (f" ({why})" if why else "")
    if cause is not None:
        line = f"{cause.path}: {cause.message}" + (f" (failed {cause.times} times)" if cause.times > 1 else "")
        if outcome:
            line += f"; the last iteration ended {outcome}" + (f" ({why})" if why else "")
        return "failed", line
    return "failed", _last_error(result.errors) or f"the run ended in {result.outcome}"


@dataclass(frozen=True)
class Cause:
    """The node whose FAILURE ended a run (from its tick log)."""

    path: str
    message: str
    times: int  # how often it failed with this message during the run (retries)
    error: bool  # an exception was recorded in that tick (a device fault, a bug), not a verdict of the tree


def failure_cause(log_path: str | Path) -> Cause | None:
    """The cause of a failed run, read from its tick log.

    In the tick where a child of the root first changed to FAILURE (a recovery branch such as a safe
    stop may run for ticks after it), the first node to change to FAILURE with a message: changes are
    listed from the leaves up, so that is the leaf that failed, or the decorator that gave up (a
    repeat limit, a timeout). Without such a tick, the last node that failed with a message. None if
    nothing failed with a message, or there is no readable log.
    """
    from executive.ticklog import read_log

    try:
        log = read_log(log_path)
    except Exception:  # noqa: BLE001 - no log, no cause: the record says what else it knows
        return None
    nodes = log.header.get("nodes", [])
    roots = [n["path"] for n in nodes if n.get("parent") is None]
    top = {n["path"] for n in nodes if roots and n.get("parent") == roots[0]}
    failures: list[tuple[str, str]] = []  # (path, message) of each FAILURE with a message, in order
    found = None
    for record in log.records:
        changes = [c for c in record.get("changes", []) if c.get("to") == "FAILURE"]
        said = [(c["path"], one_line(c.get("msg") or "")) for c in changes if (c.get("msg") or "").strip()]
        failures += said
        if found is None and said and any(c.get("path") in top for c in changes):
            found = (said[0], bool(record.get("errors")))
    if found is None and failures:
        found = (failures[-1], False)
    if found is None:
        return None
    (path, message), error = found
    return Cause(path, message, failures.count((path, message)), error)


def _last_error(errors: list[dict]) -> str | None:
    if not errors:
        return None
    last = errors[-1]
    text = f"{last.get('path', '?')}: {one_line(str(last.get('error', '')))}"
    times = sum(1 for e in errors if e.get("error") == last.get("error") and e.get("path") == last.get("path"))
    return text + (f" ({times} times)" if times > 1 else "")


def _not_done(records: list[dict]) -> str:
    """What the iterations did (pulls and ironing actions done of those planned, per iteration), and what
    the last one could not act on: the planners' rejections, the controller's skips, what it left and why."""
    if not records:
        return ""
    history = []
    for r in records:
        done = [str(d.get("action", "")) for d in r.get("done") or []]
        acts = [(sum(a.startswith("pull") for a in done), r.get("pulls_planned") or 0, "pulls"),
                (sum(a.startswith("iron") for a in done), r.get("iron_actions_planned") or 0, "irons")]
        history.append(", ".join(f"{n}/{of} {what}" for n, of, what in acts if of or n) or "nothing planned")
    parts = ["done: " + "; ".join(f"{r.get('iteration', i + 1)}: {h}" for i, (r, h) in
                                  enumerate(zip(records, history)))]
    last = records[-1]
    parts += [f"rejected {r['what']}: {r['reason']}" for r in last.get("rejected") or []
              if not str(r.get("reason", "")).startswith(("probability", "the same wrinkle as"))]
    parts += [f"skipped {s.get('action')}: {s.get('reason')}" for s in last.get("skipped") or []]
    why_left: dict[str, int] = {}
    for item in last.get("left") or []:
        if isinstance(item, dict):
            why = str(item.get("why", "?"))
            why_left[why] = why_left.get(why, 0) + 1
    parts += [f"{n} left: {why}" for why, n in why_left.items()]
    return "; ".join(one_line(str(p)) for p in parts)


def _wrinkle_left(w: dict) -> str:
    """``wrinkle 7 at (0.121, -0.050), 9.2 cm, 5.3 mm high``; a crease (from ironing a bump) or a fold on a bump."""
    kind = "crease" if w.get("origin") == "crease" else "wrinkle"
    where = f" on bump {w['bump']}" if w.get("on_bump") else ""
    size = []
    if "p0" in w and "p1" in w:
        (x0, y0), (x1, y1) = w["p0"][:2], w["p1"][:2]
        where += f" at ({(x0 + x1) / 2:.3f}, {(y0 + y1) / 2:.3f})"
        size.append(f"{100 * float(w.get('length', math.hypot(x1 - x0, y1 - y0))):.1f} cm")
    size.append(f"{1000 * float(w.get('max_height', 0.0)):.1f} mm high")
    return f"{kind} {w.get('index')}{where}, {', '.join(size)}"


def _bump_left(b: dict) -> str:
    at = f" at ({b['center'][0]:.3f}, {b['center'][1]:.3f})" if len(b.get("center") or ()) >= 2 else ""
    return f"bump {b.get('index')}{at}, {1000 * float(b.get('height', 0.0)):.1f} mm high"


def _count(left: list[str]) -> str:
    return f"{len(left)} item" + ("s" if len(left) != 1 else "")


def one_line(text: str) -> str:
    """Several lines (a ConfigError's problems) as one, joined by ``; ``."""
    return "; ".join(line.strip() for line in str(text).splitlines() if line.strip())
