"""Merging detections of one wrinkle: collinear, overlapping segments become one ironing target.

Perception can report one wrinkle as several pieces (a light-image segment
broken by texture or noise: measured on the six-wrinkle scenario, one 15 cm
wrinkle came back as three overlapping 5-8 cm segments, 1-2 cm apart
across and 12 deg apart in direction), and ironing each piece on its own
costs a full action each (approach, press, lift) for cloth that one press
or slide covers. Two targets are the same wrinkle when their axes are
within ``merge_angle_deg`` of each other, along their mean axis they overlap
or leave a gap of at most ``merge_gap``, and across it their mid-lines are
within ``merge_lateral`` (parallel wrinkles further apart stay apart).
Groups are closed transitively (fragments chained end to end merge into
one). The merged target runs along the most probable member's axis (its
line moved to the members' mean lateral offset) from the lowest to the
highest projection of any member's end point, so it spans every member; a
group with an end point more than ``COVER_FRACTION`` of the iron's width off
that line is not merged. Its probability is the highest of its members'.
"""

from __future__ import annotations

import math

from .config import PlannerConfig
from .targets import WrinkleTarget


COVER_FRACTION = 0.25  # a merged target's members keep within this fraction of the iron's width of its line


def _axis(w: WrinkleTarget):
    dx, dy = w.p1[0] - w.p0[0], w.p1[1] - w.p0[1]
    n = math.hypot(dx, dy)
    return (dx / n, dy / n) if n > 1e-12 else None


def point_segment_distance(p, a, b) -> float:
    """Distance from point p to the segment a-b."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    n2 = dx * dx + dy * dy
    t = 0.0 if n2 <= 1e-18 else max(0.0, min(1.0, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / n2))
    return math.hypot(p[0] - a[0] - t * dx, p[1] - a[1] - t * dy)


def _segments_distance(a: WrinkleTarget, b: WrinkleTarget) -> float:
    """Smallest distance between the two segments (0 when they cross)."""
    def cross(o, p, q):
        return (p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0])

    d1, d2 = cross(a.p0, a.p1, b.p0), cross(a.p0, a.p1, b.p1)
    d3, d4 = cross(b.p0, b.p1, a.p0), cross(b.p0, b.p1, a.p1)
    if d1 * d2 < 0 and d3 * d4 < 0:
        return 0.0
    return min(point_segment_distance(a.p0, b.p0, b.p1), point_segment_distance(a.p1, b.p0, b.p1),
               point_segment_distance(b.p0, a.p0, a.p1), point_segment_distance(b.p1, a.p0, a.p1))


def same_wrinkle(a: WrinkleTarget, b: WrinkleTarget, config: PlannerConfig) -> bool:
    """Whether ``a`` and ``b`` are detections of one wrinkle (see the module doc)."""
    ua, ub = _axis(a), _axis(b)
    if ua is None or ub is None:
        return False
    dot = ua[0] * ub[0] + ua[1] * ub[1]
    if abs(dot) < math.cos(math.radians(config.merge_angle_deg)):
        return False
    if _segments_distance(a, b) > config.merge_lateral + config.merge_gap:
        return False
    sign = 1.0 if dot >= 0 else -1.0
    u = (ua[0] + sign * ub[0], ua[1] + sign * ub[1])  # the mean axis
    n = math.hypot(*u)
    u = (u[0] / n, u[1] / n)
    nrm = (-u[1], u[0])

    def along(p) -> float:
        return (p[0] - a.p0[0]) * u[0] + (p[1] - a.p0[1]) * u[1]

    def across(p) -> float:
        return (p[0] - a.p0[0]) * nrm[0] + (p[1] - a.p0[1]) * nrm[1]

    ta = sorted((along(a.p0), along(a.p1)))
    tb = sorted((along(b.p0), along(b.p1)))
    gap = max(tb[0] - ta[1], ta[0] - tb[1])  # < 0: they overlap along the axis
    if gap > config.merge_gap:
        return False
    # beside each other across the mean axis: the lines' offsets where they overlap (or meet)
    offset_a = (across(a.p0) + across(a.p1)) / 2
    offset_b = (across(b.p0) + across(b.p1)) / 2
    return abs(offset_a - offset_b) <= config.merge_lateral


def merge_wrinkles(wrinkles: list[WrinkleTarget], config: PlannerConfig) -> list[tuple[WrinkleTarget, list[int]]]:
    """Groups of ``wrinkles`` that are one wrinkle, each as (merged target, member indices, the most
    probable first), in the order of their most probable member's index. With ``merge_lateral`` 0
    nothing is merged. Every index appears in exactly one group."""
    n = len(wrinkles)
    parent = list(range(n))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    if config.merge_lateral > 0:
        for i in range(n):
            for j in range(i + 1, n):
                if root(i) != root(j) and same_wrinkle(wrinkles[i], wrinkles[j], config):
                    parent[root(j)] = root(i)
    groups: dict[int, list[int]] = {}
    for i in range(n):
        groups.setdefault(root(i), []).append(i)
    out = []
    for members in groups.values():
        members.sort(key=lambda k: (-wrinkles[k].probability, k))
        lead = wrinkles[members[0]]
        if len(members) == 1:
            out.append((lead, members))
            continue
        u = _axis(lead)  # not None: only segments with an axis are ever grouped
        nrm = (-u[1], u[0])
        o = lead.p0
        pts = [p for k in members for p in (wrinkles[k].p0, wrinkles[k].p1)]
        ts = [(p[0] - o[0]) * u[0] + (p[1] - o[1]) * u[1] for p in pts]
        offset = sum((p[0] - o[0]) * nrm[0] + (p[1] - o[1]) * nrm[1] for p in pts) / len(pts)
        base = (o[0] + offset * nrm[0], o[1] + offset * nrm[1])
        t0, t1 = min(ts), max(ts)
        merged = WrinkleTarget((base[0] + t0 * u[0], base[1] + t0 * u[1]), (base[0] + t1 * u[0], base[1] + t1 * u[1]),
                               max(wrinkles[k].probability for k in members),
                               max((wrinkles[k].height for k in members if wrinkles[k].height is not None),
                                   default=None))
        if max(point_segment_distance(p, merged.p0, merged.p1) for p in pts) > COVER_FRACTION * config.iron_width:
            out += [(wrinkles[k], [k]) for k in members]  # too far apart across the sole to iron as one
            continue
        out.append((merged, members))
    out.sort(key=lambda g: g[1][0])
    return out
