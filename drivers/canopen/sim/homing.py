"""Where each CiA 402 homing method (0x6098) puts the home position, and the moves that get there.

CiA 402 (IEC 61800-7-201, homing mode) defines the methods by the signal
they home on; an overview table of the same numbering is in, e.g.,
Bonfiglioli's ACTIVE Cube "Positioning" application manual, section 5.2:

- 1 / 2: the negative / positive limit switch, then the first index pulse
  beyond it; 17 / 18: the limit switch's edge itself;
- 3, 4 / 19, 20: a *positive* home switch (active on the positive side of
  its edge): 3 homes at the index pulse on the negative side of the edge,
  4 on the positive side; 19 / 20 at the edge;
- 5, 6 / 21, 22: a *negative* home switch (active on the negative side of
  its edge): 5 at the index on the positive side, 6 on the negative side;
  21 / 22 at the edge;
- 7..14 / 23..30: a home switch active over part of the travel (a cam),
  with a limit switch to reverse at (7..10: initial move positive, positive
  limit switch; 11..14: negative, negative limit switch): 7 and 14 home at
  the index on the negative side of the cam's lower edge, 8 and 13 on its
  positive side, 9 and 12 on the negative side of the upper edge, 10 and 11
  on its positive side; 23..30 at the edges (23, 24, 29, 30: lower;
  25..28: upper);
- 33 / 34: the next index pulse in the negative / positive direction;
- 35 (and 37 in later editions): the current position, without moving;
- 0, 15, 16, 31, 32, 36 and negative (manufacturer) methods: none here.

:func:`plan` gives the home position of a method for an axis at ``x`` with
its :class:`AxisSwitches`, and the moves towards it: a leg at the "search for
switch" speed (0x6099:1) to the switch (via a limit switch when the method's
first direction leads away from it), then a leg at the "search for zero"
speed (0x6099:2) to the edge or index. The legs are straight moves between
the points where the method's signals change; the drive's real path
(overshoot, reversal points) is not modelled, the home position is exact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class AxisSwitches:
    """The switches and encoder index of one axis, in its true angle (rad).

    ``negative_limit`` / ``positive_limit``: the limit switch is active at and
    beyond this angle. ``home_switch``: (lower edge, upper edge) of the home
    cam; methods 3..6 and 19..22 see it as a switch active on one side of one
    edge (3, 4, 19, 20: active from the lower edge on; 5, 6, 21, 22: active up
    to the upper edge). ``index_period``: one index pulse per motor revolution
    (2 pi / gear ratio in axis radians), the first at ``index_phase``.
    None: the axis has no such switch or index.
    """

    negative_limit: float | None = -0.6
    positive_limit: float | None = 0.6
    home_switch: tuple[float, float] | None = (0.0, 0.3)
    index_period: float | None = 2 * math.pi / 50
    index_phase: float = math.pi / 50

    def index_below(self, x: float) -> float | None:
        """The index pulse nearest below ``x`` (strictly)."""
        if not self.index_period:
            return None
        k = math.ceil((x - self.index_phase) / self.index_period) - 1
        return self.index_phase + k * self.index_period

    def index_above(self, x: float) -> float | None:
        if not self.index_period:
            return None
        k = math.floor((x - self.index_phase) / self.index_period) + 1
        return self.index_phase + k * self.index_period


class HomingImpossible(Exception):
    """The method needs a signal this axis does not have, or is not a method this drive knows."""


@dataclass(frozen=True)
class HomingPlan:
    legs: tuple[tuple[float, str], ...]  # (target angle, "search" | "zero")
    home: float


CURRENT_POSITION = (35, 37)
RESERVED = (0, 15, 16, 31, 32, 36)


def _need(value, what: str):
    if value is None:
        raise HomingImpossible(f"the axis has no {what}")
    return value


def plan(method: int, x: float, sw: AxisSwitches) -> HomingPlan:
    """The home position of ``method`` for an axis at ``x``, and the legs there; HomingImpossible if it has none."""
    if method in CURRENT_POSITION:
        return HomingPlan((), x)
    if method in RESERVED or method < 0 or method > 37:
        raise HomingImpossible(f"homing method {method} is not supported")
    if method in (33, 34):
        home = _need(sw.index_below(x) if method == 33 else sw.index_above(x), "index pulse")
        return HomingPlan(((home, "zero"),), home)
    with_index = method <= 14
    m = method if with_index else method - 16  # 17..30 are 1..14 without the index pulse
    legs: list[tuple[float, str]] = []
    if m in (1, 2):
        edge = _need(sw.negative_limit if m == 1 else sw.positive_limit,
                     "negative limit switch" if m == 1 else "positive limit switch")
        index_side = "above" if m == 1 else "below"  # the first index back inside the travel
    else:
        lo, hi = _need(sw.home_switch, "home switch")
        if m in (3, 4):
            edge, index_side = lo, ("below" if m == 3 else "above")
        elif m in (5, 6):
            edge, index_side = hi, ("above" if m == 5 else "below")
        else:
            edge, index_side = {7: (lo, "below"), 8: (lo, "above"), 9: (hi, "below"), 10: (hi, "above"),
                                11: (hi, "above"), 12: (hi, "below"), 13: (lo, "above"), 14: (lo, "below")}[m]
            first_positive = m <= 10
            beyond = x > hi if first_positive else x < lo  # the first move leads away from the cam
            if beyond:
                limit = _need(sw.positive_limit if first_positive else sw.negative_limit,
                              "positive limit switch" if first_positive else "negative limit switch")
                legs.append((limit, "search"))
    legs.append((edge, "search"))
    if with_index:
        home = _need(sw.index_above(edge) if index_side == "above" else sw.index_below(edge), "index pulse")
    else:
        home = edge
    legs.append((home, "zero"))
    return HomingPlan(tuple(legs), home)
