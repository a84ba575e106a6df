"""The safe bounds every iron action passes before any IK: finite values, press depth, press time, slide
speed (the planner's bounds, :mod:`skills.planning.config`), and a contact path inside the work area
(a plan may come from anywhere: a file, another planner)."""

from __future__ import annotations

import numpy as np

from drivers.rig import Rig
from skills.planning.actions import IronAction
from skills.planning.config import MAX_PASSES, MAX_PRESS_DEPTH, MAX_PRESS_TIME, MAX_SLIDE_SPEED


def unsafe(a: IronAction) -> str:
    """Why an iron action breaks the safe bounds, or ''."""
    values = (a.press_depth, a.press_time, a.speed, a.yaw, *a.start, *a.end)
    if not all(np.isfinite(values)):
        return "non-finite value in the action"
    if a.kind not in ("static", "slide"):
        return f"unknown kind {a.kind!r}"
    if not 0.0 < a.press_depth <= MAX_PRESS_DEPTH:
        return f"press depth {1000 * a.press_depth:.1f} mm is outside (0, {1000 * MAX_PRESS_DEPTH:.0f}] mm"
    if isinstance(a.passes, bool) or not isinstance(a.passes, int) or not 1 <= a.passes <= MAX_PASSES:
        return f"passes {a.passes!r} is not a whole number in [1, {MAX_PASSES}]"
    if not 0.0 <= a.dwell <= MAX_PRESS_TIME:
        return (f"press time {a.dwell:.1f} s" + (f" ({a.passes} passes of {a.press_time:.1f} s)" if a.passes > 1 else "")
                + f" is outside [0, {MAX_PRESS_TIME:.0f}] s")
    if a.kind == "slide" and not 0.0 < a.speed <= MAX_SLIDE_SPEED:
        return f"slide speed {a.speed:.3f} m/s is outside (0, {MAX_SLIDE_SPEED}] m/s"
    return ""


def outside_work_area(rig: Rig, a: IronAction) -> str:
    """Why an iron action's contact path leaves the rig's work area, or ''."""
    lo, hi = rig.work_area_min, rig.work_area_max
    for name, (x, y) in (("start", a.start), ("end", a.end)):
        if not (lo[0] - 1e-9 <= x <= hi[0] + 1e-9 and lo[1] - 1e-9 <= y <= hi[1] + 1e-9):
            return f"{name} ({x:.3f}, {y:.3f}) is outside the work area {tuple(lo)}..{tuple(hi)}"
    return ""
