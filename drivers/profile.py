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

Beyond each schema: every number in the file is finite (JSON Schema lets NaN
and infinity through every bound), the rig's numbers are in the ranges of
:data:`drivers.rig.RIG_SCHEMA` and agree with each other
(:func:`drivers.rig.rig_problems`), no two devices on one bus (the same
``interface`` and ``channel``) use the same ``node_id``, and a driver class
may refuse contradictions in its own params with a classmethod
``param_problems(params) -> [(key path, message)]``. Each problem is
reported at its line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import jsonschema

from . import registry
from .base import ROLES, DriverSet
from .clock import Clock, SimClock, WallClock
from .rig import RIG_SCHEMA, Rig, rig_problems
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


def _non_finite(value: Any, path: tuple, where: Locator) -> list[Problem]:
    """A problem for every NaN or infinite number in ``value`` (a YAML ``.nan``, ``.inf`` or ``1e999``)."""
    if isinstance(value, float) and not math.isfinite(value):
        return [where.problem(path, f"{value} is not a finite number")]
    if isinstance(value, dict):
        return [p for k, v in value.items() for p in _non_finite(v, path + (k,), where)]
    if isinstance(value, list):
        return [p for i, v in enumerate(value) for p in _non_finite(v, path + (i,), where)]
    return []


def _node_ids(value: Any, path: tuple) -> list[tuple[tuple, Any]]:
    """Every ``node_id`` in a device's params, with its key path."""
    out: list[tuple[tuple, Any]] = []
    if isinstance(value, dict):
        for k, v in value.items():
            out += [(path + (k,), v)] if k == "node_id" else _node_ids(v, path + (k,))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            out += _node_ids(v, path + (i,))
    return out


def _bus_problems(specs: dict[str, DeviceSpec], where: Locator) -> list[Problem]:
    """The same node id twice on one bus (devices naming the same ``interface`` and ``channel``)."""
    seen: dict[tuple, tuple] = {}
    out = []
    for role, spec in specs.items():
        if not isinstance(spec.params, dict):
            continue  # its schema problem is reported
        bus = (spec.params.get("interface"), str(spec.params.get("channel")))
        for path, node_id in _node_ids(spec.params, ("devices", role, "params")):
            first = seen.setdefault((bus, node_id), path)
            if first is not path:
                line = where.where(first)[0]
                out.append(where.problem(path, f"node id {node_id} is already used on this bus by "
                                               f"{format_path(first)} (line {line})"))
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
    non_finite = _non_finite(data, (), where)
    problems += non_finite
    said = {p.path for p in non_finite}  # "nan is not a finite number" says enough: no "nan is not <= 2" too
    rig_params = data.get("rig") or {}
    rig_schema = [p for p in _schema_problems(RIG_SCHEMA, rig_params, ("rig",), where) if p.path not in said]
    problems += rig_schema
    if not rig_schema and not problems:
        problems += [where.problem(("rig",) + at, message) for at, message in rig_problems(rig_params)]
    devices = data.get("devices")
    specs: dict[str, DeviceSpec] = {}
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
        param_schema = [p for p in _schema_problems(getattr(cls, "PARAMS", {"type": "object"}), params,
                                                    at + ("params",), where) if p.path not in said]
        problems += param_schema
        check = getattr(cls, "param_problems", None)
        if check is not None and not param_schema and not _non_finite(params, (), where):
            problems += [where.problem(at + ("params",) + tuple(p), message) for p, message in check(params)]
        specs[role] = DeviceSpec(role, entry["driver"], params, cls)
    problems += _bus_problems(specs, where)
    if problems:
        raise ConfigError(problems)
    return Profile(path=path, clock=clock, rig=Rig.from_params(rig_params), devices=specs)


def make_clock(profile: Profile) -> Clock:
    return SimClock() if profile.clock == "sim" else WallClock()


def build_drivers(profile: Profile, clock: Clock, world: Any = None) -> DriverSet:
    """Instantiate every device (UNCONFIGURED). Driver constructors must not touch hardware."""
    context = registry.DriverContext(clock=clock, world=world, base_dir=profile.path.parent)
    context.shared["rig"] = profile.rig
    built = {role: spec.cls.from_params(role, spec.params, context) for role, spec in profile.devices.items()}
    return DriverSet(clock=clock, world=world, extra={"rig": profile.rig, "context": context}, **built)
