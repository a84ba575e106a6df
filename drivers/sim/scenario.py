"""Scenario files (``format: ironing-scenario/1``, see ../shared/spec/scenario.md).

:func:`load_scenario` reads and validates a scenario and returns a
:class:`Scenario`; every problem (unknown key, wrong type, value out of
range, a wrinkle outside the cloth, a fault of an unknown kind) is reported
at once as ``file:line:col: key: message`` in a
:class:`~drivers.yamlsource.ConfigError`.

Beyond the keys the spec shows, a scenario may carry these optional keys
(all documented in docs/simulation.md):

- ``cloth.thickness`` (m, default 0.001) and ``cloth.table_albedo``;
- ``sensors.depth_noise_scale``, ``sensors.smoothing_px``, ``sensors.holes``;
- ``lights:`` two light positions, their power and the ambient level;
- ``mount:`` the TRUE mount mechanics (pivot, pivot_to_camera, camera_rpy,
  depth_to_color), so a calibration error can be simulated;
- ``physics:`` the rule constants of :class:`PhysicsParams`.

:func:`random_scenario` draws a varied valid scenario from a seed.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import jsonschema
import numpy as np

from ..yamlsource import ConfigError, Locator, Problem, loads, load

FORMAT = "ironing-scenario/1"
TEXTURES = ("none", "weave", "stripes", "print")
FAULT_KINDS = {
    "mount": ("timeout", "fault"),
    "lights": ("dead",),
    "camera": ("drop_frames",),
    "robot": ("estop",),
}

_NUM = {"type": "number"}
_XY = {"type": "array", "items": _NUM, "minItems": 2, "maxItems": 2}
_XYZ = {"type": "array", "items": _NUM, "minItems": 3, "maxItems": 3}
_POS = {"type": "number", "exclusiveMinimum": 0}
_NONNEG = {"type": "number", "minimum": 0}


def _obj(props: dict, required: tuple = (), nullable: bool = False) -> dict:
    """A closed mapping; ``nullable``: an optional section may be left empty (``sensors:`` with nothing)."""
    return {"type": ["object", "null"] if nullable else "object", "additionalProperties": False,
            "properties": props, "required": list(required)}


SCHEMA = _obj({
    "format": {"const": FORMAT},
    "seed": {"type": "integer", "minimum": 0},
    "cloth": _obj({
        "size": {**_XY, "items": {"type": "number", "exclusiveMinimum": 0.02, "maximum": 1.2}},
        "thickness": {"type": "number", "minimum": 0, "maximum": 0.01},
        "albedo": _obj({
            "base": {"type": "number", "exclusiveMinimum": 0, "maximum": 1},
            "texture": {"enum": list(TEXTURES)},
            "contrast": {"type": "number", "minimum": 0, "maximum": 0.5},
        }, nullable=True),
        "table_albedo": {"type": "number", "exclusiveMinimum": 0, "maximum": 1},
    }, required=("size",)),
    "bumps": {"type": ["array", "null"], "items": _obj({
        "center": _XY,
        "sigma": {**_XY, "items": {"type": "number", "exclusiveMinimum": 0.003, "maximum": 0.5}},
        "angle_deg": _NUM,
        "height": {"type": "number", "exclusiveMinimum": 0, "maximum": 0.1},
    }, required=("center", "sigma", "height"))},
    "wrinkles": {"type": ["array", "null"], "items": _obj({
        "p0": _XY,
        "p1": _XY,
        "height": {"type": "number", "exclusiveMinimum": 0, "maximum": 0.03},
        "width": {"type": "number", "exclusiveMinimum": 0.0005, "maximum": 0.05},
    }, required=("p0", "p1", "height", "width"))},
    "sensors": _obj({
        "depth_noise": {"enum": ["kinect", "none"]},
        "depth_noise_scale": {"type": "number", "minimum": 0, "maximum": 10},
        "smoothing_px": {"type": "number", "minimum": 0, "maximum": 10},
        "holes": {"type": "number", "minimum": 0, "maximum": 0.5},
        "image_noise": {"type": "number", "minimum": 0, "maximum": 0.5},
    }, nullable=True),
    "lights": _obj({
        "positions": {"type": "array", "items": _XYZ, "minItems": 2, "maxItems": 2},
        "power": {"type": "number", "exclusiveMinimum": 0},
        "ambient": {"type": "number", "minimum": 0, "maximum": 1},
    }, nullable=True),
    "mount": _obj({
        "pivot": _XYZ,
        "pivot_to_camera": _NONNEG,
        "camera_rpy": _XYZ,
        "depth_to_color": _XYZ,
    }, nullable=True),
    "physics": _obj({
        "press_threshold": _POS, "press_tau_s": _POS, "slide_pass_factor":
            {"type": "number", "minimum": 0, "maximum": 1},
        "scorch_time_s": _POS, "dwell_radius": _POS,
        "crease_ratio": {"type": "number", "minimum": 0, "maximum": 1},
        "grasp_height": _POS, "grasp_margin": _POS, "on_bump_mahalanobis": _POS,
    }, nullable=True),
    "faults": {"type": ["array", "null"], "items": _obj({
        "device": {"enum": list(FAULT_KINDS)},
        "kind": {"type": "string"},
        "at_s": _NONNEG,
        "for_s": _POS,
        "light": {"enum": [1, 2]},
        "count": {"type": "integer", "minimum": 1},
    }, required=("device", "kind", "at_s"))},
}, required=("format", "cloth"))


# ------------------------------------------------------------------ data
@dataclass(frozen=True)
class Bump:
    """A smooth Gaussian height bump; ``sigma`` = (along its first axis, along the second), ``angle`` of the first axis."""

    center: tuple[float, float]
    sigma: tuple[float, float]
    angle: float
    height: float


@dataclass(frozen=True)
class Wrinkle:
    """A permanent wrinkle: a sharp ridge from ``p0`` to ``p1``; ``width`` is the full base width."""

    p0: tuple[float, float]
    p1: tuple[float, float]
    height: float
    width: float

    @property
    def length(self) -> float:
        return float(np.hypot(self.p1[0] - self.p0[0], self.p1[1] - self.p0[1]))


@dataclass(frozen=True)
class FaultSpec:
    device: str
    kind: str
    at_s: float
    for_s: float | None = None
    light: int | None = None
    count: int | None = None


@dataclass(frozen=True)
class Sensors:
    depth_noise: str = "kinect"
    depth_noise_scale: float = 1.0  # multiplies the axial sigma of the Kinect model
    smoothing_px: float = 1.5  # Gaussian sigma of the structured-light smoothing (pixels)
    holes: float = 0.004  # fraction of pixels lost to random dropouts (besides projector shadows)
    image_noise: float = 0.01


@dataclass(frozen=True)
class LightSetup:
    # Two point lights at low elevation on adjacent sides of the table: -x side and +y (far) side.
    positions: tuple[tuple[float, float, float], tuple[float, float, float]] = ((-0.75, 0.0, 0.15), (0.0, 0.70, 0.15))
    power: float = 0.25  # radiant intensity: irradiance = power * cos / r^2
    ambient: float = 0.02


@dataclass(frozen=True)
class PhysicsParams:
    """Constants of the cloth rules (docs/simulation.md explains each)."""

    press_threshold: float = 0.003  # m the sole must be pressed below the cloth top to iron
    press_tau_s: float = 0.6  # static press: amplitude *= exp(-t / tau) (a 1 s press leaves 19%)
    slide_pass_factor: float = 0.08  # slide: amplitude *= factor per pass of the sole over a point
    scorch_time_s: float = 8.0  # a hot iron resting this long in one spot scorches
    dwell_radius: float = 0.02  # "one spot": the sole centre stays within this radius
    crease_ratio: float = 0.3  # ironing a bump leaves a crease this fraction of the height removed (capped 5 mm)
    grasp_height: float = 0.03  # gripper tip below this (m above the table) can grasp the cloth
    grasp_margin: float = 0.04  # ... within this distance of the cloth edge
    on_bump_mahalanobis: float = 2.5  # a wrinkle this close (in bump sigmas) to a bump rides on it


@dataclass(frozen=True)
class Scenario:
    cloth_size: tuple[float, float] = (0.60, 0.50)
    seed: int = 0
    thickness: float = 0.001
    albedo_base: float = 0.7
    texture: str = "none"
    contrast: float = 0.08
    table_albedo: float = 0.45
    bumps: tuple[Bump, ...] = ()
    wrinkles: tuple[Wrinkle, ...] = ()
    sensors: Sensors = field(default_factory=Sensors)
    lights: LightSetup = field(default_factory=LightSetup)
    mount: dict = field(default_factory=dict)  # true MountModel params (drivers.mount_model.MountModel.from_params)
    physics: PhysicsParams = field(default_factory=PhysicsParams)
    faults: tuple[FaultSpec, ...] = ()
    source: str = "<scenario>"

    def to_dict(self) -> dict:
        """The scenario as YAML-able data in the file format (what :func:`parse_scenario` reads back)."""
        d: dict[str, Any] = {
            "format": FORMAT, "seed": int(self.seed),
            "cloth": {"size": list(self.cloth_size), "thickness": self.thickness,
                      "albedo": {"base": self.albedo_base, "texture": self.texture, "contrast": self.contrast},
                      "table_albedo": self.table_albedo},
            "bumps": [{"center": list(b.center), "sigma": list(b.sigma), "angle_deg": float(np.degrees(b.angle)),
                       "height": b.height} for b in self.bumps],
            "wrinkles": [{"p0": list(w.p0), "p1": list(w.p1), "height": w.height, "width": w.width}
                         for w in self.wrinkles],
            "sensors": asdict(self.sensors),
            "lights": {"positions": [list(p) for p in self.lights.positions], "power": self.lights.power,
                       "ambient": self.lights.ambient},
            "physics": asdict(self.physics),
        }
        if self.mount:
            d["mount"] = {k: list(v) if isinstance(v, tuple) else v for k, v in self.mount.items()}
        if self.faults:
            d["faults"] = [{k: v for k, v in asdict(f).items() if v is not None} for f in self.faults]
        return d


# ------------------------------------------------------------ validation
def _schema_problems(data: Any, where: Locator) -> list[Problem]:
    out = []
    for err in sorted(jsonschema.Draft202012Validator(SCHEMA).iter_errors(data), key=lambda e: list(e.path)):
        path = tuple(err.path)
        if err.validator == "additionalProperties":
            for k in err.instance:
                if k not in err.schema.get("properties", {}):
                    out.append(where.problem(path + (k,), "unknown key"))
            continue
        out.append(where.problem(path, err.message))
    return out


def _segment_point_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    t = np.clip(np.dot(p - a, ab) / max(np.dot(ab, ab), 1e-12), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * ab)))


def _non_finite(value: Any, path: tuple, where: Locator) -> list[Problem]:
    """JSON Schema lets NaN and infinity pass every bound: name each one."""
    if isinstance(value, float) and not np.isfinite(value):
        return [where.problem(path, f"{value} is not a finite number")]
    if isinstance(value, dict):
        return [p for k, v in value.items() for p in _non_finite(v, path + (k,), where)]
    if isinstance(value, list):
        return [p for i, v in enumerate(value) for p in _non_finite(v, path + (i,), where)]
    return []


def _semantic_problems(data: dict, where: Locator) -> list[Problem]:
    """Checks the schema cannot express: finite numbers, everything inside the cloth, fault fields per kind."""
    out: list[Problem] = _non_finite(data, (), where)
    try:
        size = data["cloth"]["size"]
        hx, hy = float(size[0]) / 2, float(size[1]) / 2
    except (KeyError, TypeError, IndexError, ValueError):
        hx = hy = float("inf")  # the schema problems already name the size
    for section, check in (("bumps", _check_bump), ("wrinkles", _check_wrinkle), ("faults", _check_fault)):
        items = data.get(section)
        for i, item in enumerate(items if isinstance(items, list) else []):
            try:
                out += check(item, i, hx, hy, where)
            except (KeyError, TypeError, IndexError, ValueError):
                pass  # a malformed item: its schema problem is reported
    lights = data.get("lights")
    positions = lights.get("positions") if isinstance(lights, dict) else None
    for i, p in enumerate(positions if isinstance(positions, list) else []):
        try:
            if p[2] <= 0:
                out.append(where.problem(("lights", "positions", i), "a light must be above the table (z > 0)"))
        except (TypeError, IndexError):
            pass
    return out


def _inside(p, hx: float, hy: float) -> bool:
    return abs(p[0]) <= hx + 1e-9 and abs(p[1]) <= hy + 1e-9


def _check_bump(b: dict, i: int, hx: float, hy: float, where: Locator) -> list[Problem]:
    if not _inside(b["center"], hx, hy):
        return [where.problem(("bumps", i, "center"),
                              f"bump centre {b['center']} is outside the cloth (|x| <= {hx:g}, |y| <= {hy:g})")]
    return []


def _check_wrinkle(w: dict, i: int, hx: float, hy: float, where: Locator) -> list[Problem]:
    out = []
    for key in ("p0", "p1"):
        if not _inside(w[key], hx, hy):
            out.append(where.problem(("wrinkles", i, key),
                                     f"wrinkle end {w[key]} is outside the cloth (|x| <= {hx:g}, |y| <= {hy:g})"))
    if np.hypot(w["p1"][0] - w["p0"][0], w["p1"][1] - w["p0"][1]) < 0.005:
        out.append(where.problem(("wrinkles", i), "wrinkle is shorter than 5 mm (p0 and p1 almost equal)"))
    return out


def _check_fault(f: dict, i: int, hx: float, hy: float, where: Locator) -> list[Problem]:
    out = []
    kinds = FAULT_KINDS.get(f["device"])
    if kinds is None:
        return []
    if f["kind"] not in kinds:
        return [where.problem(("faults", i, "kind"), f"{f['device']} faults are {', '.join(kinds)}, not {f['kind']!r}")]
    if f["kind"] == "timeout" and "for_s" not in f:
        out.append(where.problem(("faults", i), "a mount timeout needs for_s (how long the drive is silent)"))
    if f["kind"] == "dead" and "light" not in f:
        out.append(where.problem(("faults", i), "a dead light needs light: 1 or 2"))
    if f["kind"] == "drop_frames" and "count" not in f:
        out.append(where.problem(("faults", i), "drop_frames needs count (how many frames are lost)"))
    if "light" in f and f["kind"] != "dead":
        out.append(where.problem(("faults", i, "light"), "light applies only to a lights dead fault"))
    if "count" in f and f["kind"] != "drop_frames":
        out.append(where.problem(("faults", i, "count"), "count applies only to camera drop_frames"))
    return out


def _build(data: dict, source: str) -> Scenario:
    cloth = data["cloth"]
    albedo = cloth.get("albedo") or {}
    sensors = Sensors(**(data.get("sensors") or {}))
    lights_d = data.get("lights") or {}
    lights = LightSetup(
        positions=tuple(tuple(float(c) for c in p) for p in lights_d.get("positions", LightSetup.positions)),
        power=float(lights_d.get("power", LightSetup.power)),
        ambient=float(lights_d.get("ambient", LightSetup.ambient)),
    )
    return Scenario(
        cloth_size=(float(cloth["size"][0]), float(cloth["size"][1])),
        seed=int(data.get("seed", 0)),
        thickness=float(cloth.get("thickness", Scenario.thickness)),
        albedo_base=float(albedo.get("base", Scenario.albedo_base)),
        texture=albedo.get("texture", "none"),
        contrast=float(albedo.get("contrast", Scenario.contrast)),
        table_albedo=float(cloth.get("table_albedo", Scenario.table_albedo)),
        bumps=tuple(Bump(tuple(map(float, b["center"])), tuple(map(float, b["sigma"])),
                         float(np.radians(b.get("angle_deg", 0.0))), float(b["height"]))
                    for b in data.get("bumps") or []),
        wrinkles=tuple(Wrinkle(tuple(map(float, w["p0"])), tuple(map(float, w["p1"])),
                               float(w["height"]), float(w["width"]))
                       for w in data.get("wrinkles") or []),
        sensors=sensors,
        lights=lights,
        mount=dict(data.get("mount") or {}),
        physics=PhysicsParams(**(data.get("physics") or {})),
        faults=tuple(FaultSpec(f["device"], f["kind"], float(f["at_s"]),
                               float(f["for_s"]) if "for_s" in f else None, f.get("light"), f.get("count"))
                     for f in data.get("faults") or []),
        source=source,
    )


def validate(data: Any, where: Locator) -> Scenario:
    """Validate parsed scenario data; ConfigError listing every problem."""
    if not isinstance(data, dict):
        raise ConfigError([where.problem((), "a scenario is a mapping (format: ironing-scenario/1, cloth: ...)")])
    problems = _schema_problems(data, where) + _semantic_problems(data, where)
    if problems:
        raise ConfigError(sorted(problems, key=lambda p: (p.line, p.col, p.path)))
    return _build(data, where.file)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file; ConfigError (``file:line:col: key: message`` lines) on any problem."""
    data, where = load(path)
    return validate(data, where)


def parse_scenario(text: str, file: str = "<string>") -> Scenario:
    """Like :func:`load_scenario`, from YAML text."""
    data, where = loads(text, file)
    return validate(data, where)


def validate_dict(data: dict, source: str = "<dict>") -> Scenario:
    """Validate scenario data built in Python (no line numbers to report)."""
    return validate(data, Locator(source))


# ------------------------------------------------------------ random
def random_scenario(
    seed: int,
    *,
    n_wrinkles: tuple[int, int] = (1, 5),
    n_bumps: tuple[int, int] = (0, 3),
    cloth_size: tuple[tuple[float, float], tuple[float, float]] = ((0.35, 0.60), (0.30, 0.50)),
    wrinkle_height: tuple[float, float] = (0.0015, 0.006),
    wrinkle_width: tuple[float, float] = (0.004, 0.012),
    wrinkle_length: tuple[float, float] = (0.05, 0.30),
    bump_height: tuple[float, float] = (0.008, 0.03),
    bump_sigma: tuple[float, float] = (0.015, 0.06),
    on_bump_probability: float = 0.3,
    textures: tuple[str, ...] = TEXTURES,
    image_noise: tuple[float, float] = (0.003, 0.03),
    depth_noise_scale: tuple[float, float] = (0.7, 1.5),
    light_jitter: float = 0.12,
    faults: tuple[FaultSpec, ...] = (),
) -> Scenario:
    """A valid scenario drawn from ``seed`` (same seed, same scenario), for training and benchmarks.

    Each ``(lo, hi)`` range is sampled uniformly. Wrinkles are placed inside
    the cloth, away from bumps unless drawn "on a bump" (probability
    ``on_bump_probability`` when there are bumps: then the wrinkle crosses a
    bump's centre, as the folds that ride on a bump). Light positions are the
    default ones moved by up to ``light_jitter`` m on each axis (elevation
    kept between 8 and 35 cm).
    """
    rng = np.random.default_rng(seed)
    u = lambda r: float(rng.uniform(*r))  # noqa: E731
    size = (round(u(cloth_size[0]), 3), round(u(cloth_size[1]), 3))
    hx, hy = size[0] / 2, size[1] / 2
    bumps = []
    for _ in range(int(rng.integers(n_bumps[0], n_bumps[1] + 1))):
        s1, s2 = sorted((u(bump_sigma), u(bump_sigma)), reverse=True)
        margin = min(1.5 * s1, 0.4 * min(hx, hy))
        bumps.append(Bump((u((-hx + margin, hx - margin)), u((-hy + margin, hy - margin))), (s1, s2),
                          u((0, np.pi)), u(bump_height)))
    wrinkles: list[Wrinkle] = []
    tries = 0
    target = int(rng.integers(n_wrinkles[0], n_wrinkles[1] + 1))
    while len(wrinkles) < target and tries < 200:
        tries += 1
        length = min(u(wrinkle_length), 0.8 * min(size))
        angle = u((0, np.pi))
        d = 0.5 * length * np.array([np.cos(angle), np.sin(angle)])
        if bumps and rng.uniform() < on_bump_probability:
            mid = np.array(bumps[int(rng.integers(len(bumps)))].center)
        else:
            mid = np.array([u((-hx + 0.02, hx - 0.02)), u((-hy + 0.02, hy - 0.02))])
            if any(_segment_point_distance(np.array(b.center), mid - d, mid + d) < 3 * max(b.sigma) for b in bumps):
                continue
        p0, p1 = mid - d, mid + d
        if not all(abs(p[0]) <= hx - 0.01 and abs(p[1]) <= hy - 0.01 for p in (p0, p1)):
            continue
        wrinkles.append(Wrinkle((round(float(p0[0]), 4), round(float(p0[1]), 4)),
                                (round(float(p1[0]), 4), round(float(p1[1]), 4)), u(wrinkle_height), u(wrinkle_width)))
    base = LightSetup()
    positions = []
    for p in base.positions:
        q = np.array(p) + rng.uniform(-light_jitter, light_jitter, 3)
        q[2] = np.clip(q[2], 0.08, 0.35)
        positions.append(tuple(float(c) for c in q))
    scenario = Scenario(
        cloth_size=size, seed=int(seed), albedo_base=u((0.35, 0.9)), texture=str(rng.choice(textures)),
        contrast=u((0.02, 0.15)), table_albedo=u((0.25, 0.6)), bumps=tuple(bumps), wrinkles=tuple(wrinkles),
        sensors=Sensors(depth_noise_scale=u(depth_noise_scale), image_noise=u(image_noise)),
        lights=LightSetup(positions=tuple(positions), power=u((0.18, 0.35)), ambient=u((0.0, 0.05))),
        faults=tuple(faults), source=f"<random_scenario seed={seed}>",
    )
    # round-trip through validation so a random scenario is exactly as valid as a file
    return replace(validate_dict(scenario.to_dict(), scenario.source), source=scenario.source)
