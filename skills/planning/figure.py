"""A figure of a plan (table frame, like the paper's Fig. 6): targets, the iron's path in order, the pulls.

Matplotlib is imported on call only (the planners themselves never need it).
"""

from __future__ import annotations

import math
from pathlib import Path

from .checks import Rect
from .ironing import IroningPlan
from .pulls import PullPlan
from .targets import BumpTarget, WrinkleTarget


def save_plan_figure(path, wrinkles: list[WrinkleTarget], bumps: list[BumpTarget], iron_plan: IroningPlan | None,
                     pull_plan: PullPlan | None, work_area: Rect, *, title: str = "") -> Path:
    """Write a PNG of the plan (:func:`draw_plan`) to ``path`` and return it; raises OSError if it cannot be written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 6))
    draw_plan(ax, wrinkles, bumps, iron_plan, pull_plan, work_area, title=title)
    out = Path(path)
    try:
        fig.savefig(out, dpi=100, bbox_inches="tight")
    finally:
        plt.close(fig)
    return out


def draw_plan(ax, wrinkles: list[WrinkleTarget], bumps: list[BumpTarget], iron_plan: IroningPlan | None,
              pull_plan: PullPlan | None, work_area: Rect, *, title: str = "") -> None:
    """Draw the plan on matplotlib axes ``ax``.

    Wrinkles are grey segments (red when rejected), bumps ellipses at 2 sigma,
    each iron action a numbered arrow from its contact start to its end (the
    overrun beyond the wrinkle included; a press a dot with its V-point
    direction), pulls red arrows from the grasp point, the lifted travel
    between actions dotted.
    """
    from matplotlib.patches import Ellipse, Rectangle

    lo, hi = work_area.min, work_area.max
    ax.add_patch(Rectangle(lo, hi[0] - lo[0], hi[1] - lo[1], fill=False, ls="--", ec="0.5", label="work area"))
    rejected = set()
    for plan in (iron_plan, pull_plan):
        for r in (plan.rejected if plan is not None else ()):
            parts = r.what.split()
            if len(parts) >= 2 and parts[1].isdigit():
                rejected.add((parts[0], int(parts[1])))
    for k, b in enumerate(bumps):
        colour = "red" if ("bump", k) in rejected else "tab:orange"
        ax.add_patch(Ellipse(b.center, 4 * b.axes[0], 4 * b.axes[1], angle=math.degrees(b.angle), fill=False,
                             ec=colour, lw=1.5))
        ax.annotate(f"b{k}", b.center, color=colour, ha="center", va="center", fontsize=8)
    for k, w in enumerate(wrinkles):
        colour = "red" if ("wrinkle", k) in rejected else "0.3"
        ax.plot([w.p0[0], w.p1[0]], [w.p0[1], w.p1[1]], "-", color=colour, lw=4, alpha=0.5, solid_capstyle="round")
    if iron_plan is not None:
        prev = None
        for n, a in enumerate(iron_plan.actions, 1):
            if prev is not None:
                ax.plot([prev[0], a.start[0]], [prev[1], a.start[1]], ":", color="tab:blue", lw=1)
            if a.kind == "slide":
                ax.annotate("", a.end, a.start, arrowprops={"arrowstyle": "->", "color": "tab:blue", "lw": 2})
            else:
                ax.plot(*a.start, "o", color="tab:blue", ms=7)
                ax.annotate("", (a.start[0] + 0.04 * math.cos(a.yaw), a.start[1] + 0.04 * math.sin(a.yaw)), a.start,
                            arrowprops={"arrowstyle": "->", "color": "tab:blue", "lw": 1.5})
            ax.annotate(str(n), a.start, xytext=(4, 4), textcoords="offset points", color="tab:blue", fontsize=10,
                        weight="bold")
            prev = a.end
    if pull_plan is not None:
        for n, p in enumerate(pull_plan.actions, 1):
            ax.annotate("", p.end, p.grasp, arrowprops={"arrowstyle": "->", "color": "red", "lw": 2.5})
            ax.plot(*p.grasp, "s", color="red", ms=5)
            ax.annotate(f"P{n}", p.grasp, xytext=(4, -10), textcoords="offset points", color="red", fontsize=9)
    ax.set_aspect("equal")
    pad = 0.05
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_xlabel("table x (m)")
    ax.set_ylabel("table y (m)")
    if iron_plan is not None:
        title = title or (f"{iron_plan.order} order: travel {iron_plan.travel:.2f} m "
                          f"(greedy {iron_plan.greedy_travel:.2f} m)")
    ax.set_title(title)
