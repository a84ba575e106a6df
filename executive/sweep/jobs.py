"""One mission of a sweep (:class:`MissionJob`) and the plan of a sweep's missions (:func:`plan_missions`).

A job carries what a worker needs and nothing it would have to find on the driver's disk: the
scenario's text (a worker on another machine writes it to a file of its own), and the tree and
hardware profile as paths relative to the project root when they lie inside it (a Ray worker's
copy of the project has them at the same place), else absolute (a shared file system).

Drawn scenarios are written to ``DIR/scenarios/seed-N.yaml`` (and a listed file that gets a random
fault to ``DIR/scenarios/NAME.yaml``), so each record's ``command`` is an ``ironing run`` that
reproduces the mission from where the sweep was started.
"""

from __future__ import annotations

import shlex
from dataclasses import dataclass
from pathlib import Path

import yaml

from ..errors import UsageError
from .faults import describe, draw_fault, with_fault

PROJECT_ROOT = Path(__file__).resolve().parents[2]  # the checkout this package was imported from


@dataclass(frozen=True)
class MissionJob:
    index: int  # the mission's place in the sweep (records are listed in this order)
    name: str  # "seed-12", or a listed file's stem
    seed: int | None  # the generator's seed, None for a listed file
    fault: dict | None  # the fault --faults random added, as a scenario faults: item
    scenario: str  # the scenario file as the user names it (the reproduce command's --scenario)
    scenario_text: str | None  # its content; None if it could not be read (the mission says why)
    tree: str  # as the user named it
    hardware: str | None  # a profile name or file as the user named it; None: the tree's own
    tree_at: str  # where a worker opens the tree: relative to the project root, or absolute
    scenario_at: str
    hardware_at: str | None
    reports: str  # none | failures | all: the mission writes its report unless none; kept for all, or if failed
    timeout_s: float | None  # wall seconds before the mission is halted (then killed)

    def argv(self, tree: str, scenario: str, hardware: str | None, report: str | None = None,
             log: str | None = None) -> list[str]:
        """The ``ironing`` arguments of this mission's run (a sweep mission is this ``ironing run``;
        ``--report`` and ``--log`` add outputs only)."""
        args = ["run", tree, "--scenario", scenario, "--fast"]
        if hardware is not None:
            args += ["--hardware", hardware]
        if report is not None:
            args += ["--report", report]
        if log is not None:
            args += ["--log", log]
        return args

    @property
    def command(self) -> str:
        """The command that reproduces the mission, from the directory the sweep was started in."""
        return "ironing " + shlex.join(self.argv(self.tree, self.scenario, self.hardware))


def portable(path: str | Path) -> str:
    """``path`` relative to the project root if it lies inside it, else absolute."""
    p = Path(path).resolve()
    try:
        return p.relative_to(PROJECT_ROOT).as_posix()
    except ValueError:
        return str(p)


def opened(path: str) -> Path:
    """Where a worker opens a job's path: a relative one inside this worker's project root."""
    p = Path(path)
    return p if p.is_absolute() else PROJECT_ROOT / p


def scenario_yaml(data: dict, header: str) -> str:
    """Scenario data as a file (as ``ironing sim random`` writes it), with a comment line on top."""
    return f"# {header}\n" + yaml.safe_dump(data, sort_keys=False, default_flow_style=None)


def plan_missions(tree: str, *, seeds: list[int], files: list[str], out: Path, hardware: str | None = None,
                  faults: str = "none", fault_seed: int = 0, reports: str = "failures",
                  timeout_s: float | None = None) -> list[MissionJob]:
    """The jobs of a sweep: one per seed (drawn and written to ``out/scenarios``), then one per file.

    ``faults="random"`` adds one fault to each mission, drawn from the mission's seed (a listed
    file's: ``fault_seed`` plus its place in the list). A listed file that cannot be read still
    becomes a job: its mission fails as ``ironing run`` would, and the record says why.
    """
    if not Path(tree).is_file():
        raise UsageError(f"{tree}: no such tree file")
    hardware_at = portable(hardware) if hardware is not None and Path(hardware).is_file() else hardware
    common = dict(tree=tree, hardware=hardware, tree_at=portable(tree), hardware_at=hardware_at,
                  reports=reports, timeout_s=timeout_s)
    scenarios = out / "scenarios"
    jobs: list[MissionJob] = []
    if seeds:
        from drivers.sim import random_scenario
    for seed in seeds:
        fault = draw_fault(seed) if faults == "random" else None
        data = random_scenario(seed).to_dict()
        header = f"drawn by ironing sweep: random_scenario({seed})"
        if fault is not None:
            data, header = with_fault(data, fault), header + f" with a {describe(fault)} fault"
        jobs.append(_written(len(jobs), f"seed-{seed}", seed, fault, scenarios, scenario_yaml(data, header), common))
    names: set[str] = {j.name for j in jobs}
    for i, file in enumerate(files):
        name = _unique(Path(file).stem, names)
        try:
            text = Path(file).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError):
            text = None  # the mission reports it, as ironing run would
        fault = draw_fault(fault_seed + i) if faults == "random" else None
        data = _mapping(text) if fault is not None else None
        if data is None:  # no fault asked for, or a file a fault cannot be added to (its mission says why)
            jobs.append(MissionJob(len(jobs), name, None, None, file, text, scenario_at=portable(file), **common))
            continue
        text = scenario_yaml(with_fault(data, fault), f"{file} with a {describe(fault)} fault (ironing sweep)")
        jobs.append(_written(len(jobs), name, None, fault, scenarios, text, common))
    return jobs


def _written(index: int, name: str, seed: int | None, fault: dict | None, directory: Path, text: str,
             common: dict) -> MissionJob:
    path = directory / f"{name}.yaml"
    try:
        directory.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    except OSError as e:
        raise UsageError(f"{path}: cannot write the scenario: {e.strerror or e}") from None
    return MissionJob(index, name, seed, fault, str(path), text, scenario_at=portable(path), **common)


def _mapping(text: str | None) -> dict | None:
    try:
        data = yaml.safe_load(text) if text is not None else None
    except yaml.YAMLError:
        return None
    return data if isinstance(data, dict) else None


def _unique(stem: str, names: set[str]) -> str:
    name, n = stem, 1
    while name in names:
        n += 1
        name = f"{stem}-{n}"
    names.add(name)
    return name
