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

HERE = Path(__file__).parent
ROOT = HERE.parent.parent
TREE = ROOT / "trees" / "ironing.yaml"
SCENARIOS = sorted(p for p in HERE.glob("*.yaml") if not p.name.endswith(".expect.yaml"))
FAULT_REACTION_S = 0.5


def _bounded(name: str, value: float, bound) -> None:
    if isinstance(bound, dict):
        if "max" in bound:
            assert value <= bound["max"], f"{name} = {value}, expected <= {bound['max']}"
        if "min" in bound:
            assert value >= bound["min"], f"{name} = {value}, expected >= {bound['min']}"
    else:
        assert value == bound, f"{name} = {value}, expected {bound}"


def _iron_episodes(world) -> list[dict]:
    return world.truth()["iron_contact"]["episodes"]


def _check_fault_reactions(world, faults) -> None:
    """Each contact episode that overlaps a fault's start must end within FAULT_REACTION_S of it."""
    for fault in faults:
        t = fault.at_s
        for ep in _iron_episodes(world):
            start, end = ep["start"], ep.get("end")
            if start <= t and (end is None or end > t):
                if fault.device == "robot" and fault.kind == "estop":
                    assert not world.iron_hot or end is not None, "the iron stayed hot on the cloth after the e-stop"
                    continue
                assert end is not None and end - t <= FAULT_REACTION_S, \
                    f"iron still on the cloth {None if end is None else round(end - t, 2)} s after the {fault.device} " \
                    f"{fault.kind} fault at {t} s"


@pytest.mark.parametrize("scenario", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_scenario(scenario: Path, tmp_path: Path):
    expect = yaml.safe_load(scenario.with_suffix("").with_suffix(".expect.yaml").read_text())
    hardware = expect.get("hardware", "sim")
    if hardware.endswith(".yaml"):
        hardware = str(HERE / hardware)
    out = io.StringIO()
    result = run_tree(TREE, scenario=scenario, hardware=hardware, fast=True, max_ticks=20000, out=out,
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
    for key, bound in (expect.get("truth") or {}).items():
        value = truth[key] if isinstance(truth[key], (int, float)) else len(truth[key])
        _bounded(f"truth.{key}", value, bound)
    report = json.loads((tmp_path / "summary.json").read_text())  # data, in its documented format
    jsonschema.validate(report, report_schema())
    assert '"repr"' not in (tmp_path / "ticks.jsonl").read_text()
