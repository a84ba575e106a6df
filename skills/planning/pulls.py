"""The pulling planner: smooth bumps in, checked and ordered pull actions out (paper section 5, Sun et al. 2015).

For each bump above the pulling threshold (``config.thresholds``):

- the excess length is the arc length of its Gaussian cross-section along its short axis (std = the
  short axis, over +-3 std) minus that chord; an excess above ``max_pull`` is rejected, not clipped;
- **options**: pull directions along the short axis, both ways, and within a cone around each
  (``pull_cone_deg``, 20 and 40 deg by default); a pull at angle d off the short axis takes up only
  ``sqrt(cos^2 d + (a^2 sin d)^2)`` of the excess per metre (a = short / long sigma: pulling along a
  ridge barely flattens it), so it is lengthened by that factor. The grasp point is where the ray
  from the centre along the direction leaves the **cloth's outline** (``perception.outline``),
  ``grasp_inset`` back onto the cloth (a grasp on the work area's edge pinches nothing when the cloth is
  smaller). A clipped edge that lies on the work area's border is where the cloth reaches the border:
  its edge is there or beyond, so it is taken at ``BORDER_SECONDS`` more (a seen edge is surer); a
  clipped edge inside the work area (nobody saw beyond it) is never grasped. A pull made in an earlier
  iteration (``tried``) that left the bump standing is not made again at that place, nor at the border
  if it was made there; after ``MAX_TRIES`` such pulls the bump is left. The pull's path and end stay on the table (``Rig.table_min/max``). Each direction is tried
  with 8 gripper yaws (45 deg apart; the parallel gripper pinches the same way at yaw and yaw +
  180 deg) and with either arm: the free arm, or the iron arm after setting the iron on the rig's
  iron rest (``iron_arm_pulls``; the iron is taken back after the last pull). An option is
  feasible when the arm reaches the grasp (at lift height and at grasp height) and the end point,
  clear of the other arm at its park.
- **cost**: the robot time an option takes, estimated (transit from the arm's park, the pull at
  ``PULL_SPEED``, the grasp and release, and ``REST_SECONDS`` for setting the iron down and taking it
  back), plus what makes a pull less sure, in seconds: ``CONE_SECONDS`` per cone step off the short
  axis (the paper pulls across the bump; off it, the model of the take-up matters more),
  ``CORRIDOR_SECONDS`` per metre from the centre to the edge (the cloth dragged: the paper takes the
  nearer edge), ``CROSSING_SECONDS`` for every other bump to be pulled in the corridor (+-2 long-axis
  std wide: that pull would drag it) and ``OFF_AREA_SECONDS`` when the end leaves the work area (the
  next scan would not see the edge).
- with ``motions`` (the controller), the cheapest options are turned into their motions in order
  from the start state, arm clearance included (so a collision is found while planning, not while
  executing); the first that can be done is planned. A bump is rejected only when no option works,
  and the reason says what was tried and why each kind failed.

Order: pull j would undo an earlier pull i when j's corridor holds bump i's centre and the two pulls
are opposed (negative dot product): j then must come first. Otherwise the free arm's pulls go first
and the iron arm's last (the iron is set down once and taken back at the end; every change of arm
parks the other), each arm's larger bumps (by volume) first. A cycle of such constraints cannot be
ordered: the smallest bump *on the cycle* is rejected.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from drivers.rig import Rig

from .actions import ParkAction, PullAction, Rejected, RestAction
from .checks import Reach, Rect
from .config import PlannerConfig
from .surface import GRIP_LIFT
from .targets import BumpTarget, ClothOutline, outline_exit, rectangle_outline

GRASP_YAWS_DEG = (0, 90, 180, -90, 45, -45, 135, -135)  # relative to the pull direction
REST_SECONDS = 7.0  # robot time of setting the iron down on its rest and taking it back (6.5 s from home when set; 4.0 s since
# the set-down stays above the rest, fc8b452, docs/control.md: the estimate is kept, the pull choices not re-tuned)
CROSSING_SECONDS = 20.0  # a pull that drags another bump to be pulled is taken only when nothing else works
OFF_AREA_SECONDS = 3.0
CONE_SECONDS = 6.0  # per step of the cone (pull_cone_deg) off the bump's short axis
CORRIDOR_SECONDS = 20.0  # per metre of cloth between the bump's centre and the grasped edge
BORDER_SECONDS = 10.0  # a grasp at an edge on the work area's border: the cloth's edge may lie beyond it
BORDER_TOLERANCE = 0.01  # m: an outline edge this close to the work area's border lies on it
TRIED_RADIUS = 0.03  # m: a grasp this close to an earlier one of the same bump is the same pull
STILL_STANDING = 0.7  # a bump at least this fraction of its height before an earlier pull was not flattened by it
MAX_TRIES = 2  # a bump still standing after this many pulls is left (the cloth does not behave as modelled)
MOTION_TRIES = 6  # options of one bump turned into motions before it is rejected
# m/s a gripper pulls the cloth at: the controller's pulls (MotionConfig.pull_speed) and the cost estimate here. The
# simulator's take-up depends on the displacement only (docs/simulation.md); 5 -> 10 cm/s
PULL_SPEED = 0.10


@dataclass(frozen=True)
class PullPlan:
    """Pulls in execution order, the bumps dropped with their reasons, and -- when planned with the
    controller -- ``steps``: what the robot does, as (action, motion) pairs in order: the pulls and, around
    pulls by the iron arm, setting the iron down on its rest and taking it back."""

    actions: tuple[PullAction, ...] = ()
    rejected: tuple[Rejected, ...] = ()
    steps: tuple = ()
    surface: object = None  # the ClothSurface the motions keep the iron above (None: not planned with motions)

    def sequence(self) -> list[tuple]:
        """(action, motion or None) in execution order: ``steps``, or the actions without motions."""
        return list(self.steps) if self.steps else [(a, None) for a in self.actions]

    def as_dict(self) -> dict:
        """JSON-ready summary for run reports."""
        return {"actions": [a.as_dict() for a in self.actions], "rejected": [r.as_dict() for r in self.rejected],
                "steps": [a.label for a, _ in self.steps]}


@dataclass(frozen=True)
class PullOption:
    """One way to pull one bump: the action, the pull direction, the corridor length, the estimated cost (s)."""

    action: PullAction
    u: np.ndarray
    corridor: float
    cost: float


def excess_length(height: float, sigma: float, span: float = 3.0, samples: int = 2001) -> float:
    """Arc length minus chord of z = h exp(-s^2 / 2 sigma^2) over s in [-span sigma, span sigma]."""
    s = np.linspace(-span * sigma, span * sigma, samples)
    z = height * np.exp(-0.5 * (s / sigma) ** 2)
    arc = float(np.sum(np.hypot(np.diff(s), np.diff(z))))
    return arc - 2.0 * span * sigma


def pull_effect(bump: BumpTarget, u) -> float:
    """The fraction of a pull along unit ``u`` that takes up ``bump``'s excess (1 across its long axis)."""
    lx, ly = bump.long_axis
    along = abs(u[0] * lx + u[1] * ly)
    across = math.sqrt(max(0.0, 1.0 - along * along))
    aspect = bump.sigma_short / bump.sigma_long
    return math.hypot(across, aspect * aspect * along)


def _in_corridor(p, c, u, length: float, half_width: float) -> bool:
    d = np.asarray(p, float) - np.asarray(c, float)
    t = float(d @ u)
    lateral = abs(float(d @ np.array([-u[1], u[0]])))
    return 0.0 < t <= length and lateral <= half_width


def _outline(cloth, rig: Rig) -> ClothOutline:
    if cloth is None:
        return rectangle_outline(rig.work_area_min, rig.work_area_max)
    if isinstance(cloth, ClothOutline):
        return cloth
    r = Rect.of(cloth)
    return rectangle_outline(r.min, r.max)


def _on_border(a, b, area: Rect) -> bool:
    """Whether the outline edge a-b lies on the work area's border (where the cloth reaches the border)."""
    for k in range(2):
        for bound in (area.min[k], area.max[k]):
            if abs(a[k] - bound) < BORDER_TOLERANCE and abs(b[k] - bound) < BORDER_TOLERANCE:
                return True
    return False


def _still_standing(bump: BumpTarget, tried) -> list[tuple]:
    """The earlier pulls (bump then, action) of the bump now at ``bump`` that left it standing."""
    return [(before, action) for before, action in tried
            if math.dist(before.center, bump.center) <= TRIED_RADIUS and bump.height >= STILL_STANDING * before.height]


def _at_border(p, area: Rect, config: PlannerConfig) -> bool:
    """Whether a grasp at ``p`` was taken at the work area's border (``grasp_inset`` inside it)."""
    return min(p[0] - area.min[0], area.max[0] - p[0], p[1] - area.min[1], area.max[1] - p[1]) \
        <= config.grasp_inset + BORDER_TOLERANCE


def _directions(bump: BumpTarget, config: PlannerConfig):
    """(unit direction, degrees off the short axis, cone step) of every pull direction tried, the short axis
    first."""
    lx, ly = bump.long_axis
    out = []
    for sign in (1.0, -1.0):
        base = math.atan2(sign * lx, -sign * ly)  # the short axis, one way and the other
        out.append((base, 0.0, 0))
        for step, cone in enumerate(config.pull_cone_deg, 1):
            for side in (1.0, -1.0):
                out.append((base + side * math.radians(cone), cone, step))
    return [((math.cos(a), math.sin(a)), d, k) for a, d, k in out]


def pull_options(k: int, bump: BumpTarget, bumps, pulled: set[int], cloth: ClothOutline, config: PlannerConfig,
                 rig: Rig, reach: Reach | None, parks: dict, tried=()) -> tuple[list[PullOption], dict[str, str]]:
    """Every feasible way to pull bump ``k`` (cheapest first), and why the others are not: the first reason of
    each kind, by the check that refused it (``reach left``, ``max_pull``, ``cloth_edge`` ...).

    ``parks``: arm -> (x, y) of where it waits (the cost of getting there); ``tried``: (bump, pull) of earlier
    iterations.
    """
    excess = excess_length(bump.height, bump.sigma_short)
    area = Rect(rig.work_area_min, rig.work_area_max)
    table = Rect(rig.table_min, rig.table_max)
    earlier = _still_standing(bump, tried)
    border_failed = any(_at_border(a.grasp, area, config) for _, a in earlier)
    arms = [rig.pull_arm] + ([rig.iron.arm] if config.iron_arm_pulls and rig.iron_rest is not None else [])
    options, why = [], {}
    for (ux, uy), off_deg, cone_step in _directions(bump, config):
        u = np.array([ux, uy])
        hit = outline_exit(cloth, bump.center, u)
        if hit is None:
            why.setdefault("cloth_edge", f"towards ({ux:+.2f}, {uy:+.2f}): no cloth edge found")
            continue
        to_edge, edge = hit
        border = edge in cloth.clipped_edges
        if border and not _on_border(*np.asarray(cloth.polygon, float)[[edge, (edge + 1) % len(cloth.polygon)]],
                                     area):
            why.setdefault("cloth_edge", f"towards ({ux:+.2f}, {uy:+.2f}): the cloth's edge there was not seen")
            continue
        if border and border_failed:
            why.setdefault("tried", f"towards ({ux:+.2f}, {uy:+.2f}): an earlier pull at the work area's border left "
                                    "the bump standing: the cloth's edge is not there")
            continue
        t = max(0.0, to_edge - config.grasp_inset)
        grasp = (bump.center[0] + t * ux, bump.center[1] + t * uy)
        same = next((a for _, a in earlier if math.dist(a.grasp, grasp) <= TRIED_RADIUS), None)
        if same is not None:
            why.setdefault("tried", f"towards ({ux:+.2f}, {uy:+.2f}): pulled at ({same.grasp[0]:.3f}, "
                                    f"{same.grasp[1]:.3f}) before and the bump still stands")
            continue
        distance = config.pull_distance(excess / max(pull_effect(bump, u), 1e-3))
        end = (grasp[0] + distance * ux, grasp[1] + distance * uy)
        if distance > config.max_pull + 1e-9:
            why.setdefault("max_pull", f"towards ({ux:+.2f}, {uy:+.2f}) ({off_deg:.0f} deg off the short axis): "
                                       f"{1000 * distance:.0f} mm to pull, more than one pull "
                                       f"({1000 * config.max_pull:.0f} mm)")
            continue
        if not (table.contains(grasp) and table.contains(end)):
            why.setdefault("table", f"towards ({ux:+.2f}, {uy:+.2f}): the pull would leave the table "
                                    f"{list(table.min)}..{list(table.max)}")
            continue
        crossed = sum(_in_corridor(bumps[j].center, bump.center, u, to_edge, 2 * bump.sigma_long)
                      for j in pulled if j != k)
        for arm in arms:
            yaw, reason = _reachable_yaw(arm, grasp, end, u, config, reach)
            if yaw is None:
                why.setdefault(f"reach {arm}", f"{arm} arm, towards ({ux:+.2f}, {uy:+.2f}): {reason}")
                continue
            action = PullAction(arm, k, grasp, (float(ux), float(uy)), distance, excess, yaw)
            cost = _cost(action, rig, parks, area) + CROSSING_SECONDS * crossed + CONE_SECONDS * cone_step \
                + CORRIDOR_SECONDS * to_edge + (BORDER_SECONDS if border else 0.0)
            options.append(PullOption(action, u, to_edge, cost))
    options.sort(key=lambda o: (o.cost, o.action.arm != rig.pull_arm))
    return options, why


def _reachable_yaw(arm: str, grasp, end, u, config: PlannerConfig, reach: Reach | None):
    """The first gripper yaw at which ``arm`` reaches the grasp and the end, or (None, why not)."""
    base = math.atan2(u[1], u[0])
    if reach is None:
        return base, ""
    first = None
    for off in GRASP_YAWS_DEG:
        yaw = math.remainder(base + math.radians(off), 2 * math.pi)
        for p, z in ((grasp, GRIP_LIFT), (grasp, 0.0), (end, 0.0)):
            r = reach.check_grasp(p, yaw, z, arm=arm)
            if not r.ok:
                first = first or (f"cannot reach ({p[0]:.3f}, {p[1]:.3f}) at z {z:+.3f} with the gripper down at "
                                  f"yaw {math.degrees(yaw):.0f} deg ({r.describe()})")
                break
        else:
            return yaw, ""
    return None, first + f" (and {len(GRASP_YAWS_DEG) - 1} other gripper yaws)"


def _cost(a: PullAction, rig: Rig, parks: dict, area: Rect) -> float:
    """Estimated robot seconds of ``a`` from its arm's park and back (the iron set down and taken back if the
    iron arm pulls), plus ``OFF_AREA_SECONDS`` if it ends outside the work area."""
    park = parks.get(a.arm, a.grasp)
    transit = 2 * (math.dist(park, a.grasp) / 0.25 + 1.0)  # there and back (at the latest before the other arm moves)
    seconds = transit + 2.5 + a.distance / PULL_SPEED  # descend, grasp, release, lift; the pull
    if a.arm != rig.pull_arm:
        seconds += REST_SECONDS
    if not area.contains(a.end):
        seconds += OFF_AREA_SECONDS
    return seconds


def plan_pulls(bumps: list[BumpTarget], cloth=None, config: PlannerConfig | None = None,
               rig: Rig | None = None, *, reach: Reach | None = None, motions=None, start=None,
               tried=()) -> PullPlan:
    """Plan one pull per bump above the threshold.

    Args:
        bumps: the analysis' bumps (``Targets.of(analysis).bumps``), all of them: their indices name them.
        cloth: the cloth's outline (:class:`ClothOutline`; a :class:`Rect` or ``{min, max}`` is taken as a
            rectangular cloth); None: the rig's work area.
        config: defaults to ``PlannerConfig.for_rig(rig)``.
        rig: default ``Rig()``.
        reach: reachability with ``check_grasp(xy, yaw, z, arm=...)``; None skips the reach checks.
        motions: the controller (``trajectory_for``, ``home_configuration``): each planned action gets its
            motion from ``start`` (default: home) on; an option whose motion cannot be done is not planned.
        tried: (bump as it was, pull done) of earlier iterations: the same pull of a bump still standing is
            not planned again.

    Returns:
        A :class:`PullPlan`.
    """
    rig = rig or Rig()
    config = config or PlannerConfig.for_rig(rig)
    outline = _outline(cloth, rig)
    rejected: list[Rejected] = []
    big = []
    for k, b in enumerate(bumps):
        if not config.pulls(b.height, b.volume):
            rejected.append(Rejected(f"bump {k}", f"height {1000 * b.height:.1f} mm / volume {1e6 * b.volume:.1f} "
                                     f"cm^3 is not above the pulling threshold ({config.thresholds.describe_pull()})",
                                     check="threshold"))
        elif len(outline.polygon) < 3:
            rejected.append(Rejected(f"bump {k}", "the analysis saw no cloth outline to grasp", check="cloth_edge"))
        elif not outline.contains(*b.center):
            rejected.append(Rejected(f"bump {k}", f"centre ({b.center[0]:.3f}, {b.center[1]:.3f}) is outside the "
                                     "cloth's outline", check="cloth_edge"))
        else:
            big.append(k)
    parks = {rig.pull_arm: rig.pull_park_point[:2], rig.iron.arm: rig.iron_park_point[:2]}
    choices: dict[int, list[PullOption]] = {}
    for k in big:
        b = bumps[k]
        excess = excess_length(b.height, b.sigma_short)
        if excess > config.max_pull:
            rejected.append(Rejected(f"bump {k}", f"excess length {1000 * excess:.0f} mm is more than one pull "
                                     f"({1000 * config.max_pull:.0f} mm)", check="max_pull"))
            continue
        standing = _still_standing(b, tried)
        if len(standing) >= MAX_TRIES:
            rejected.append(Rejected(f"bump {k}", f"pulled {len(standing)} times and still standing "
                                     f"({1000 * b.height:.1f} mm, was {1000 * standing[0][0].height:.1f} mm)",
                                     check="tried"))
            continue
        options, reasons = pull_options(k, b, bumps, set(big), outline, config, rig, reach, parks, tried)
        if options:
            choices[k] = options
        else:
            rejected.append(Rejected(f"bump {k}", _tried(config, rig) + "; ".join(reasons.values()),
                                     check=_main_check(reasons)))
    order = _order(bumps, {k: v[0] for k, v in choices.items()}, rejected, rig.pull_arm)
    if motions is None:
        return PullPlan(tuple(choices[k][0].action for k in order), tuple(rejected))
    return _with_motions(order, choices, bumps, rig, config, motions, start, rejected)


def _tried(config: PlannerConfig, rig: Rig) -> str:
    n_dirs = 2 * (1 + 2 * len(config.pull_cone_deg))
    arms = f"the {rig.pull_arm} arm" + (f" and the {rig.iron.arm} arm (the iron set on its rest)"
                                        if config.iron_arm_pulls and rig.iron_rest is not None else "")
    return f"no pull is feasible; tried {n_dirs} directions x {len(GRASP_YAWS_DEG)} gripper yaws with {arms}: "


def _main_check(reasons: dict[str, str]) -> str:
    """The check to name for a bump no option of which works: the one that refused the options that came
    farthest (an arm that cannot reach a grasp on the cloth's edge, before a grasp beyond the table ...)."""
    kinds = {key.split()[0] for key in reasons}
    return next((k for k in ("reach", "max_pull", "table", "tried", "cloth_edge") if k in kinds), "reach")


def _with_motions(order, choices, bumps, rig, config, motions, start, rejected) -> PullPlan:
    """The pulls in ``order``, each the cheapest option whose motion can be done from where the previous one
    ended, with the iron set down before the first pull by the iron arm and taken back after the last. If the
    iron could not be taken back, the pulls are planned again without the iron arm."""
    planned = _sequence(order, choices, rig, motions, start, iron_arm=True)
    if planned is None:
        planned = _sequence(order, choices, rig, motions, start, iron_arm=False)
    steps, failed = planned
    return PullPlan(tuple(a for a, _ in steps if isinstance(a, PullAction)), tuple(rejected + failed), tuple(steps))


def _sequence(order, choices, rig, motions, start, *, iron_arm: bool):
    """(steps, rejected) from ``start``, or None when the iron set down could not be taken back.

    An arm stays where its pull ended while it pulls again; it is parked (``ParkAction``) before the other
    arm moves and at the end, so that the idle arm is always clear of the one at work. An option is only
    taken if its arm can also be parked from where it ends (that park is the one used)."""
    q = motions.home_configuration() if start is None else np.asarray(start, float)
    on_rest = False
    away = None  # (arm, its park: (action, motion)) of the arm that is not at its park
    steps_done, rejected = [], []
    for k in order:
        failures = []
        for option in [o for o in choices[k] if iron_arm or o.action.arm == rig.pull_arm][:MOTION_TRIES]:
            a = option.action
            before = [away[1]] if away is not None and away[0] != a.arm else []
            state = before[0][1].final_positions if before else q
            plan = [RestAction("set_down", rig.iron.arm)] if a.arm == rig.iron.arm and not on_rest else []
            steps, why = _quicker_pinch(plan, a, state, on_rest, motions)
            if why:
                failures.append(f"{a.arm} arm towards ({a.direction[0]:+.2f}, {a.direction[1]:+.2f}): {why}")
                continue
            steps_done += before + steps[:-1]
            q, on_rest, away = steps[-2][1].final_positions, on_rest or a.arm == rig.iron.arm, (a.arm, steps[-1])
            break
        else:
            why = "; ".join(failures[:3]) or "the only options need the iron arm, whose iron could not be taken back"
            rejected.append(Rejected(f"bump {k}", "no pull can be done: " + why, check="motion"))
    if away is not None and not (on_rest and away[0] == rig.iron.arm):  # taking the iron back ends at its park
        steps_done.append(away[1])
        q = away[1][1].final_positions
    if on_rest:
        steps, why = _motions([RestAction("take_back", rig.iron.arm)], q, True, motions)
        if why:
            return None
        steps_done += steps
    return steps_done, rejected


def _quicker_pinch(plan, a: PullAction, q, on_rest: bool, motions):
    """``_motions`` of ``plan``, ``a`` and its arm's park, with the gripper at ``a.yaw`` or turned half round
    (the parallel gripper pinches the cloth the same way at both), whichever is done sooner: the turn is the
    wrist's, and the reach check takes the first yaw that works (seed 1: 192 deg of wrist turn between two
    pulls, an approach of 2.2 s)."""
    turned = replace(a, yaw=math.remainder(a.yaw + math.pi, 2 * math.pi))
    best, first_why = None, ""
    for option in (a, turned):
        steps, why = _motions(plan + [option, ParkAction(a.arm)], q, on_rest, motions)
        if why:
            first_why = first_why or why
            continue
        # the park counts: it is the way back, and the one used before the other arm moves
        if best is None or sum(m.duration for _, m in steps) < sum(m.duration for _, m in best):
            best = steps
    return (best, "") if best is not None else ([], first_why)


def _motions(actions, q, on_rest: bool, motions):
    """The motions of ``actions`` in turn from ``q`` (the iron on its rest or not), as ((action, motion) list,
    "") or ([], why the first that cannot be done cannot)."""
    steps = []
    for a in actions:
        m = motions.trajectory_for(a, q, iron_on_rest=on_rest)
        if not m.ok:
            return [], f"{a.label}: {m.reason}"
        steps.append((a, m))
        q = m.final_positions
        if isinstance(a, RestAction):
            on_rest = a.kind == "set_down"
    return steps, ""


def _order(bumps, chosen: dict[int, PullOption], rejected: list[Rejected], pull_arm: str = "left") -> list[int]:
    """The bumps of ``chosen`` in pulling order (see the module doc); a cycle's smallest bump is rejected.
    ``pull_arm``: the free arm (its pulls first)."""
    ids = list(chosen)
    before = {k: set() for k in ids}  # before[i]: pulls that must come before i
    for i in ids:
        ui = chosen[i].u
        for j in ids:
            if i != j and float(ui @ chosen[j].u) < 0 and _in_corridor(
                    bumps[i].center, bumps[j].center, chosen[j].u, chosen[j].corridor, 2 * bumps[j].sigma_long):
                before[i].add(j)
    order: list[int] = []
    remaining = set(ids)
    arm = None
    while remaining:
        free = [k for k in remaining if not (before[k] & remaining)]
        if not free:
            cycle = _a_cycle(before, remaining)
            drop = min(cycle, key=lambda k: (bumps[k].volume, -k))
            other = next(j for j in cycle if j in before[drop])
            rejected.append(Rejected(f"bump {drop}", f"its pull and the pull of bump {other} would undo each other "
                                     "(opposed pulls across each other); the larger bump is pulled", check="order"))
            remaining.remove(drop)
            continue
        # the arm at work keeps working, the free arm first: fewer parks, the iron set down once
        nxt = max(free, key=lambda k: (chosen[k].action.arm == arm, chosen[k].action.arm == pull_arm,
                                       bumps[k].volume, -k))
        arm = chosen[nxt].action.arm
        order.append(nxt)
        remaining.remove(nxt)
    return order


def _a_cycle(before: dict[int, set[int]], remaining: set[int]) -> list[int]:
    """One cycle of the "must come before" constraints among ``remaining`` (each has a predecessor there)."""
    k = min(remaining)
    seen: list[int] = []
    while k not in seen:
        seen.append(k)
        k = min(before[k] & remaining)
    return seen[seen.index(k):]
