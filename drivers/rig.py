"""The rig's fixed geometry, shared by the controller and the simulated world.

Read from the ``rig:`` section of a hardware profile. Defaults describe the
simulated rig: Baxter standing at the near edge of the table (table -y side)
facing +y, the iron in the right hand, the left gripper free to pull.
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

    @property
    def pull_arm(self) -> str:
        return "left" if self.iron.arm == "right" else "right"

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
        return cls(
            robot_base_xyz=tuple(base.get("xyz", cls.robot_base_xyz)),
            robot_base_yaw=float(base.get("yaw", cls.robot_base_yaw)),
            iron=IronTool(**iron_defaults),
            work_area_min=tuple(area.get("min", cls.work_area_min)),
            work_area_max=tuple(area.get("max", cls.work_area_max)),
            foam_stiffness=float(params.get("foam_stiffness", cls.foam_stiffness)),
        )
