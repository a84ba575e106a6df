"""The ironing planner: wrinkles in, checked and ordered iron actions out (paper, "Ironing path planning").

Choices where the paper leaves one (each measured or argued in docs/control.md):

- A wrinkle longer than ``split_factor`` (2) x the iron's length is cut into
  the fewest equal pieces no longer than that.
- A piece shorter than ``static_fraction`` (70%) of the iron's length is a
  static press at its midpoint, its long axis on the piece: with the
  fraction at most 1 the whole piece lies on the sole's axis within half
  its length of the centre, i.e. under the sole (the V narrows only
  across the axis), so one press covers all of it.
- Otherwise a slide of the sole's centre along the piece that starts and
  ends ``PlannerConfig.overrun`` (half the iron's length) beyond its ends.
  Why: a point stays under the sole while the centre is within half the
  iron's length of it, so a slide from end to end gives the ends only half
  a pass (measured: a 50 cm wrinkle ironed end to end kept ~13 cm at each
  of its two pieces' ends for another iteration). With the overrun every
  point of the piece gets one full pass. The overrun is shortened, never
  the piece, where it would leave the work area or the reach (the sole
  flat at press depth along it, at lift height over the new end) or, given
  the analysis' bumps (``avoid``), run the sole into a bump's keep-out; the
  action's ``covers`` keeps the piece itself.
- Keep-out (``avoid``): the sole never comes within ``keep_out_sigmas`` of
  a bump's sigmas (grown by ``keep_out_margin``) of its centre, whatever the
  bump's height: ironing a bump flattens it into a crease
  (:mod:`.footprint`). A piece whose sole would enter a keep-out is moved
  under the sole rather than dropped: a press's centre shifts along and
  across the piece (the whole piece kept inside the sole's outline, 1 cm
  from its edge), a slide shifts sideways; the smallest shift that clears
  wins. Only a piece no shift can clear is rejected (check ``keep_out``).
- The iron's long axis lies along the piece. On a slide its V-point leads
  (yaw = direction of motion), so the direction is part of the plan: the
  optimiser picks it among the directions that are reachable. On a press
  the V-point faces away from the robot, or towards it when only that is
  reachable (both lie on the wrinkle's axis). With the controller, each action
  is then done the quicker way round (:mod:`.iteration`).
- Checks: both ends inside the work area (sole centre), and, with a
  ``reach`` model, the sole flat at press depth every ``reach_step`` along
  the piece plus at lift height over both ends. A piece that fails is
  dropped into ``plan.rejected`` with the reason; it is never moved or clipped.
- Wrinkles below the ironing threshold are listed in ``rejected`` too.
- A wrinkle still seen where ``iron_tries`` (2) earlier iterations ironed it (``ironed``: each of its
  ends and its midpoint within ``IRONED_TOLERANCE`` of a piece that many of them ironed) is rejected (check
  ``tried``): a true wrinkle keeps under a tenth of its height after one press or slide, so what
  two passes left standing is a print, a seam or a fold the iron cannot flatten, and a third pass
  would cost the same for nothing.
- Passes (``PlannerConfig.repass_height`` / ``repass_slide_height``): a wrinkle that stands at least that
  high in the scan's fused height map (``WrinkleTarget.height``) is ironed twice in one contact -- a press
  held twice as long, a slide there and back (V-point leading out, trailing back; the action then leaves the cloth where it began,
  ``IronAction.exit``, which the order counts) -- instead of once and again in a later iteration.
- Detections of one wrinkle (collinear, overlapping or nearly touching) are
  ironed as one target (:mod:`.merge`): the action names the most probable
  one in ``wrinkle`` and the others in ``also`` (a group that is rejected
  lists each member in ``rejected``). A merged target that would leave the
  work area is not merged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from drivers.rig import Rig

import numpy as np

from . import ordering
from .actions import IronAction, Rejected
from .checks import Reach, Rect, sample_segment
from .config import PlannerConfig
from .footprint import first_intrusion, inside_polygon, placed, swept_sole
from .merge import merge_wrinkles, point_segment_distance
from .surface import LIFT_HEIGHT
from .targets import WrinkleTarget

COVER_MARGIN = 0.01  # m: a shifted press keeps the whole piece this far inside the sole's outline
SHIFT_STEPS = 3  # shifts tried each way along and across (the largest one keeps the piece under the sole)


@dataclass(frozen=True)
class IroningPlan:
    """Actions in execution order, what was dropped, the travel figures (metres of lifted transit) and, when
    planned with the controller, ``steps``: what the robot does, with each motion.

    ``optimal_travel`` is the exact optimum when it was computable (at most
    ``ordering.EXACT_LIMIT`` actions), else None; ``ratio_to_optimal`` is
    ``travel / optimal_travel`` (1.0 when there is nothing to travel).
    """

    actions: tuple[IronAction, ...]
    rejected: tuple[Rejected, ...] = ()
    order: str = "optimal"
    travel: float = 0.0
    greedy_travel: float = 0.0
    optimal_travel: float | None = 0.0
    exact: bool = True
    steps: tuple = ()  # with the controller: (action, motion) in order, the iron's park last
    surface: object = None  # the ClothSurface the motions keep the iron above (None: not planned with motions)
    # other orders worth timing with the controller: (actions, travel) each (order "optimal": the greedy tour
    # when it differs); plan_iteration keeps the quickest in robot time (skills/planning/iteration.py)
    alternatives: tuple = ()

    def sequence(self) -> list[tuple]:
        """(action, motion or None) in execution order: ``steps``, or the actions without motions."""
        return list(self.steps) if self.steps else [(a, None) for a in self.actions]

    @property
    def ratio_to_optimal(self) -> float | None:
        if self.optimal_travel is None:
            return None
        if self.optimal_travel <= 1e-12:
            return 1.0
        return self.travel / self.optimal_travel

    def as_dict(self) -> dict:
        """JSON-ready summary for run reports."""
        return {"order": self.order, "actions": [a.as_dict() for a in self.actions],
                "rejected": [r.as_dict() for r in self.rejected], "travel": self.travel,
                "greedy_travel": self.greedy_travel, "optimal_travel": self.optimal_travel,
                "ratio_to_optimal": self.ratio_to_optimal, "exact": self.exact}

    @property
    def greedy_ratio(self) -> float | None:
        """Greedy travel over the optimum (None when the optimum is not computable)."""
        if self.optimal_travel is None:
            return None
        return 1.0 if self.optimal_travel <= 1e-12 else self.greedy_travel / self.optimal_travel


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


def split_wrinkle(w: WrinkleTarget, max_length: float) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """The fewest equal pieces of ``w`` each at most ``max_length`` long, from p0 to p1."""
    n = max(1, math.ceil(w.length / max_length - 1e-9))
    (x0, y0), (x1, y1) = w.p0, w.p1
    pts = [(x0 + (x1 - x0) * k / n, y0 + (y1 - y0) * k / n) for k in range(n + 1)]
    return list(zip(pts[:-1], pts[1:]))


def make_action(p0, p1, config: PlannerConfig, *, wrinkle: int = 0, piece: int = 0, probability: float = 1.0,
                forward_yaw: float = math.pi / 2) -> IronAction:
    """The action for one piece: static press or slide from ``p0`` to ``p1``.

    ``forward_yaw`` is the direction away from the robot: a press's V-point faces that way.
    """
    length = math.hypot(p1[0] - p0[0], p1[1] - p0[1])
    axis = math.atan2(p1[1] - p0[1], p1[0] - p0[0]) if length > 0 else forward_yaw
    p0, p1 = (float(p0[0]), float(p0[1])), (float(p1[0]), float(p1[1]))
    if length < config.static_fraction * config.iron_length:
        mid = ((p0[0] + p1[0]) / 2, (p0[1] + p1[1]) / 2)
        ahead = math.cos(axis - forward_yaw) >= 0
        yaw = axis if ahead else axis + math.pi
        covers = (p0, p1) if ahead else (p1, p0)
        return IronAction("static", mid, mid, _wrap(yaw), config.press_depth, config.press_time,
                          config.slide_speed, wrinkle, piece, probability, covers)
    return IronAction("slide", p0, p1, _wrap(axis), config.press_depth, config.press_time,
                      config.slide_speed, wrinkle, piece, probability, (p0, p1))


def _footprint(a: IronAction, config: PlannerConfig, start=None, end=None) -> np.ndarray:
    """The area the sole's rectangle covers on the contact path of ``a`` (or from ``start`` to ``end``)."""
    return swept_sole(a.start if start is None else start, a.end if end is None else end, a.yaw,
                      config.iron_length, config.iron_width)


def _keep_out_failure(a: IronAction, config: PlannerConfig, avoid) -> str | None:
    """Why the sole on ``a``'s contact path would enter a bump's keep-out, or None."""
    hit = first_intrusion(_footprint(a, config), avoid, config.keep_out_sigmas, config.keep_out_margin)
    if hit is None:
        return None
    k, d = hit
    return (f"the sole would come within {d:.1f} sigma of bump {k} (keep-out {config.keep_out_sigmas:g} sigma: "
            "ironing a bump creases it)")


def _run_out(p, d, yaw: float, limit: float, config: PlannerConfig, reach: Reach | None, avoid=()) -> float:
    """How far (m, at most ``limit``) the sole centre can run from ``p`` along unit ``d``: in reach
    (flat at press depth all along, at lift height over the far point, from which it lifts) and
    out of the keep-out of every bump of ``avoid``."""
    if limit <= 1e-9:
        return 0.0
    if reach is None and not avoid:
        return limit
    n = max(1, math.ceil(limit / min(config.reach_step, 0.03) - 1e-9))
    best = 0.0
    for k in range(1, n + 1):
        t = limit * k / n
        q = (p[0] + t * d[0], p[1] + t * d[1])
        swept = swept_sole(p, q, yaw, config.iron_length, config.iron_width)
        if avoid and first_intrusion(swept, avoid, config.keep_out_sigmas, config.keep_out_margin) is not None:
            break
        if reach is None:
            best = t
            continue
        if not reach.check_iron(q, yaw, -config.press_depth).ok:
            break
        if reach.check_iron(q, yaw, LIFT_HEIGHT).ok:
            best = t
    return best


def extend_slide(a: IronAction, config: PlannerConfig, area: Rect, reach: Reach | None = None,
                 avoid=()) -> IronAction:
    """``a`` (a slide whose start/end are its piece's ends, or shifted beside them) run ``config.overrun`` past
    both ends.

    Each overrun is shortened to stay in ``area``, with ``reach`` reachable, and out of the keep-out of the
    bumps of ``avoid`` (``BumpTarget`` s) -- see the module doc; the piece itself is kept in ``covers``.
    A press is returned unchanged.
    """
    if a.kind != "slide":
        return a
    p0, p1 = a.start, a.end
    length = math.hypot(p1[0] - p0[0], p1[1] - p0[1])
    u = ((p1[0] - p0[0]) / length, (p1[1] - p0[1]) / length)
    back_dir = (-u[0], -u[1])
    avoid = list(avoid or ())
    back = _run_out(p0, back_dir, a.yaw, min(config.overrun, area.exit_distance(p0, back_dir)), config, reach,
                    avoid)
    ahead = _run_out(p1, u, a.yaw, min(config.overrun, area.exit_distance(p1, u)), config, reach, avoid)
    start = (p0[0] - back * u[0], p0[1] - back * u[1])
    end = (p1[0] + ahead * u[0], p1[1] + ahead * u[1])
    return replace(a, start=start, end=end, covers=a.target)


def shifted(a: IronAction, along: float, across: float) -> IronAction:
    """``a`` with its contact path moved ``along`` / ``across`` its yaw (m); ``covers`` keeps the piece."""
    c, s = math.cos(a.yaw), math.sin(a.yaw)
    dx, dy = along * c - across * s, along * s + across * c
    return replace(a, start=(a.start[0] + dx, a.start[1] + dy), end=(a.end[0] + dx, a.end[1] + dy), covers=a.target)


def _shifts(a: IronAction, config: PlannerConfig, shape: np.ndarray) -> list[tuple[float, float]]:
    """Offsets (along, across) of the sole that keep ``a``'s whole piece under it, smallest first (0, 0 first)."""
    width = config.iron_width / 2 - COVER_MARGIN
    acrosses = [width * k / SHIFT_STEPS for k in range(-SHIFT_STEPS, SHIFT_STEPS + 1)]
    if a.kind == "slide":
        alongs = [0.0]
    else:
        reach_along = max(0.0, config.iron_length / 2 - a.target_length / 2 - COVER_MARGIN)
        alongs = [reach_along * k / SHIFT_STEPS for k in range(-SHIFT_STEPS, SHIFT_STEPS + 1)]
    out = []
    for along in alongs:
        for across in acrosses:
            if a.kind == "static":
                sole = placed(shape, (a.start[0] + along * math.cos(a.yaw) - across * math.sin(a.yaw),
                                      a.start[1] + along * math.sin(a.yaw) + across * math.cos(a.yaw)), a.yaw)
                if not all(inside_polygon(sole, p, COVER_MARGIN) for p in a.target):
                    continue
            out.append((along, across))
    out.sort(key=lambda o: (math.hypot(*o), abs(o[1]), o))
    return out


def _place(a: IronAction, config: PlannerConfig, area: Rect, reach: Reach | None, avoid, shape):
    """The runnable variants of ``a`` (each direction at most once; for a press the first that works), as
    (variants, None, None), or ([], check, reason) from the first failure of ``a`` as planned.

    Each direction is tried as planned, then -- when that leaves the work area or enters a keep-out --
    with the sole shifted (:func:`_shifts`): the first placement inside the work area, out of every
    keep-out and in reach wins; its overrun is then added (:func:`extend_slide`).
    """
    failures: list[tuple[str, str]] = []
    variants = []
    for base in (a, a.reversed()):
        offsets = [(0.0, 0.0)] + [o for o in _shifts(base, config, shape) if o != (0.0, 0.0)]
        for along, across in offsets:
            v = base if (along, across) == (0.0, 0.0) else shifted(base, along, across)
            outside = [p for p in (v.start, v.end) if not area.contains(p)]
            if outside:
                failures.append(("work_area", f"({outside[0][0]:.3f}, {outside[0][1]:.3f}) is outside the work "
                                              f"area {list(area.min)}..{list(area.max)}"))
                continue
            why = _keep_out_failure(v, config, avoid) if avoid else None
            if why is not None:
                failures.append(("keep_out", why))
                continue
            why = _reach_failure(v, config, reach) if reach is not None else None
            if why is not None:
                failures.append(("reach", why))
                if (along, across) == (0.0, 0.0):
                    break  # in the work area and clear of the bumps but out of reach: shifting is no cure
                continue
            variants.append(extend_slide(v, config, area, reach, avoid))
            break
        if variants and a.kind == "static":
            break  # a press's direction does not change the travel
    if variants:
        return variants, None, None
    check, why = failures[0]
    if check == "keep_out" and len(failures) > 1:
        why += "; with the sole shifted (the wrinkle kept under it) " + (
            "it still would" if all(c == "keep_out" for c, _ in failures) else
            next(r for c, r in failures[1:] if c != "keep_out"))
    return [], check, why


def _reach_failure(a: IronAction, config: PlannerConfig, reach: Reach) -> str | None:
    """Why ``a`` cannot be done as it stands, or None."""
    checks = [(p, -config.press_depth) for p in sample_segment(a.start, a.end, config.reach_step)]
    checks += [(a.start, LIFT_HEIGHT), (a.end, LIFT_HEIGHT)]  # the least lift: more over a bump (the motion's check)
    for p, z in checks:
        r = reach.check_iron(p, a.yaw, z)
        if not r.ok:
            return (f"iron arm cannot reach ({p[0]:.3f}, {p[1]:.3f}) at z {z:+.3f} with yaw "
                    f"{math.degrees(a.yaw):.0f} deg ({r.describe()})")
    return None


IRONED_TOLERANCE = 0.02  # m: a detection this near a piece ironed before is of the same place (merge_gap)


def times_ironed(w: WrinkleTarget, ironed) -> int:
    """How often the earlier iterations ``ironed`` (each a tuple of (p0, p1) pieces) ironed where the wrinkle
    ``w`` lies: the fewest iterations with a piece within :data:`IRONED_TOLERANCE` of one of its ends or its
    midpoint (a detection shifted along the line since is still on it). An end of a wrinkle that was not
    detected then (and so not ironed) is on none of them."""
    mid = (0.5 * (w.p0[0] + w.p1[0]), 0.5 * (w.p0[1] + w.p1[1]))
    return min(sum(any(point_segment_distance(p, a, b) <= IRONED_TOLERANCE for a, b in pieces) for pieces in ironed)
               for p in (w.p0, mid, w.p1))


def plan_ironing(wrinkles: list[WrinkleTarget], config: PlannerConfig | None = None, rig: Rig | None = None, *,
                 order: str = "optimal", reach: Reach | None = None, work_area=None,
                 start=None, avoid=None, ironed=()) -> IroningPlan:
    """Plan the ironing of ``wrinkles`` (table frame).

    Args:
        wrinkles: the targets, e.g. ``WrinkleTarget.from_analysis(analysis)``.
        config: defaults to ``PlannerConfig.for_rig(rig)``.
        rig: the rig (iron size, work area, robot placement); default ``Rig()``.
        order: "optimal" (exact up to 10 actions, greedy + local search beyond) or
            "greedy" (the paper's rule from the most probable wrinkle).
        reach: a reachability model (``BaxterController.reach``); None checks the work area only.
        work_area: a :class:`Rect` or ``{min, max}``; default the rig's.
        start: the iron's xy before the first action, counted in the travel if given.
        avoid: bumps (``BumpTarget`` s, any height) whose keep-out the sole never enters (a piece is
            shifted under the sole to clear one, else rejected); None: no such check.
        ironed: per earlier iteration, the pieces of wrinkle it ironed ((p0, p1) each;
            :func:`skills.planning.iteration.ironings_tried`).

    Returns:
        An :class:`IroningPlan`. Raises ValueError for an unknown ``order``.
    """
    if order not in ("optimal", "greedy"):
        raise ValueError(f"order must be 'optimal' or 'greedy', not {order!r}")
    rig = rig or Rig()
    config = config or PlannerConfig.for_rig(rig)
    area = Rect.of(work_area) if work_area is not None else Rect(rig.work_area_min, rig.work_area_max)
    forward = float(rig.robot_base_yaw)
    rejected: list[Rejected] = []
    accepted: list[list[IronAction]] = []  # per action: its runnable variants (one or two)
    eligible = []
    avoid = list(avoid or ())
    shape = rig.iron.footprint()
    for wi, w in enumerate(wrinkles):
        if not config.thresholds.irons(w.probability):
            rejected.append(Rejected(f"wrinkle {wi}", f"probability {w.probability:.2f} is below the ironing "
                                     f"threshold {config.thresholds.iron_probability:.2f}", check="threshold"))
        else:
            eligible.append(wi)
    groups = []
    for target, members in merge_wrinkles([wrinkles[i] for i in eligible], config):
        idx = [eligible[m] for m in members]
        if len(idx) > 1 and not all(area.contains(p) for p in (target.p0, target.p1)):
            groups += [(wrinkles[i], [i]) for i in idx]  # merged it would leave the work area: keep them apart
        else:
            groups.append((target, idx))
    groups.sort(key=lambda g: g[1][0])
    for w, idx in groups:
        wi, others = idx[0], tuple(sorted(idx[1:]))
        passes = times_ironed(w, ironed)
        if passes >= config.iron_tries:
            rejected.append(Rejected(f"wrinkle {wi}", f"still seen (P {w.probability:.2f}) where {passes} earlier "
                                     "iterations ironed it: ironing does not remove it (a print, a seam, or a fold "
                                     "the iron cannot flatten)", check="tried"))
            rejected += [Rejected(f"wrinkle {k}", f"the same wrinkle as wrinkle {wi} (merged detections)",
                                  check="merged") for k in others]
            continue
        planned_before = len(accepted)
        reasons = []
        pieces = split_wrinkle(w, config.split_factor * config.iron_length)
        for pi, (p0, p1) in enumerate(pieces):
            name = f"wrinkle {wi}" + (f" piece {pi}" if len(pieces) > 1 else "")
            a = make_action(p0, p1, config, wrinkle=wi, piece=pi if len(pieces) > 1 else 0,
                            probability=w.probability, forward_yaw=forward)
            a = replace(a, also=others, passes=config.passes_for(a.kind, w.height), height=w.height)
            variants, check, why = _place(a, config, area, reach, avoid, shape)
            if not variants:
                reasons.append(why)
                rejected.append(Rejected(name, why, a, check))
                continue
            accepted.append(variants)
        if len(accepted) == planned_before:
            for k in others:
                rejected.append(Rejected(f"wrinkle {k}", f"the same wrinkle as wrinkle {wi} (merged detections): "
                                         f"{reasons[0]}", check="merged"))
    options = [[(v.start, v.exit) for v in vs] for vs in accepted]
    if not accepted:
        return IroningPlan((), tuple(rejected), order, 0.0, 0.0, 0.0, True)
    first = max(range(len(accepted)), key=lambda i: (accepted[i][0].probability, -i))
    g_tour = ordering.greedy(options, first, start)
    g_len = ordering.travel(g_tour, options, start)
    exact = len(accepted) <= ordering.EXACT_LIMIT
    if exact:
        o_tour = ordering.exact(options, start)
    else:
        o_tour = ordering.improve(g_tour, options, start)
    o_len = ordering.travel(o_tour, options, start)
    tour = g_tour if order == "greedy" else o_tour
    actions = tuple(accepted[i][b] for i, b in tour)
    alternatives = ()
    if order == "optimal" and g_tour != o_tour:
        alternatives = ((tuple(accepted[i][b] for i, b in g_tour), g_len),)
    return IroningPlan(actions, tuple(rejected), order, ordering.travel(tour, options, start), g_len,
                       o_len if exact else None, exact, alternatives=alternatives)
