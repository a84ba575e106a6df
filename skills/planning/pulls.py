"""The pulling planner: smooth bumps in, checked and ordered pull actions out (paper section 5, Sun et al. 2015).

For each bump above the pulling threshold:

- the pull runs across the bump, along its short axis u (perpendicular to
  its long axis), outward: the grasp point is where the line through the
  centre along +u or -u meets the cloth boundary, moved ``grasp_inset``
  back onto the cloth so the gripper pinches cloth, not air;
- the distance is the bump's excess length (the arc length of its Gaussian
  cross-section along u, std = the short axis, over +-3 std, minus that
  chord) plus an overshoot (``PlannerConfig.pull_distance``: x1.25, at least
  2 mm more, at most ``max_pull``), because a pull of exactly the estimate
  left part of the bump (the gripper slips, perception smooths the bump).
  An excess itself above ``max_pull`` is rejected, not clipped;
- of the two sides, the one whose corridor (from the centre to the grasp
  point, +-2 long-axis std wide) holds no other bump to be pulled is
  preferred, then the nearer edge (less cloth dragged), then whichever the
  free arm can reach (gripper down, its x axis along the pull, across it or
  reversed: the parallel gripper pinches the same way at yaw and yaw + 180 deg).

Order: pull j would undo an earlier pull i when j's corridor holds bump i's
centre and the two pulls are opposed (negative dot product): j then must
come first. Otherwise larger bumps (by volume) go first. A cycle of such
constraints cannot be ordered: its smallest bump is rejected with the reason.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drivers.rig import Rig

from .actions import PullAction, Rejected
from .checks import Reach, Rect
from .config import PlannerConfig
from .targets import BumpTarget


@dataclass(frozen=True)
class PullPlan:
    """Pulls in execution order, and the bumps dropped with their reasons."""

    actions: tuple[PullAction, ...]
    rejected: tuple[Rejected, ...] = ()

    def as_dict(self) -> dict:
        """JSON-ready summary for run reports."""
        return {"actions": [a.as_dict() for a in self.actions], "rejected": [r.as_dict() for r in self.rejected]}


def excess_length(height: float, sigma: float, span: float = 3.0, samples: int = 2001) -> float:
    """Arc length minus chord of z = h exp(-s^2 / 2 sigma^2) over s in [-span sigma, span sigma]."""
    s = np.linspace(-span * sigma, span * sigma, samples)
    z = height * np.exp(-0.5 * (s / sigma) ** 2)
    arc = float(np.sum(np.hypot(np.diff(s), np.diff(z))))
    return arc - 2.0 * span * sigma


def _in_corridor(p, c, u, length: float, half_width: float) -> bool:
    d = np.asarray(p, float) - np.asarray(c, float)
    t = float(d @ u)
    lateral = abs(float(d @ np.array([-u[1], u[0]])))
    return 0.0 < t <= length and lateral <= half_width


def plan_pulls(bumps: list[BumpTarget], cloth_rect=None, config: PlannerConfig | None = None,
               rig: Rig | None = None, *, reach: Reach | None = None) -> PullPlan:
    """Plan one pull per bump above the threshold.

    Args:
        bumps: e.g. ``BumpTarget.from_analysis(analysis)``.
        cloth_rect: the cloth boundary (:class:`Rect` or ``{min, max}``); default the rig's work area.
        config: defaults to ``PlannerConfig.for_rig(rig)``.
        rig: default ``Rig()``; its ``pull_arm`` pulls.
        reach: reachability model with ``check_grasp``; None skips the reach checks.

    Returns:
        A :class:`PullPlan`.
    """
    rig = rig or Rig()
    config = config or PlannerConfig.for_rig(rig)
    cloth = Rect.of(cloth_rect) if cloth_rect is not None else Rect(rig.work_area_min, rig.work_area_max)
    arm = rig.pull_arm
    rejected: list[Rejected] = []
    big = []
    for k, b in enumerate(bumps):
        if not config.pulls(b.height, b.volume):
            rejected.append(Rejected(f"bump {k}", f"height {1000 * b.height:.1f} mm / volume {1e6 * b.volume:.1f} "
                                     f"cm^3 is not above the pulling threshold ({1000 * config.pull_min_height:.1f} mm"
                                     + (f" or {1e6 * config.pull_min_volume:.1f} cm^3)" if config.pull_min_volume > 0
                                        else ")")))
        elif not cloth.contains(b.center):
            rejected.append(Rejected(f"bump {k}", f"centre ({b.center[0]:.3f}, {b.center[1]:.3f}) is outside the "
                                     f"cloth {list(cloth.min)}..{list(cloth.max)}"))
        else:
            big.append(k)
    centres = {k: np.asarray(bumps[k].center, float) for k in big}
    chosen: dict[int, tuple[PullAction, np.ndarray, float]] = {}  # bump -> (action, u, corridor length)
    for k in big:
        b = bumps[k]
        excess = excess_length(b.height, b.sigma_short)
        if excess > config.max_pull:
            rejected.append(Rejected(f"bump {k}", f"excess length {1000 * excess:.0f} mm is more than one pull "
                                     f"({1000 * config.max_pull:.0f} mm)"))
            continue
        lx, ly = b.long_axis
        sides = []
        for sign in (1.0, -1.0):
            u = sign * np.array([-ly, lx])
            to_edge = cloth.exit_distance(b.center, u)
            grasp_t = max(0.0, to_edge - config.grasp_inset)
            grasp = (b.center[0] + grasp_t * u[0], b.center[1] + grasp_t * u[1])
            crossed = sum(_in_corridor(centres[j], b.center, u, to_edge, 2 * b.sigma_long) for j in big if j != k)
            sides.append((crossed, to_edge, sign, u, grasp, grasp_t))
        sides.sort(key=lambda s: (s[0], s[1], -s[2]))
        reasons = []
        for crossed, to_edge, _, u, grasp, grasp_t in sides:
            base_yaw = math.atan2(u[1], u[0])
            side_reason = None
            for yaw in (base_yaw, base_yaw + math.pi / 2, base_yaw + math.pi, base_yaw - math.pi / 2):
                yaw = math.atan2(math.sin(yaw), math.cos(yaw))
                action = PullAction(arm, k, grasp, (float(u[0]), float(u[1])), config.pull_distance(excess),
                                    excess, yaw)
                why = _reach_failure(action, config, reach)
                if why is None:
                    chosen[k] = (action, u, to_edge)
                    break
                side_reason = side_reason or why
            if k in chosen:
                break
            reasons.append(f"towards ({u[0]:+.2f}, {u[1]:+.2f}): {side_reason}")
        if k not in chosen:
            rejected.append(Rejected(f"bump {k}", "no pull side is feasible; " + "; ".join(reasons)))
    return _order(bumps, chosen, rejected)


def _reach_failure(a: PullAction, config: PlannerConfig, reach: Reach | None) -> str | None:
    if reach is None:
        return None
    for p, z in ((a.grasp, config.lift_height), (a.grasp, 0.0), (a.end, 0.0)):
        r = reach.check_grasp(p, a.yaw, z)
        if not r.ok:
            return (f"{a.arm} arm cannot reach ({p[0]:.3f}, {p[1]:.3f}) at z {z:+.3f} with the gripper down at "
                    f"yaw {math.degrees(a.yaw):.0f} deg ({r.describe()})")
    return None


def _order(bumps, chosen, rejected) -> PullPlan:
    ids = list(chosen)
    before = {k: set() for k in ids}  # before[i]: pulls that must come before i
    for i in ids:
        ai, ui, _ = chosen[i]
        for j in ids:
            if i == j:
                continue
            aj, uj, lj = chosen[j]
            if float(ui @ uj) < 0 and _in_corridor(bumps[i].center, bumps[j].center, uj, lj,
                                                   2 * bumps[j].sigma_long):
                before[i].add(j)
    order: list[int] = []
    remaining = set(ids)
    while remaining:
        free = [k for k in remaining if not (before[k] & remaining)]
        if not free:  # a cycle: drop its smallest bump
            drop = min(remaining, key=lambda k: (bumps[k].volume, -k))
            others = sorted(before[drop] & remaining)
            rejected.append(Rejected(f"bump {drop}", f"its pull and the pull of bump {others[0]} would undo each "
                                     "other (opposed pulls across each other); the larger bump is pulled"))
            remaining.remove(drop)
            continue
        nxt = max(free, key=lambda k: (bumps[k].volume, -k))
        order.append(nxt)
        remaining.remove(nxt)
    return PullPlan(tuple(chosen[k][0] for k in order), tuple(rejected))
