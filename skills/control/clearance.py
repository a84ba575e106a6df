"""Clearance between Baxter's two arms (and the iron), from the URDF's collision shapes.

PlaCo's self-collision constraint works on all 787 collision pairs of the
Baxter model, 34 of which already touch in the neutral pose (neighbouring
links), and costs about 1.6 ms per evaluation: too much to run inside every
IK iteration. What can go wrong here is narrower: the pulling arm reaching
across the table into the iron arm, or the iron (a box the size of the
soleplate and ``IRON_HEIGHT`` tall, on ``rig.iron.T_hand_sole()``) hitting the
other arm. So the controller checks only the pairs (left-arm shape,
right-arm shape) and (iron, other-arm shape), with coal through pinocchio,
on the samples of every generated segment by conservative advancement
(:meth:`ArmClearance.first_violation`: exact distances at a few samples, a
lever-arm bound of how far any point can move in between), and refuses a motion whose clearance drops below ``margin``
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
# Upper bounds of how far (m) a point of an arm, iron included, can be from each joint's axis
# (s0 s1 e0 e1 w0 w1 w2 per arm): a joint change dq moves no point more than LEVER * |dq|.
LEVER = np.array([1.35, 1.35, 1.0, 1.0, 0.6, 0.6, 0.45] * 2)
# m: broad tests "all pairs farther than this" (each as fast as the margin test), tried in turn before
# an exact distance (4x slower); measured on the 6-wrinkle layout: 2-3 ms an action (every 10th sample: ~6 ms)
FAR_LEVELS = (0.20, 0.10)


def _side(name: str) -> str | None:
    if name.startswith(("left_", "l_gripper")):
        return "left"
    if name.startswith(("right_", "r_gripper")):
        return "right"
    return None


class ArmClearance:
    """Minimum distance between the arms (and the iron and the other arm) at a joint configuration."""

    def __init__(self, rig: Rig, margin: float = 0.03, *, with_iron: bool = True):
        """``with_iron``: the iron is in its hand (False: it is on its rest, and the hand is bare)."""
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
            if si == other and with_iron:
                geom.addCollisionPair(pin.CollisionPair(min(i, iron_id), max(i, iron_id)))
        self.geom = geom
        self.gdata = pin.GeometryData(geom)
        for request in self.gdata.collisionRequests:
            request.security_margin = margin  # "in collision" = closer than the margin
        self.levels = []
        for far in FAR_LEVELS:
            if far > 2 * margin:
                gdata = pin.GeometryData(geom)
                for request in gdata.collisionRequests:
                    request.security_margin = far
                self.levels.append((far, gdata))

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

    def clear_by(self, q14: np.ndarray) -> float:
        """A distance every checked pair is known to exceed: the first of ``FAR_LEVELS`` that a broad
        test confirms, else the exact minimum distance (which may be below the margin)."""
        q = pin.neutral(self.model)
        q[self.q_index] = q14
        for far, gdata in self.levels:
            if not pin.computeCollisions(self.model, self.data, self.geom, gdata, q, True):
                return far
        return self.distance(q14)[0]

    def clear(self, q14: np.ndarray) -> bool:
        """True when no checked pair is closer than the margin (about 4x faster than :meth:`distance`)."""
        q = pin.neutral(self.model)
        q[self.q_index] = q14
        return not pin.computeCollisions(self.model, self.data, self.geom, self.gdata, q, True)

    def first_violation(self, positions: np.ndarray, every: int = 0) -> tuple[int, float, str] | None:
        """The first sample closer than the margin, as (index, distance, pair), or None.

        Conservative advancement: at a checked sample a distance d all pairs
        exceed is found (:meth:`clear_by`: one of ``FAR_LEVELS`` by broad tests,
        else the exact distance); no point of the arms (iron included) can move more than the
        ``LEVER``-weighted sum of the joint changes, so the next sample that
        can be closer than the margin is the last one before that bound
        accumulates d - margin. Far apart arms cost a few checks per segment,
        close ones more, and a violation between checked samples cannot be
        missed (up to the 100 Hz sampling itself). ``every`` (> 0) also checks
        at least every ``every``-th sample.
        """
        n = len(positions)
        if n == 0:
            return None
        step_moved = (np.abs(np.diff(positions, axis=0)) * LEVER).sum(axis=1)  # bound of any point's motion
        path = np.concatenate([[0.0], np.cumsum(step_moved)])
        k = 0
        while True:
            d = self.clear_by(positions[k])
            if d < self.margin:
                d, names = self.distance(positions[k])
                return k, d, names
            if k == n - 1:
                return None
            nxt = int(np.searchsorted(path, path[k] + (d - self.margin), side="right")) - 1
            if every > 0:
                nxt = min(nxt, k + every)
            k = min(n - 1, max(nxt, k + 1))
