"""Reachability of tool poses over the table, for the planners and the benchmark's map.

A query is an IK solve of the sole (or gripper) pose; it is reachable when
the residual is within 2 mm / 2 deg. A single seed leaves some reachable
poses in local minima (wrist limits), so the IK is tried from several
seeds: the nearest solutions of a seed grid built once by flood fill over
the table (each cell seeded by its solved neighbours, outward from the arm's
home pose), solutions at other yaws with the last wrist joint (w2, about
the tool's vertical axis when the tool is level) turned by the yaw
difference, and the home posture.
"""

from __future__ import annotations

import math

import numpy as np

from skills.planning.checks import ReachCheck

from . import seed_cache
from .poses import gripper_down_pose, sole_pose

_YAWS = np.linspace(-math.pi, math.pi, 8, endpoint=False)

# Seed grids built in this process, by everything a grid is a function of (the rig, the tool, its IK's posture
# and the grid): a solve is a function of its target, seed and these alone (FrameIK.solve sets the whole state
# from the seed), so a second mission in the same process (a sweep's worker, a test session, a notebook)
# reuses the grid instead of its 3 x ~1.7 s of IK. The arrays are read-only: a caller cannot change them.
# Across processes: the file cache of :mod:`skills.control.seed_cache`.
_GRIDS: dict[tuple, dict] = {}


class BaxterReach:
    """Implements the planners' ``Reach`` protocol on a :class:`BaxterController`."""

    def __init__(self, controller, *, grid_step: float = 0.1, margin: float = 0.15):
        self.c = controller
        self.grid_step = grid_step
        self.margin = margin
        self._seeds = {}

    def prepare(self) -> None:
        """Build the seed grids of the iron and the free arm's gripper now (about 0.4 s and 0.7 s); the iron
        arm's bare gripper (pulling with the iron on its rest) gets its grid when first asked."""
        for tool in (self.c.tool("iron"), self.c.tool("grip")):
            if (tool.kind, tool.arm) not in self._seeds:
                self._build(tool)

    def check_iron(self, xy, yaw: float, z: float = 0.0) -> ReachCheck:
        """Sole flat at (x, y, surface + z), V-point at ``yaw``."""
        T = sole_pose(xy[0], xy[1], self.c.motion.surface_z + z, yaw)
        return self._check(self.c.tool("iron"), T, xy, yaw)

    def check_grasp(self, xy, yaw: float, z: float = 0.0, arm: str | None = None) -> ReachCheck:
        """A gripper pointing down at (x, y, surface + grasp height + z), x axis at ``yaw``: the pulling arm's,
        or ``arm``'s (the iron arm's, its iron set on the rest).

        Also refused when, with the other arm at its home (where it waits during pulls), the arms
        would come closer than the controller's clearance margin.
        """
        T = gripper_down_pose(xy[0], xy[1], self.c.motion.surface_z + self.c.motion.grasp_height + z, yaw)
        return self._check(self.c.tool("grip", arm or self.c.pull_arm), T, xy, yaw)

    def _check(self, tool, T, xy, yaw) -> ReachCheck:
        home = self.c.home_configuration()
        best = None
        for seed in self.nearest_seeds(tool, xy, yaw)[:2] + [home] + self.turned_seeds(tool, xy, yaw):
            res = tool.ik.solve(T, seed, max_iterations=80)
            if best is None or res.position_error + math.radians(res.angle_error) * 0.1 < \
                    best.position_error + math.radians(best.angle_error) * 0.1:
                best = res
            if res.reached:
                break
        if best.reached and tool.kind == "grip":
            q = best.q.copy()
            other = self.c.model.arm_slice("left" if tool.arm == "right" else "right")
            q[other] = home[other]
            clearance = self.c.clearance_for(iron_on_rest=tool.arm == self.c.iron_arm)
            d, names = clearance.distance(q)
            if d < self.c.motion.arm_clearance:
                return ReachCheck(False, best.position_error, best.angle_error,
                                  f"the arms would come within {1000 * d:.0f} mm ({names})")
        return ReachCheck(best.reached, best.position_error, best.angle_error)

    # ------------------------------------------------------------ seed grid
    def _grid(self):
        rig = self.c.rig
        xs = np.arange(rig.work_area_min[0] - self.margin, rig.work_area_max[0] + self.margin + 1e-9, self.grid_step)
        ys = np.arange(rig.work_area_min[1] - self.margin, rig.work_area_max[1] + self.margin + 1e-9, self.grid_step)
        return xs, ys

    def _build(self, tool):
        ik = tool.ik
        home = self.c.home_configuration()
        xs, ys = self._grid()
        z = self.c.motion.surface_z + (0.0 if tool.kind == "iron" else self.c.motion.grasp_height)
        key = (repr(self.c.rig), tool.kind, tool.arm, ik.frame, ik.nominal.tobytes(), ik.posture_weight,
               home.tobytes(), xs.tobytes(), ys.tobytes(), z)
        if key not in _GRIDS:
            file_key = seed_cache.grid_key(key)
            grid = seed_cache.load(file_key)  # another process's solve of the same grid (seed_cache.py)
            if grid is None:
                grid = self._solve_grid(ik, tool.kind, home, xs, ys, z)
                seed_cache.store(file_key, grid)
            _GRIDS[key] = grid
        self._seeds[(tool.kind, tool.arm)] = _GRIDS[key]

    def _solve_grid(self, ik, kind: str, home: np.ndarray, xs: np.ndarray, ys: np.ndarray, z: float) -> dict:
        """The seed grid by flood fill: {(i, j, yaw index): q}, read-only arrays."""
        frame_pose = sole_pose if kind == "iron" else gripper_down_pose
        home_xy = self.c.model.pose(ik.frame, home)[:2, 3]
        home_yaw = float(np.arctan2(self.c.model.pose(ik.frame, home)[1, 0], self.c.model.pose(ik.frame, home)[0, 0]))
        # yaws outward from the home yaw, so that each yaw can be seeded by its solved neighbour yaw
        yaw_order = sorted(range(len(_YAWS)), key=lambda k: abs(math.remainder(_YAWS[k] - home_yaw, 2 * math.pi)))
        cells = sorted(((i, j) for i in range(len(xs)) for j in range(len(ys))),
                       key=lambda c: math.hypot(xs[c[0]] - home_xy[0], ys[c[1]] - home_xy[1]))
        seeds = {}
        n_yaw = len(_YAWS)
        for k in yaw_order:
            yaw = _YAWS[k]
            for i, j in cells:
                near = [seeds[(n, k)] for n in ((i - 1, j), (i + 1, j), (i, j - 1), (i, j + 1)) if (n, k) in seeds]
                for kk, dk in (((k - 1) % n_yaw, 1), ((k + 1) % n_yaw, -1)):
                    if ((i, j), kk) in seeds:
                        near += self._w2_turned(ik.arm, seeds[((i, j), kk)], dk * 2 * math.pi / n_yaw)
                for seed in (near[:4] or [home]):
                    res = ik.solve(frame_pose(xs[i], ys[j], z, yaw), seed, max_iterations=60)
                    if res.reached:
                        seeds[((i, j), k)] = res.q
                        break
        for q in seeds.values():
            q.setflags(write=False)
        return {(c[0], c[1], k): q for (c, k), q in seeds.items()}  # re-keyed by cell for lookup

    def _w2_turned(self, arm: str, q, dyaw) -> list[np.ndarray]:
        """``q`` with ``arm``'s w2 turned by -dyaw and +dyaw (whichever stay within the limits)."""
        k = self.c.model.arm_slice(arm).start + 6
        out = []
        for sign in (-1.0, 1.0):
            q2 = q.copy()
            q2[k] = q[k] + sign * dyaw
            if self.c.model.lower[k] <= q2[k] <= self.c.model.upper[k]:
                out.append(q2)
        return out

    def turned_seeds(self, tool, xy, yaw) -> list[np.ndarray]:
        """Seeds at the two neighbouring grid yaws and the opposite one, w2 turned to ``yaw``."""
        out = []
        for dk in (2, -2, 4):
            kk_yaw = yaw + dk * (2 * math.pi / len(_YAWS))
            for q in self.nearest_seeds(tool, xy, kk_yaw)[:1]:
                out += self._w2_turned(tool.arm, q, dk * (2 * math.pi / len(_YAWS)))
        return out

    def nearest_seeds(self, tool, xy, yaw) -> list[np.ndarray]:
        """The solved grid seeds nearest (x, y) at the grid yaw nearest ``yaw`` (``tool``: a motion-plan Tool)."""
        key = (tool.kind, tool.arm)
        if key not in self._seeds:
            self._build(tool)
        table = self._seeds[key]
        if not table:
            return []
        xs, ys = self._grid()
        k0 = int(np.argmin(np.abs(np.angle(np.exp(1j * (_YAWS - yaw))))))
        i0 = int(np.clip(round((xy[0] - xs[0]) / self.grid_step), 0, len(xs) - 1))
        j0 = int(np.clip(round((xy[1] - ys[0]) / self.grid_step), 0, len(ys) - 1))
        found = []
        for r in range(0, 3):
            for di in range(-r, r + 1):
                for dj in range(-r, r + 1):
                    q = table.get((i0 + di, j0 + dj, k0))
                    if q is not None and max(abs(di), abs(dj)) == r:
                        found.append(q)
            if len(found) >= 2:
                break
        return found


def reachability_map(controller, *, step: float = 0.025, yaws=(0.0, math.pi / 2, math.pi, -math.pi / 2),
                     z: float = 0.0):
    """Which work-area points the iron arm reaches with the sole flat at every one of ``yaws``.

    Returns (xs, ys, reachable) with ``reachable[j, i]`` for point (xs[i], ys[j]),
    and the reachable fraction of the work area.
    """
    rig = controller.rig
    xs = np.arange(rig.work_area_min[0], rig.work_area_max[0] + 1e-9, step)
    ys = np.arange(rig.work_area_min[1], rig.work_area_max[1] + 1e-9, step)
    reach = controller.reach
    ok = np.zeros((len(ys), len(xs)), dtype=bool)
    for j, y in enumerate(ys):
        for i, x in enumerate(xs):
            ok[j, i] = all(reach.check_iron((x, y), yaw, z).ok for yaw in yaws)
    return xs, ys, ok, float(ok.mean())
