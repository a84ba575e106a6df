"""Hardware profiles: which driver plays each role, with which parameters.

::

    format: ironing-hardware/1
    clock: sim                 # sim: simulated time (needs a scenario); wall: real time
    rig: {...}                 # optional, see drivers.rig.RIG_SCHEMA
    devices:
      mount:  {driver: cia402_mount, params: {...}}
      lights: {driver: cia401_lights, params: {...}}
      camera: {driver: sim_camera}
      robot:  {driver: sim_baxter, params: {...}}

:func:`load_profile` validates the whole file and reports every problem as
``file:line:col: path: message``; :func:`build_drivers` instantiates the
drivers (unconfigured) into a :class:`~drivers.base.DriverSet`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import jsonschema

from . import registry
from .base import ROLES, DriverSet
from .clock import Clock, SimClock, WallClock
from .rig import RIG_SCHEMA, Rig
from .yamlsource import ConfigError, Locator, Problem, format_path, load

FORMAT = "ironing-hardware/1"
PROFILE_DIR = Path(__file__).resolve().parent.parent / "trees" / "hardware"


@dataclass
class DeviceSpec:
    role: str
    driver: str
    params: dict
    cls: type


@dataclass
class Profile:
    path: Path
    clock: str
    rig: Rig
    devices: dict[str, DeviceSpec] = field(default_factory=dict)


def resolve_profile_path(name_or_path: str | Path) -> Path:
    """A path, or the bare name of a profile under trees/hardware (``sim`` -> trees/hardware/sim.yaml)."""
    p = Path(name_or_path)
    if p.exists() or p.suffix in (".yaml", ".yml") or len(p.parts) > 1:
        return p
    return PROFILE_DIR / f"{p}.yaml"


def _schema_problems(schema: dict, value: Any, base: tuple, where: Locator) -> list[Problem]:
    out = []
    for err in sorted(jsonschema.Draft202012Validator(schema).iter_errors(value), key=lambda e: list(e.path)):
        path = base + tuple(err.path)
        msg = err.message
        if err.validator == "additionalProperties":
            # name the unknown key itself, at its own line
            extra = [k for k in err.instance if k not in err.schema.get("properties", {})]
            for k in extra:
                out.append(where.problem(path + (k,), "unknown key"))
            continue
        out.append(where.problem(path, msg))
    return out


def load_profile(path: str | Path) -> Profile:
    """Read and validate a profile; ConfigError listing every problem."""
    named = path
    path = resolve_profile_path(path)
    if path.parent == PROFILE_DIR and not path.exists() and str(named) == path.stem:  # a bare name
        known = ", ".join(sorted(p.stem for p in PROFILE_DIR.glob("*.yaml"))) or "none"
        raise ConfigError([Problem(str(path), 0, 0, "", f"no hardware profile named {named!r} "
                                                         f"(trees/hardware has: {known})")])
    data, where = load(path)
    problems: list[Problem] = []
    if not isinstance(data, dict):
        raise ConfigError([where.problem((), "a hardware profile is a mapping")])
    for key in data:
        if key not in ("format", "clock", "rig", "devices"):
            problems.append(where.problem((key,), "unknown key"))
    if data.get("format") != FORMAT:
        problems.append(where.problem(("format",), f"expected format: {FORMAT}, got {data.get('format')!r}"))
    clock = data.get("clock", "wall")
    if clock not in ("sim", "wall"):
        problems.append(where.problem(("clock",), f"clock is sim or wall, not {clock!r}"))
    rig_params = data.get("rig") or {}
    problems += _schema_problems(RIG_SCHEMA, rig_params, ("rig",), where)
    devices = data.get("devices")
    specs: dict[str, DeviceSpec] = {}
    claims: list = []  # (resource, key path, exclusive): e.g. a CAN node id on a bus
    if not isinstance(devices, dict):
        problems.append(where.problem(("devices",), "devices: a mapping of role -> {driver, params}"))
        devices = {}
    for role, entry in devices.items():
        at = ("devices", role)
        if role not in ROLES:
            problems.append(where.problem(at, f"unknown role {role!r}; roles are {', '.join(ROLES)}"))
            continue
        if not isinstance(entry, dict) or "driver" not in entry:
            problems.append(where.problem(at, "needs driver: NAME (and optional params)"))
            continue
        for key in entry:
            if key not in ("driver", "params"):
                problems.append(where.problem(at + (key,), "unknown key"))
        if not isinstance(entry["driver"], str) or not entry["driver"]:
            problems.append(where.problem(at + ("driver",), f"a driver type name, not {entry['driver']!r}"))
            continue
        try:
            cls = registry.driver_class(entry["driver"])
        except registry.UnknownDriver as e:
            problems.append(where.problem(at + ("driver",), str(e)))
            continue
        if getattr(cls, "role", None) != role:
            problems.append(where.problem(at + ("driver",),
                                          f"driver {entry['driver']!r} is a {getattr(cls, 'role', '?')} driver, not {role}"))
            continue
        params = entry.get("params") or {}
        found = _schema_problems(getattr(cls, "PARAMS", {"type": "object"}), params, at + ("params",), where)
        if not found and hasattr(cls, "check_params"):  # what a schema cannot say (finite numbers, ranges)
            found = [where.problem(at + ("params",) + tuple(path), msg) for path, msg in cls.check_params(params)]
        problems += found
        if not found and hasattr(cls, "claims"):
            claims += [(resource, at + ("params",) + tuple(path), exclusive)
                       for resource, path, exclusive in cls.claims(params)]
        specs[role] = DeviceSpec(role, entry["driver"], params, cls)
    problems += _claim_problems(claims, where)
    if problems:
        raise ConfigError(problems)
    return Profile(path=path, clock=clock, rig=Rig.from_params(rig_params), devices=specs)


def _claim_problems(claims: list, where: Locator) -> list[Problem]:
    """A resource (a CAN node id on one bus) claimed exclusively by one device and by anything else."""
    by_resource: dict = {}
    for resource, path, exclusive in claims:
        by_resource.setdefault(resource, []).append((path, exclusive))
    out = []
    for resource, users in by_resource.items():
        if len(users) > 1 and any(exclusive for _, exclusive in users):
            first = format_path(users[0][0])
            what = " ".join(str(r) for r in resource)
            out += [where.problem(path, f"{what} is also used at {first}") for path, _ in users[1:]]
    return out


def make_clock(profile: Profile) -> Clock:
    return SimClock() if profile.clock == "sim" else WallClock()


def build_drivers(profile: Profile, clock: Clock, world: Any = None) -> DriverSet:
    """Instantiate every device (UNCONFIGURED). Driver constructors must not touch hardware."""
    context = registry.DriverContext(clock=clock, world=world, base_dir=profile.path.parent)
    context.shared["rig"] = profile.rig
    built = {role: spec.cls.from_params(role, spec.params, context) for role, spec in profile.devices.items()}
    return DriverSet(clock=clock, world=world, extra={"rig": profile.rig, "context": context}, **built)
