"""The rig's fixed geometry, shared by the controller and the simulated world.

Read from the ``rig:`` section of a hardware profile. Defaults describe the
simulated rig: Baxter standing at the near edge of the table (table -y side)
facing +y, the iron in the right hand, the left gripper free to pull.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from .mount_model import rot_z, rpy_matrix

RIG_SCHEMA = {
    "type": "object",
    "additionalProperties": False,
    "properties": {
        "robot_base": {
            "type": "object", "additionalProperties": False,
            "properties": {
                "xyz": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
                "yaw": {"type": "number"},
            },
        },
        "iron": {
            "type": "object", "additionalProperties": False,
            "properties": {
                "arm": {"enum": ["left", "right"]},
                "offset": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
                "rpy": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
                "length": {"type": "number", "exclusiveMinimum": 0},
                "width": {"type": "number", "exclusiveMinimum": 0},
            },
        },
        "work_area": {
            "type": "object", "additionalProperties": False,
            "properties": {
                "min": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2},
                "max": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2},
            },
        },
        "foam_stiffness": {"type": "number", "exclusiveMinimum": 0},
    },
}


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
