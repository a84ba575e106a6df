"""Scenario files (``format: ironing-scenario/1``; docs/simulation.md lists every key).

:func:`load_scenario` reads and validates a scenario and returns a
:class:`Scenario`; every problem (unknown key, wrong type, value out of
range, a wrinkle outside the cloth, a fault of an unknown kind) is reported
at once as ``file:line:col: key: message`` in a
:class:`~drivers.yamlsource.ConfigError`.

Beyond the keys the spec shows, a scenario may carry these optional keys
(all documented in docs/simulation.md; each default leaves a scenario
without it exactly as it was):

- ``cloth.pose`` (offset and angle of the cloth on the table), ``cloth.albedo.period``
  (of stripes and plaid), ``cloth.thickness`` (m, default 0.001) and ``cloth.table_albedo``;
- ``wrinkles[].polyline`` in place of ``p0``/``p1``: a curved wrinkle;
- ``sensors.depth_noise_scale``, ``sensors.smoothing_px``, ``sensors.holes``,
  ``sensors.dropout_blobs``;
- ``lights:`` two light positions, their power (one value or one per lamp) and the ambient level;
- ``mount:`` the TRUE mount mechanics (pivot, pivot_to_camera, camera_rpy,
  depth_to_color), so a calibration error can be simulated;
- ``physics:`` the rule constants of :class:`PhysicsParams`.

:func:`random_scenario` (:mod:`drivers.sim.generator`) draws a valid scenario from a seed.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import jsonschema
import numpy as np

from ..yamlsource import ConfigError, Locator, Problem, loads, load
from .geometry import Pose2D, arc_length

FORMAT = "ironing-scenario/1"
TEXTURES = ("none", "weave", "stripes", "print", "plaid")
MAX_POLYLINE = 200  # points of one curved wrinkle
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
            "contrast": {"type": "number", "minimum": 0, "maximum": 0.9},
            "period": {"type": "number", "minimum": 0.004, "maximum": 0.2},
        }, nullable=True),
        "table_albedo": {"type": "number", "exclusiveMinimum": 0, "maximum": 1},
        "pose": _obj({
            "offset": {**_XY, "items": {"type": "number", "minimum": -1.0, "maximum": 1.0}},
            "angle_deg": {"type": "number", "minimum": -90, "maximum": 90},
        }, nullable=True),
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
        "polyline": {"type": "array", "items": _XY, "minItems": 2, "maxItems": MAX_POLYLINE},
        "height": {"type": "number", "exclusiveMinimum": 0, "maximum": 0.03},
        "width": {"type": "number", "exclusiveMinimum": 0.0005, "maximum": 0.05},
    }, required=("height", "width"))},
    "sensors": _obj({
        "depth_noise": {"enum": ["kinect", "none"]},
        "depth_noise_scale": {"type": "number", "minimum": 0, "maximum": 10},
        "smoothing_px": {"type": "number", "minimum": 0, "maximum": 10},
        "holes": {"type": "number", "minimum": 0, "maximum": 0.5},
        "image_noise": {"type": "number", "minimum": 0, "maximum": 0.5},
        "dropout_blobs": {"type": "integer", "minimum": 0, "maximum": 500},
    }, nullable=True),
    "lights": _obj({
        "positions": {"type": "array", "items": _XYZ, "minItems": 2, "maxItems": 2},
        "power": {"oneOf": [_POS, {"type": "array", "items": _POS, "minItems": 2, "maxItems": 2}]},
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
    """A permanent wrinkle: a sharp ridge from ``p0`` to ``p1``, through the points ``via`` when it is curved
    (a polyline); ``width`` is the full base width."""

    p0: tuple[float, float]
    p1: tuple[float, float]
    height: float
    width: float
    via: tuple[tuple[float, float], ...] = ()

    @property
    def points(self) -> tuple[tuple[float, float], ...]:
        """The polyline: ``p0``, the ``via`` points, ``p1``."""
        return (self.p0, *self.via, self.p1)

    @property
    def length(self) -> float:
        """Length along the polyline (m)."""
        return arc_length(np.array(self.points))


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
    dropout_blobs: int = 0  # clustered dropouts (dark or shiny spots) per depth frame


@dataclass(frozen=True)
class LightSetup:
    # Two point lights at low elevation on adjacent sides of the table: -x side and +y (far) side.
    positions: tuple[tuple[float, float, float], tuple[float, float, float]] = ((-0.75, 0.0, 0.15), (0.0, 0.70, 0.15))
    power: float | tuple[float, float] = 0.25  # radiant intensity: irradiance = power * cos / r^2 (or one per lamp)
    ambient: float = 0.02

    @property
    def powers(self) -> tuple[float, float]:
        """The power of lamp 1 and lamp 2."""
        return (self.power, self.power) if isinstance(self.power, (int, float)) else tuple(self.power)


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
    period: float | None = None  # stripes / plaid period (m); None: drawn from the seed
    table_albedo: float = 0.45
    pose: Pose2D = field(default_factory=Pose2D)  # the cloth's placement on the table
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
        albedo = {"base": self.albedo_base, "texture": self.texture, "contrast": self.contrast}
        if self.period is not None:
            albedo["period"] = self.period
        power = self.lights.power
        d: dict[str, Any] = {
            "format": FORMAT, "seed": int(self.seed),
            "cloth": {"size": list(self.cloth_size), "thickness": self.thickness, "albedo": albedo,
                      "table_albedo": self.table_albedo,
                      "pose": {"offset": list(self.pose.offset), "angle_deg": float(np.degrees(self.pose.angle))}},
            "bumps": [{"center": list(b.center), "sigma": list(b.sigma), "angle_deg": float(np.degrees(b.angle)),
                       "height": b.height} for b in self.bumps],
            "wrinkles": [{**({"polyline": [list(p) for p in w.points]} if w.via else
                             {"p0": list(w.p0), "p1": list(w.p1)}), "height": w.height, "width": w.width}
                         for w in self.wrinkles],
            "sensors": asdict(self.sensors),
            "lights": {"positions": [list(p) for p in self.lights.positions],
                       "power": power if isinstance(power, (int, float)) else list(power),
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


def _non_finite(value: Any, path: tuple, where: Locator) -> list[Problem]:
    """JSON Schema lets NaN and infinity pass every bound: name each one."""
    if isinstance(value, float) and not np.isfinite(value):
        return [where.problem(path, f"{value} is not a finite number")]
    if isinstance(value, dict):
        return [p for k, v in value.items() for p in _non_finite(v, path + (k,), where)]
    if isinstance(value, list):
        return [p for i, v in enumerate(value) for p in _non_finite(v, path + (i,), where)]
    return []


@dataclass(frozen=True)
class _ClothArea:
    """The cloth rectangle as validation sees it: half sizes and pose."""

    hx: float
    hy: float
    pose: Pose2D

    def problem(self, p) -> str | None:
        """None if point ``p`` lies on the cloth, else why not."""
        u, v = (float(c) for c in self.pose.to_local(np.array(p[:2], float)))
        if abs(u) <= self.hx + 1e-9 and abs(v) <= self.hy + 1e-9:
            return None
        if self.pose.identity:
            return f"is outside the cloth (|x| <= {self.hx:g}, |y| <= {self.hy:g})"
        return (f"is outside the cloth (in the frame of the cloth, turned {np.degrees(self.pose.angle):g} deg about "
                f"({self.pose.offset[0]:g}, {self.pose.offset[1]:g}), it lies at ({u:.4g}, {v:.4g}); the cloth is "
                f"|u| <= {self.hx:g}, |v| <= {self.hy:g})")


def _cloth_area(data: dict) -> _ClothArea:
    try:
        size = data["cloth"]["size"]
        hx, hy = float(size[0]) / 2, float(size[1]) / 2
    except (KeyError, TypeError, IndexError, ValueError):
        hx = hy = float("inf")  # the schema problems already name the size
    try:
        pose = _pose(data["cloth"].get("pose"))
    except (KeyError, TypeError, IndexError, ValueError, AttributeError):
        pose = Pose2D()  # ditto
    return _ClothArea(hx, hy, pose)


def _pose(d: dict | None) -> Pose2D:
    d = d or {}
    offset = d.get("offset", (0.0, 0.0))
    return Pose2D((float(offset[0]), float(offset[1])), float(np.radians(d.get("angle_deg", 0.0))))


def _semantic_problems(data: dict, where: Locator) -> list[Problem]:
    """Checks the schema cannot express: finite numbers, everything inside the cloth, fault fields per kind."""
    out: list[Problem] = _non_finite(data, (), where)
    area = _cloth_area(data)
    for section, check in (("bumps", _check_bump), ("wrinkles", _check_wrinkle), ("faults", _check_fault)):
        items = data.get(section)
        for i, item in enumerate(items if isinstance(items, list) else []):
            try:
                out += check(item, i, area, where)
            except (KeyError, TypeError, IndexError, ValueError, AttributeError):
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


def _check_bump(b: dict, i: int, area: _ClothArea, where: Locator) -> list[Problem]:
    why = area.problem(b["center"])
    return [where.problem(("bumps", i, "center"), f"bump centre {b['center']} {why}")] if why else []


def _check_wrinkle(w: dict, i: int, area: _ClothArea, where: Locator) -> list[Problem]:
    if "polyline" in w:
        if "p0" in w or "p1" in w:
            return [where.problem(("wrinkles", i), "give either p0 and p1 (a straight wrinkle) or polyline "
                                                   "(a curved one), not both")]
        points = [(("wrinkles", i, "polyline", k), p) for k, p in enumerate(w["polyline"])]
    elif "p0" in w and "p1" in w:
        points = [(("wrinkles", i, key), w[key]) for key in ("p0", "p1")]
    else:
        return [where.problem(("wrinkles", i), "a wrinkle needs p0 and p1 (a straight wrinkle) or polyline "
                                               "(a curved one)")]
    out = []
    for path, p in points:
        why = area.problem(p)
        if why:
            out.append(where.problem(path, f"wrinkle point {p} {why}"))
    if arc_length(np.array([p for _, p in points], float)) < 0.005:
        out.append(where.problem(("wrinkles", i), "wrinkle is shorter than 5 mm (its points almost coincide)"))
    return out


def _check_fault(f: dict, i: int, area: _ClothArea, where: Locator) -> list[Problem]:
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
    power = lights_d.get("power", LightSetup.power)
    lights = LightSetup(
        positions=tuple(tuple(float(c) for c in p) for p in lights_d.get("positions", LightSetup.positions)),
        power=float(power) if isinstance(power, (int, float)) else (float(power[0]), float(power[1])),
        ambient=float(lights_d.get("ambient", LightSetup.ambient)),
    )
    return Scenario(
        cloth_size=(float(cloth["size"][0]), float(cloth["size"][1])),
        seed=int(data.get("seed", 0)),
        thickness=float(cloth.get("thickness", Scenario.thickness)),
        albedo_base=float(albedo.get("base", Scenario.albedo_base)),
        texture=albedo.get("texture", "none"),
        contrast=float(albedo.get("contrast", Scenario.contrast)),
        period=float(albedo["period"]) if "period" in albedo else None,
        table_albedo=float(cloth.get("table_albedo", Scenario.table_albedo)),
        pose=_pose(cloth.get("pose")),
        bumps=tuple(Bump(tuple(map(float, b["center"])), tuple(map(float, b["sigma"])),
                         float(np.radians(b.get("angle_deg", 0.0))), float(b["height"]))
                    for b in data.get("bumps") or []),
        wrinkles=tuple(_wrinkle(w) for w in data.get("wrinkles") or []),
        sensors=sensors,
        lights=lights,
        mount=dict(data.get("mount") or {}),
        physics=PhysicsParams(**(data.get("physics") or {})),
        faults=tuple(FaultSpec(f["device"], f["kind"], float(f["at_s"]),
                               float(f["for_s"]) if "for_s" in f else None, f.get("light"), f.get("count"))
                     for f in data.get("faults") or []),
        source=source,
    )


def _wrinkle(w: dict) -> Wrinkle:
    points = [tuple(float(c) for c in p) for p in (w["polyline"] if "polyline" in w else (w["p0"], w["p1"]))]
    return Wrinkle(points[0], points[-1], float(w["height"]), float(w["width"]), tuple(points[1:-1]))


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
# the generator builds on this module's types and validation; it is exported here, where scenarios are made
from .generator import random_scenario  # noqa: E402,F401
