"""IK branch search: distinct arm configurations that put a tool at one pose, from the reachability seeds.

One pose has several IK solutions (the wrist flipped, the elbow up or down); an action that fails from the
branch the arm is on may succeed from another, reached by a joint-space transit (``BaxterController``
retries the whole action through each).
"""

from __future__ import annotations

import numpy as np

from .motion_plan import Tool

DISTINCT = 0.1  # rad: solutions closer than this on every joint are the same branch


def ik_solutions(reach, tool: Tool, T: np.ndarray, home: np.ndarray, first_only: bool = False) -> list[np.ndarray]:
    """Distinct IK solutions of ``T`` for ``tool`` from the nearest seeds of ``reach``'s grids, ``home`` and the
    yaw-turned seeds (:class:`skills.control.reachability.BaxterReach`)."""
    xy, yaw = (T[0, 3], T[1, 3]), float(np.arctan2(T[1, 0], T[0, 0]))
    seeds = reach.nearest_seeds(tool, xy, yaw)[:2] + [home] + reach.turned_seeds(tool, xy, yaw)
    out: list[np.ndarray] = []
    for seed in seeds:
        res = tool.ik.solve(T, seed, max_iterations=80)
        if res.reached and all(np.max(np.abs(res.q - o)) > DISTINCT for o in out):
            out.append(res.q)
            if first_only:
                break
    return out
