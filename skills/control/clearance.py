"""Clearance between Baxter's two arms (and the iron), from the URDF's collision shapes.

PlaCo's self-collision constraint works on all 787 collision pairs of the
Baxter model, 34 of which already touch in the neutral pose (neighbouring
links), and costs about 1.6 ms per evaluation: too much to run inside every
IK iteration. What can go wrong here is narrower: the pulling arm reaching
across the table into the iron arm, or the iron (a box the size of the
soleplate and ``IRON_HEIGHT`` tall, on ``rig.iron.T_hand_sole()``) hitting the
other arm. So the controller checks only the pairs (left-arm shape,
right-arm shape) and (iron, other-arm shape), with coal through pinocchio,
on the samples of every generated segment chosen by joint motion (at most
``CHECK_STEP`` rad summed over the joints between two checked samples, so no
point of an arm moves more than about 2.4 cm between checks, however fast the
motion; at most every ``clearance_every``-th sample; one check while the arms
rest), and refuses a motion whose clearance drops below ``margin``
(3 cm by default). A broad collision test with that margin as coal's
security margin takes 0.12 ms per sample, an exact distance 0.46 ms.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from drivers.rig import Rig
from drivers.robot_model import baxter_urdf_path, package_root

from .baxter_model import JOINT_NAMES

IRON_HEIGHT = 0.10  # m: the iron's body above its soleplate
# rad, summed over the joints, between checked samples: no point of an arm (at most ~1.2 m from its
# shoulder) moves more than ~1.2 x this between checks, 2.4 cm of the 3 cm margin
CHECK_STEP = 0.10


def _side(name: str) -> str | None:
    if name.startswith(("left_", "l_gripper")):
        return "left"
    if name.startswith(("right_", "r_gripper")):
        return "right"
    return None


class ArmClearance:
    """Minimum distance between the arms (and the iron and the other arm) at a joint configuration."""

    def __init__(self, rig: Rig, margin: float = 0.03):
        import coal

        self.margin = margin
        urdf = str(baxter_urdf_path())
        model = pin.buildModelFromUrdf(urdf)
        geom = pin.buildGeomFromUrdf(model, urdf, pin.GeometryType.COLLISION, package_dirs=[str(package_root())])
        self.model = model
        self.data = model.createData()
        self.q_index = np.array([model.joints[model.getJointId(n)].idx_q for n in JOINT_NAMES])
        self._T_table_base = rig.T_table_base()
        hand = model.getFrameId(rig.iron.hand_frame)
        frame = model.frames[hand]
        box_center = np.eye(4)
        box_center[2, 3] = IRON_HEIGHT / 2  # the sole frame's z points up, out of the sole into the iron
        placement = frame.placement.homogeneous @ rig.iron.T_hand_sole() @ box_center
        iron = pin.GeometryObject("iron", frame.parentJoint, hand, pin.SE3(placement),
                                  coal.Box(rig.iron.length, rig.iron.width, IRON_HEIGHT))
        iron_id = geom.addGeometryObject(iron)
        geom.removeAllCollisionPairs()
        sides = {i: _side(g.name) for i, g in enumerate(geom.geometryObjects)}
        other = "left" if rig.iron.arm == "right" else "right"
        self.names = []
        for i, si in sides.items():
            for j, sj in sides.items():
                if i < j and {si, sj} == {"left", "right"} and iron_id not in (i, j):
                    geom.addCollisionPair(pin.CollisionPair(i, j))
            if si == other:
                geom.addCollisionPair(pin.CollisionPair(min(i, iron_id), max(i, iron_id)))
        self.geom = geom
        self.gdata = pin.GeometryData(geom)
        for request in self.gdata.collisionRequests:
            request.security_margin = margin  # "in collision" = closer than the margin

    def distance(self, q14: np.ndarray) -> tuple[float, str]:
        """(smallest distance in metres, "shape A / shape B") at the 14 arm joint positions."""
        q = pin.neutral(self.model)
        q[self.q_index] = q14
        pin.computeDistances(self.model, self.data, self.geom, self.gdata, q)
        d = np.array([r.min_distance for r in self.gdata.distanceResults])
        k = int(np.argmin(d))
        pair = self.geom.collisionPairs[k]
        names = f"{self.geom.geometryObjects[pair.first].name} / {self.geom.geometryObjects[pair.second].name}"
        return float(d[k]), names

    def clear(self, q14: np.ndarray) -> bool:
        """True when no checked pair is closer than the margin (about 4x faster than :meth:`distance`)."""
        q = pin.neutral(self.model)
        q[self.q_index] = q14
        return not pin.computeCollisions(self.model, self.data, self.geom, self.gdata, q, True)

    def first_violation(self, positions: np.ndarray, every: int = 10,
                        step: float = CHECK_STEP) -> tuple[int, float, str] | None:
        """The first checked sample closer than the margin, as (index, distance, pair), or None.

        Checked: the first and the last sample, and each sample at which the
        arm joints have moved (sum of absolute changes) more than ``step`` rad
        since the last checked one or which is ``every`` samples after it,
        whichever comes first; samples where the arms have not moved since
        are skipped (a press held at depth costs one check, not ten a second).
        """
        n = len(positions)
        if n == 0:
            return None
        idx = [0]
        last = positions[0]
        for k in range(1, n):
            moved = float(np.abs(positions[k] - last).sum())
            if k == n - 1 or moved > step or (k - idx[-1] >= every and moved > 1e-9):
                idx.append(k)
                last = positions[k]
        for k in idx:
            if not self.clear(positions[k]):
                d, names = self.distance(positions[k])
                return k, d, names
        return None
