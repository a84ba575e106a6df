"""One iteration of the mission as a plan: pull the bumps, or iron the wrinkles, and say what is left.

:func:`plan_iteration` is the one place the mission's choice is made; ``PlanActions`` (the mission)
and ``ironing plan`` both call it, so they plan the same:

1. Bumps above the pulling threshold are pulled first (ironing a bump flattens it into a crease, the
   paper's Fig. 3): if any pull can be planned, the iteration pulls (and irons nothing: the next
   scan sees the cloth after the pulls).
2. Otherwise -- nothing to pull, or no bump can be pulled -- the wrinkles are ironed, every one the
   sole can reach without entering the keep-out of a bump still standing (any height): "do
   everything possible".
3. What this plan does not act on is ``left``, each item with why and which check refused it:
   bumps that cannot be pulled, wrinkles that cannot be ironed (out of reach, in a keep-out,
   outside the work area, refused by the controller, still seen where ``iron_tries`` earlier iterations
   ironed it). Wrinkles below the threshold and duplicate detections of one wrinkle are not left.

With ``motions`` (the controller) every action gets its motion here, in order, from the start
posture: what the plan says is what the robot will do (``IroningPlan.motions``,
``PullPlan.motions``), and an action the controller refuses is in ``left`` before anything moves.
After the ironing the iron goes back to its park (``park``): out of the camera's view for the next
scan, and the next plan starts from the same posture.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from drivers.rig import Rig

from .actions import IronAction, ParkAction, Rejected
from .checks import Reach
from .config import PlannerConfig
from .footprint import inside_polygon, placed
from .ironing import COVER_MARGIN, IroningPlan, plan_ironing
from .pulls import PullPlan, plan_pulls
from .surface import ClothSurface
from .targets import Targets


@dataclass(frozen=True)
class Left:
    """Something the plan leaves on the cloth: ``what`` ("bump 0", "wrinkle 3"), ``why``, and the ``check``
    that refused it (:data:`skills.planning.actions.CHECKS`)."""

    what: str
    why: str
    check: str

    def as_dict(self) -> dict:
        return {"what": self.what, "why": self.why, "check": self.check}


@dataclass(frozen=True)
class IterationPlan:
    """What one iteration does with an analysis: ``kind`` "pull" (``pulls`` has actions), "iron" (``ironing``
    has actions) or "none"; ``left`` what it will not act on; ``surface`` the cloth's bound the motions keep
    above (also what the executing behaviour watches)."""

    kind: str
    pulls: PullPlan | None
    ironing: IroningPlan | None
    left: tuple[Left, ...]
    surface: ClothSurface

    def as_dict(self) -> dict:
        return {"kind": self.kind, "left": [item.as_dict() for item in self.left]}


# rejections that are not "left": below the threshold (nothing to do), merged (ironed as another wrinkle)
NOT_LEFT = ("threshold", "merged")


def _left(rejected) -> list[Left]:
    return [Left(r.what, r.reason, r.check) for r in rejected if r.check not in NOT_LEFT]


def plan_iteration(targets: Targets, config: PlannerConfig, rig: Rig, *, order: str = "optimal",
                   reach: Reach | None = None, motions=None, start=None, park: bool = True,
                   tried=(), ironed=()) -> IterationPlan:
    """The plan of one iteration (see the module doc).

    Args:
        targets: the analysis' (``Targets.of(analysis)``).
        config: the planner settings; its thresholds are the analysis' (``PlannerConfig.for_analysis``).
        reach: the reachability model (``controller.reach``); None checks the work area only.
        motions: the controller; with it every action gets its motion from ``start`` (default: home).
        start: the 14 joint positions the robot is at (with ``motions``).
        park: end the ironing with the iron back at its park.
        tried: (bump as it was, pull done) of the earlier iterations (:func:`pulls_tried`).
        ironed: the pieces of wrinkle each earlier iteration ironed (:func:`ironings_tried`).
    """
    surface = ClothSurface.of(targets.bumps)
    if motions is not None:
        start = motions.home_configuration() if start is None else np.asarray(start, float)
    pulls = None
    left: list[Left] = []
    if targets.bumps_to_pull():
        pulls = plan_pulls(list(targets.bumps), targets.cloth, config, rig, reach=reach,
                           motions=None if motions is None else _WithSurface(motions, surface), start=start,
                           tried=tried)
        pulls = replace(pulls, surface=surface)
        left += _left(pulls.rejected)
        if pulls.actions:
            return IterationPlan("pull", pulls, None, tuple(left), surface)
    wrinkles = list(targets.wrinkles)
    if not targets.wrinkles_to_iron():
        return IterationPlan("none", pulls, None, tuple(left), surface)
    iron_xy = None
    if motions is not None:
        iron_xy = tuple(float(v) for v in motions.soleplate_pose(start)[:2, 3])
    ironing = plan_ironing(wrinkles, config, rig, order=order, reach=reach, start=iron_xy,
                           avoid=list(targets.bumps), ironed=ironed)
    if motions is not None:
        ironing = _quickest_order(ironing, _WithSurface(motions, surface), start, rig, park)
    ironing = replace(ironing, surface=surface, alternatives=())
    left += _left(ironing.rejected)
    return IterationPlan("iron" if ironing.actions else "none", pulls, ironing, tuple(left), surface)


def pulls_tried(history) -> list[tuple]:
    """(bump as the analysis saw it, pull) of every pull planned in earlier iterations, from their details
    (``{"analysis", "pull_plan"}`` mappings, as ``EndIteration`` keeps them)."""
    out = []
    for detail in history or ():
        plan, analysis = detail.get("pull_plan"), detail.get("analysis")
        if plan is None or analysis is None:
            continue
        bumps = Targets.of(analysis).bumps
        out += [(bumps[a.bump], a) for a in plan.actions if a.bump < len(bumps)]
    return out


def ironings_tried(history) -> list[tuple]:
    """Per earlier iteration that ironed, the pieces of wrinkle its actions ironed (``IronAction.target``
    of each action done), from their details (``{"iron_plan", "done"}`` mappings, as ``EndIteration`` keeps
    them; without ``done``, every action planned)."""
    out = []
    for detail in history or ():
        plan = detail.get("iron_plan")
        if plan is None:
            continue
        done = detail.get("done")
        labels = None if done is None else {d.get("action") for d in done}
        pieces = tuple(a.target for a in plan.actions if labels is None or a.label in labels)
        if pieces:
            out.append(pieces)
    return out


class _WithSurface:
    """The controller with the iteration's cloth surface given to every motion."""

    def __init__(self, motions, surface: ClothSurface):
        self._motions, self._surface = motions, surface

    def trajectory_for(self, action, q, **kw):
        return self._motions.trajectory_for(action, q, surface=self._surface, **kw)

    def home_configuration(self):
        return self._motions.home_configuration()

    def blend_steps(self, before, after):
        blend = getattr(self._motions, "blend_steps", None)
        return None if blend is None else blend(before, after, self._surface)


# m: when the step after an ironing action (the next action's approach, or the iron's park) cannot be one
# straight joint-space move from where that action ended, or is refused there, that action is planned again
# with its lift ending each of these higher, and the step from there; the quickest pair is kept (:func:`_look_ahead`)
LOOKAHEAD_LIFTS = (0.01, 0.02)


def _ironing_motions(plan: IroningPlan, motions, start, rig: Rig, park: bool) -> IroningPlan:
    """``plan`` with each action's motion in order from ``start``, each done the quicker way round
    (:func:`_motion_of`). Each step after an ironing action may have that action's lift raised
    (:func:`_look_ahead`): an action refused from where the last one ended is first tried that way. One still
    refused is tried from the iron's park (a :class:`ParkAction` step first, which costs a park and a longer
    approach): which pose the arm comes from decides which IK branch it is on. Only an action none of these
    can do is rejected (check ``motion``, with the refusal from where it was planned); the next one starts
    where the last step ended."""
    q = start
    steps, rejected = [], list(plan.rejected)
    back = ParkAction(rig.iron.arm)
    shape = rig.iron.footprint()
    prev = None  # (index in steps, start posture) of the ironing action the next step follows directly
    for a in plan.actions:
        found, first = _motion_of(a, q, motions, shape)
        if prev is not None:
            if found is None:  # refused from there: either way round from the last action lifted higher?
                def plan_next(q1, a=a):
                    return _motion_of(a, q1, motions, shape)[0]
            else:
                def plan_next(q1, chosen=found[0]):  # the same way round as chosen
                    m = motions.trajectory_for(chosen, q1, iron_on_rest=False)
                    return (chosen, m) if m.ok else None
            found = _look_ahead(steps, prev, found, plan_next, motions)
            q = steps[prev[0]][1].final_positions  # where the last action now ends (its lift may be raised)
        if found is None:
            parked = motions.trajectory_for(back, q, iron_on_rest=False)
            if parked.ok:
                found, _ = _motion_of(a, parked.final_positions, motions, shape)
                if found is not None:
                    steps.append((back, parked))
                    q = parked.final_positions
        if found is None:
            rejected.append(Rejected(_name(a), f"the controller refused it: {first.reason}", a, check="motion"))
            continue
        prev = (len(steps), q)
        steps.append(found)
        q = found[1].final_positions
    if park and steps:
        m = motions.trajectory_for(back, q, iron_on_rest=False)
        if m.ok:
            if prev is not None:
                def park_from(q1):
                    p = motions.trajectory_for(back, q1, iron_on_rest=False)
                    return (back, p) if p.ok else None
                m = _look_ahead(steps, prev, (back, m), park_from, motions)[1]
            steps.append((back, m))
    _blend_steps(steps, motions)
    return replace(plan, actions=tuple(a for a, _ in steps if isinstance(a, IronAction)), rejected=tuple(rejected),
                   steps=tuple(steps))


def _blend_steps(steps: list, motions) -> None:
    """Each ironing action's lift blended into the next step's transit (the next action's approach, the iron's
    park: ``motions.blend_steps``, :mod:`skills.control.blend`), in place, once the steps are chosen: the transit
    starts while the lift still rises, and the two are sent as one trajectory. A controller without it, or a pair
    no blend keeps checked, is left as it is."""
    blend = getattr(motions, "blend_steps", None)
    if blend is None:
        return
    for k in range(len(steps) - 1):
        (a, before), (b, after) = steps[k], steps[k + 1]
        if not isinstance(a, IronAction):
            continue
        joined = blend(before, after)
        if joined is not None:
            steps[k], steps[k + 1] = (a, joined[0]), (b, joined[1])


def _quickest_order(plan: IroningPlan, motions, start, rig: Rig, park: bool) -> IroningPlan:
    """``plan`` with its motions (:func:`_ironing_motions`), or one of its ``alternatives`` (other orders of the
    same actions) with theirs when that leaves fewer actions undone, or as many and takes less robot time.

    Why: the order minimises the iron's lifted xy travel, and robot time follows it only loosely: an approach
    whose straight joint-space line dips below the floor or tilts the sole into the cloth's margin costs
    1-2.5 s more than a straight one of the same length (25 random press-to-press approaches: straight ones
    0.60 s + 1.66 s/m + 0.19 s/rad of yaw, residual 0.13 s; 5 of 25 not straight, 2.3 s on average), and
    which transits do is known only from the motions."""
    best = _ironing_motions(plan, motions, start, rig, park)
    for actions, travel in plan.alternatives:
        other = _ironing_motions(replace(plan, actions=actions, travel=travel), motions, start, rig, park)
        if (len(other.rejected), _robot_time(other)) < (len(best.rejected), _robot_time(best) - 1e-6):
            best = other
    return best


def _robot_time(plan: IroningPlan) -> float:
    return sum(m.duration for _, m in plan.steps)


def _straight(motion) -> bool | None:
    """Whether ``motion``'s first segment is one straight joint-space move (None: the motion does not say)."""
    segments = getattr(motion, "segments", None)
    test = getattr(segments[0], "straight_in_joint_space", None) if segments else None
    return None if test is None else bool(test())


def _look_ahead(steps: list, prev, found, plan_next, motions):
    """The step after the ironing action ``steps[prev[0]]`` (which starts at posture ``prev[1]``): ``found``, that
    step planned from where the action ends (None: refused there), or the quickest of it and the pairs with that
    action's lift ending each of :data:`LOOKAHEAD_LIFTS` higher and the step planned again from there
    (``plan_next(q)``: the step or None). The raised pairs are planned only when ``found`` is None or its
    first segment is not one straight joint-space move, and the search stops at the first raised pair whose
    step is (higher only lengthens the lift). ``steps[prev[0]]`` is replaced when a raised pair wins; None
    when no pair can do the step.

    Why: between two postures at lift height the straight joint-space line often bows below the transit
    floor or tilts a corner of the sole into the cloth's margin, and the routes over it stop on the way or
    bend (or the IK branch reached refuses the next action); from 1-2 cm higher the straight line often
    keeps clear (the controller's ``HIGHER_DESCENTS`` do the same at the other end), and the longer lift
    costs less."""
    k, q_prev = prev
    action, before = steps[k]
    if found is not None:
        straight = _straight(found[1])
        if straight is None or straight:  # (a controller whose motions do not say: nothing to compare)
            return found
        best = (before.duration + found[1].duration, None, found)
    else:
        best = (math.inf, None, None)
    for extra in LOOKAHEAD_LIFTS:
        higher = motions.trajectory_for(action, q_prev, iron_on_rest=False, lift_extra=extra)
        if not higher.ok:
            continue
        after = plan_next(higher.final_positions)
        if after is not None and higher.duration + after[1].duration < best[0] - 1e-9:
            best = (higher.duration + after[1].duration, higher, after)
            if _straight(after[1]) is not False:
                break  # straight from there (or the motion does not say): higher only lengthens the lift
    if best[1] is not None:
        steps[k] = (action, best[1])
    return best[2]


def _motion_of(a: IronAction, q, motions, shape):
    """((action, motion), None) for ``a`` from ``q``, or (None, the refusal of ``a``).

    It is also tried turned round (:meth:`IronAction.reversed`: a slide run the other way sweeps the same
    area between the same ends; a press keeps its centre and keep-out rectangle, and is turned only when its
    piece stays under the sole's outline ``shape``) and the quicker of the two is taken:
    the sole's turn between two actions is the wrist's, and it dominates short transits (measured from a
    press 10 cm away: approach 0.69 s at the same yaw, 1.21 s turned 90 deg, 1.93 s turned 180 deg)."""
    first = motions.trajectory_for(a, q, iron_on_rest=False)
    found = [(a, first)] if first.ok else []
    turned = a.reversed()
    if a.kind == "slide" or all(inside_polygon(placed(shape, turned.start, turned.yaw), p, COVER_MARGIN)
                                  for p in turned.target):
        m = motions.trajectory_for(turned, q, iron_on_rest=False)
        if m.ok:
            found.append((turned, m))
    if not found:
        return None, first
    return min(found, key=lambda step: step[1].duration), None


def _name(a: IronAction) -> str:
    return f"wrinkle {a.wrinkle}" + (f" piece {a.piece}" if a.piece else "")
