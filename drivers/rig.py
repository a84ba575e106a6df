"""The rig's fixed geometry, shared by the controller and the simulated world.

Read from the ``rig:`` section of a hardware profile. Defaults describe the
simulated rig: Baxter standing at the near edge of the table (table -y side)
facing +y, the iron in the right hand, the left gripper free to pull, an iron
rest beside the work area on the iron arm's side (where the hot iron is set
down so that its arm can pull, and taken back), and where each arm waits.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from .mount_model import rot_z, rpy_matrix

def _number(lo: float, hi: float) -> dict:
    return {"type": "number", "minimum": lo, "maximum": hi}


def _vector(n: int, lo: float, hi: float) -> dict:
    return {"type": "array", "items": _number(lo, hi), "minItems": n, "maxItems": n}


TWO_PI = 2 * float(np.pi)
# The ranges of the rig's numbers (docs/mission.md, "Hardware profiles"): a table-top rig, metres and radians.
# Beyond them a number is a typo, and some would make setup spin (the planners' reach grids cover the work area).
RIG_SCHEMA = {
    "type": "object",
    "additionalProperties": False,
    "properties": {
        "robot_base": {
            "type": "object", "additionalProperties": False,
            "properties": {
                "xyz": {"type": "array", "minItems": 3, "maxItems": 3,
                        "prefixItems": [_number(-3.0, 3.0), _number(-3.0, 3.0), _number(-1.0, 2.0)]},
                "yaw": _number(-TWO_PI, TWO_PI),
            },
        },
        "iron": {
            "type": "object", "additionalProperties": False,
            "properties": {
                "arm": {"enum": ["left", "right"]},
                "offset": _vector(3, -0.5, 0.5),
                "rpy": _vector(3, -TWO_PI, TWO_PI),
                "length": _number(0.05, 0.5),
                "width": _number(0.03, 0.3),
            },
        },
        "work_area": {
            "type": "object", "additionalProperties": False,
            "properties": {
                "min": _vector(2, -2.0, 2.0),
                "max": _vector(2, -2.0, 2.0),
            },
        },
        "foam_stiffness": _number(10.0, 1e6),
        "table": {
            "type": "object", "additionalProperties": False,
            "properties": {"min": _vector(2, -3.0, 3.0), "max": _vector(2, -3.0, 3.0)},
        },
        "iron_rest": {
            "oneOf": [
                {"type": "null"},
                {"type": "object", "additionalProperties": False, "required": ["xyz"],
                 "properties": {"xyz": _vector(3, -3.0, 3.0), "yaw": _number(-TWO_PI, TWO_PI)}},
            ],
        },
        "iron_park": _vector(3, -3.0, 3.0),
        "pull_park": _vector(3, -3.0, 3.0),
    },
}
MIN_WORK_AREA = 0.1  # m: the smallest side of a work area (the iron is 24 cm long)


def rig_problems(params: dict) -> list[tuple[tuple, str]]:
    """Contradictions in a ``rig:`` mapping that passed RIG_SCHEMA: (key path, message) for each."""
    out = []
    area = params.get("work_area") or {}
    lo = area.get("min", Rig.work_area_min)
    hi = area.get("max", Rig.work_area_max)
    for k, axis in enumerate("xy"):
        if hi[k] - lo[k] < MIN_WORK_AREA:
            at = ("work_area", "max" if "max" in area else "min", k)
            out.append((at, f"the work area's {axis} range [{lo[k]}, {hi[k]}] m is inverted or narrower than "
                            f"{MIN_WORK_AREA} m"))
    iron = params.get("iron") or {}
    length, width = iron.get("length", IronTool.length), iron.get("width", IronTool.width)
    if width > length:
        at = ("iron", "width" if "width" in iron else "length")
        out.append((at, f"the iron's width {width} m exceeds its length {length} m (x is its long axis)"))
    return out


@dataclass(frozen=True)
class IronTool:
    """The iron held in one hand.

    The soleplate frame: origin at the centre of the sole, z normal to the
    sole pointing up out of it (away from the cloth), x along the iron's long
    axis towards the point of its V-shaped head. ``offset``/``rpy`` give that
    frame in the hand link frame (``<arm>_hand_link``).
    """

    arm: str = "right"
    offset: tuple[float, float, float] = (0.0, 0.0, 0.10)
    rpy: tuple[float, float, float] = (np.pi, 0.0, 0.0)
    length: float = 0.24
    width: float = 0.13

    @property
    def hand_frame(self) -> str:
        return f"{self.arm}_hand_link"

    def T_hand_sole(self) -> np.ndarray:
        T = np.eye(4)
        T[:3, :3] = rpy_matrix(*self.rpy)
        T[:3, 3] = self.offset
        return T

    def footprint(self) -> np.ndarray:
        """The soleplate's outline in the sole frame, counter-clockwise (5, 2): ``length`` x ``width`` with its
        front third narrowing to the point of the V-shaped head at +x."""
        L, W = self.length, self.width
        return np.array([(-L / 2, -W / 2), (L / 6, -W / 2), (L / 2, 0.0), (L / 6, W / 2), (-L / 2, W / 2)])


@dataclass(frozen=True)
class IronRest:
    """Where the iron can be set down: the soleplate centre at ``xyz`` (table frame) lying flat, its V-point at
    ``yaw``. Off the cloth and raised, so a hot iron there is safe."""

    xyz: tuple[float, float, float] = (0.42, 0.0, 0.10)
    yaw: float = float(np.pi / 2)

    def T_table_sole(self) -> np.ndarray:
        T = np.eye(4)
        T[:3, :3] = rot_z(self.yaw)
        T[:3, 3] = self.xyz
        return T


@dataclass(frozen=True)
class Rig:
    # Base 0.50 m in front of the work area's centre and 0.15 m to its left puts the
    # right (iron) arm's workspace over the work area: 98.6% of it is reachable with
    # the sole flat at four yaws (bench/control.py base_study, docs/control.md);
    # at (0, -0.85) it was 33%.
    robot_base_xyz: tuple[float, float, float] = (-0.15, -0.50, 0.20)
    robot_base_yaw: float = float(np.pi / 2)
    iron: IronTool = field(default_factory=IronTool)
    work_area_min: tuple[float, float] = (-0.30, -0.25)
    work_area_max: tuple[float, float] = (0.30, 0.25)
    foam_stiffness: float = 1500.0  # N/m: the foam pad as a linear spring (paper: position control on foam)
    # The table top around the work area: a pull's path and end point stay on it.
    table_min: tuple[float, float] = (-0.45, -0.35)
    table_max: tuple[float, float] = (0.45, 0.40)
    iron_rest: IronRest | None = field(default_factory=IronRest)  # None: the rig has no rest (the iron arm never pulls)
    # Where the arms wait between actions (table frame): the iron's sole flat, V-point away from the robot, and
    # the pulling gripper pointing down; None: see iron_park_point / pull_park_point.
    iron_park: tuple[float, float, float] | None = None
    pull_park: tuple[float, float, float] | None = None

    @property
    def pull_arm(self) -> str:
        return "left" if self.iron.arm == "right" else "right"

    @property
    def iron_park_point(self) -> tuple[float, float, float]:
        """``iron_park``, by default 5 cm inside the work area's edge on the iron arm's side, mid-depth, 15 cm up
        (the pulling arm can still reach the middle of the cloth)."""
        if self.iron_park is not None:
            return self.iron_park
        x = self.work_area_max[0] - 0.05 if self.iron.arm == "right" else self.work_area_min[0] + 0.05
        return (x, 0.5 * (self.work_area_min[1] + self.work_area_max[1]), 0.15)

    @property
    def pull_park_point(self) -> tuple[float, float, float]:
        """``pull_park``, by default 20 cm outside the work area's edge on the pulling arm's side, 25 cm up (5 cm
        between the arms while the iron works the near corner on that side; 10 cm out left 3.3 cm of overlap)."""
        if self.pull_park is not None:
            return self.pull_park
        x = self.work_area_min[0] - 0.20 if self.pull_arm == "left" else self.work_area_max[0] + 0.20
        return (x, 0.5 * (self.work_area_min[1] + self.work_area_max[1]), 0.25)

    def T_table_base(self) -> np.ndarray:
        T = np.eye(4)
        T[:3, :3] = rot_z(self.robot_base_yaw)
        T[:3, 3] = self.robot_base_xyz
        return T

    @classmethod
    def from_params(cls, params: dict | None) -> "Rig":
        """Build from a validated ``rig:`` mapping (see RIG_SCHEMA); missing keys keep the defaults."""
        params = params or {}
        base = params.get("robot_base", {})
        iron = params.get("iron", {})
        area = params.get("work_area", {})
        iron_defaults = {f.name: getattr(IronTool(), f.name) for f in fields(IronTool)}
        iron_defaults.update({k: tuple(v) if isinstance(v, list) else v for k, v in iron.items()})
        table = params.get("table", {})
        rest = params.get("iron_rest", {})
        return cls(
            robot_base_xyz=tuple(base.get("xyz", cls.robot_base_xyz)),
            robot_base_yaw=float(base.get("yaw", cls.robot_base_yaw)),
            iron=IronTool(**iron_defaults),
            work_area_min=tuple(area.get("min", cls.work_area_min)),
            work_area_max=tuple(area.get("max", cls.work_area_max)),
            foam_stiffness=float(params.get("foam_stiffness", cls.foam_stiffness)),
            table_min=tuple(table.get("min", cls.table_min)),
            table_max=tuple(table.get("max", cls.table_max)),
            iron_rest=None if rest is None else IronRest(tuple(rest.get("xyz", IronRest.xyz)),
                                                         float(rest.get("yaw", IronRest.yaw))),
            iron_park=tuple(params["iron_park"]) if "iron_park" in params else None,
            pull_park=tuple(params["pull_park"]) if "pull_park" in params else None,
        )
