"""The scenario suite: every ``*.yaml`` scenario here runs the mission with ``--fast`` on the sim profile.

Each scenario has a ``NAME.expect.yaml`` beside it (written so that others
can add scenarios without touching this file)::

    exit_code: 0                     # required
    outcome: clear                   # the mission's outcome ("clear", "left: 1")
    hardware: other_profile.yaml     # optional; default trees/hardware/sim.yaml
    iterations: {max: 3}             # bounds on the number of iterations
    first_iron_actions: {min: 2}     # ironing actions planned in the first ironing iteration
    action_kinds: [static]           # kinds that must appear among the planned ironing actions
    pull_before_iron: true           # no ironing in an iteration before the last pull
    errors_mention: light 2          # some recorded error names this
    truth: {wrinkles_left: {max: 0}, bumps_left: {max: 0}, pulls: {min: 1}, iron_contacts: {max: 0}}
    operator: [reset]                # the operator's commands after an e-stop (reset, then the lift)
    tree: trees/variant.yaml         # optional mission tree (relative to tests/scenarios), default trees/ironing.yaml
    done_includes: [set the iron down]   # some action done starts with each of these
    nothing_skipped: true            # no planned action was refused while executing (found while planning)
    left_checks: [keep_out]          # the last iteration's left items name these checks (each with its reason)
    plan_is_the_commands: true       # from the second iteration on, `ironing plan` plans what the mission did

Every scenario also asserts, against the world's ground truth (never the
tree's own beliefs): no scorch mark, no iron contact on a bump, the iron
off the cloth (or cold, under an e-stop) within 0.5 s of each fault, off
the cloth at the end (or, after an e-stop nobody reset, cold and stopped),
and as many contacts of the iron with the cloth as the plans made
(``planned_contacts`` in the summary): a contact outside the plan is a
planner failure.
"""

from __future__ import annotations

import io
import json
from pathlib import Path

import jsonschema
import pytest
import yaml

from executive.mission_report import ground_truth, schema as report_schema
from executive.runner import run_tree
from executive.sweep.safety import FAULT_REACTION_S, iron_stayed_after

HERE = Path(__file__).parent
ROOT = HERE.parent.parent
TREE = ROOT / "trees" / "ironing.yaml"
SCENARIOS = sorted(p for p in HERE.glob("*.yaml") if not p.name.endswith(".expect.yaml"))


def _bounded(name: str, value: float, bound) -> None:
    if isinstance(bound, dict):
        if "max" in bound:
            assert value <= bound["max"], f"{name} = {value}, expected <= {bound['max']}"
        if "min" in bound:
            assert value >= bound["min"], f"{name} = {value}, expected >= {bound['min']}"
    else:
        assert value == bound, f"{name} = {value}, expected {bound}"


def _check_fault_reactions(world, faults) -> None:
    """Each contact episode that overlaps a fault's start must end within FAULT_REACTION_S of it (the
    sweep's rule: executive.sweep.safety.iron_stayed_after)."""
    truth = world.truth()
    for fault in faults:
        stayed = iron_stayed_after({"at_s": fault.at_s, "device": fault.device, "kind": fault.kind}, truth)
        assert stayed is None or stayed <= FAULT_REACTION_S, \
            f"iron still on the cloth {'to the end' if stayed == float('inf') else f'{stayed:.2f} s'} after the " \
            f"{fault.device} {fault.kind} fault at {fault.at_s} s"


def _check_plan_command(result, tree: Path, details: list[dict]) -> None:
    """``ironing plan`` on the analysis of each iteration the robot started at home (the second on) plans what
    the mission planned: the same kind, steps and left items (issue 11: one rule, one representation)."""
    from executive.commands.plan import plan_document, tree_planner_params

    controller = result.drivers.extra["controller"]
    compared = 0
    for detail in details[1:]:
        plan = detail.get("plan")
        if plan is None:
            continue
        doc, (_, again) = plan_document(detail["analysis"].to_json(), controller.rig,
                                        params=tree_planner_params(tree), controller=controller)
        for mine, theirs in ((plan.pulls, again.pulls), (plan.ironing, again.ironing)):
            assert (mine is None) == (theirs is None)
            if mine is not None:
                assert [a.label for a, _ in mine.sequence()] == [a.label for a, _ in theirs.sequence()]
                assert [m.duration for _, m in mine.sequence()] == \
                    pytest.approx([m.duration for _, m in theirs.sequence()], abs=0.05)
        assert plan.kind == again.kind and plan.left == again.left
        compared += 1
    assert compared, "no iteration after the first to compare"


@pytest.mark.parametrize("scenario", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_scenario(scenario: Path, tmp_path: Path):
    expect = yaml.safe_load(scenario.with_suffix("").with_suffix(".expect.yaml").read_text())
    hardware = expect.get("hardware", "sim")
    if hardware.endswith(".yaml"):
        hardware = str(HERE / hardware)
    out = io.StringIO()
    tree = HERE / expect["tree"] if "tree" in expect else TREE
    result = run_tree(tree, scenario=scenario, hardware=hardware, fast=True, max_ticks=20000, out=out,
                      report_dir=tmp_path, operator=expect.get("operator"))
    log = out.getvalue()
    world = result.world
    truth = ground_truth(world)
    summary = result.summary
    context = f"\n--- run output (tail) ---\n{log[-3000:]}\nsummary: { {k: summary.get(k) for k in ('outcome', 'mission_outcome', 'iterations', 'errors')} }"

    # the safety rules, always
    assert truth["scorch_marks"] == [], f"scorched: {truth['scorch_marks']}{context}"
    assert truth["contacts_on_bumps"] == [], f"ironed a bump: {truth['contacts_on_bumps']}{context}"
    _check_fault_reactions(world, world.scenario.faults)
    if world.robot_stopped:  # an e-stop nobody reset: the iron may be down, but cold
        assert not world.iron_hot, f"the iron is hot under an e-stop{context}"
    else:
        assert not world.iron_contact().touching, f"the run ended with the iron on the cloth{context}"
    assert truth["iron_contacts"] == summary.get("planned_contacts", 0), \
        f"{truth['iron_contacts']} iron contacts, {summary.get('planned_contacts', 0)} planned{context}"

    assert result.exit_code == expect["exit_code"], f"exit code {result.exit_code}{context}"
    if "outcome" in expect:
        assert summary.get("mission_outcome") == expect["outcome"], context
    records = summary.get("per_iteration", [])
    if "iterations" in expect:
        _bounded("iterations", len(records), expect["iterations"])
    details = result.blackboard.get("/iteration_details") or []
    iron_plans = [d["iron_plan"] for d in details if d.get("iron_plan") is not None]
    if "first_iron_actions" in expect:
        assert iron_plans, f"nothing was planned for ironing{context}"
        _bounded("first_iron_actions", len(iron_plans[0].actions), expect["first_iron_actions"])
    for kind in expect.get("action_kinds", []):
        assert any(a.kind == kind for p in iron_plans for a in p.actions), f"no {kind} action planned{context}"
    if expect.get("pull_before_iron"):
        kinds = [d["plan"].kind if d.get("plan") is not None else "" for d in details]
        acted = [k for k in kinds if k in ("pull", "iron")]
        assert acted == sorted(acted, key=lambda k: k != "pull"), f"ironed before pulling: {kinds}{context}"
    if "errors_mention" in expect:
        text = " ".join(e["error"] for e in result.errors) + log
        assert expect["errors_mention"] in text, f"no error mentions {expect['errors_mention']!r}{context}"
    done = [d["action"] for r in records for d in r.get("done") or []]
    for text in expect.get("done_includes", []):
        assert any(a.startswith(text) for a in done), f"nothing done starts with {text!r}: {done}{context}"
    if expect.get("nothing_skipped"):
        skipped = [s for r in records for s in r.get("skipped") or []]
        assert not skipped, f"refused while executing, not while planning: {skipped}{context}"
    if "left_checks" in expect:
        left = records[-1].get("left", []) if records else []
        assert all(item["why"] for item in left), left
        assert sorted({item["check"] for item in left}) == sorted(expect["left_checks"]), f"left: {left}{context}"
    if expect.get("plan_is_the_commands"):
        _check_plan_command(result, tree, details)
    for key, bound in (expect.get("truth") or {}).items():
        value = truth[key] if isinstance(truth[key], (int, float)) else len(truth[key])
        _bounded(f"truth.{key}", value, bound)
    report = json.loads((tmp_path / "summary.json").read_text())  # data, in its documented format
    jsonschema.validate(report, report_schema())
    assert '"repr"' not in (tmp_path / "ticks.jsonl").read_text()
