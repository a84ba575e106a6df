"""What a mission run adds to ``summary.json``, and one figure per iteration (like the paper's Fig. 6).

The mission tree keeps one record per iteration in the root-scope key
``iterations`` and the objects behind it (analysis, plans) in
``iteration_details`` (see :mod:`skills.mission`). In simulation the world's
ground truth is added: what is left on the cloth, scorch marks, the longest
dwell of the hot iron, contacts with bumps.

Thresholds of "left" (ground truth): a wrinkle whose highest point is at
least ``WRINKLE_LEFT`` high, a bump at least ``BUMP_LEFT`` high.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

WRINKLE_LEFT = 0.001  # m
BUMP_LEFT = 0.005  # m: the default pulling threshold


def ground_truth(world) -> dict:
    """The simulated cloth now, as the report and the scenario tests judge it."""
    truth = world.truth()
    contact = truth.get("iron_contact", {})
    return {
        "wrinkles_left": world.remaining_wrinkles(WRINKLE_LEFT),
        "bumps_left": world.remaining_bumps(BUMP_LEFT),
        "scorch_marks": truth.get("scorch_marks", []),
        "max_dwell_s": float(truth.get("max_dwell", 0.0)),
        "contacts_on_bumps": truth.get("contacts_on_bumps", []),
        "iron_contacts": int(contact.get("count", 0)),
        "iron_contact_time_s": float(contact.get("total_time", 0.0)),
        "pulls": len(truth.get("pulls", [])),
    }


def mission_summary(result, report_dir: Path | None) -> dict:
    """Report contributor (``executive.runner``): iterations, robot time, travel, ground truth, figures."""
    bb = result.blackboard or {}
    records = bb.get("/iterations") or []
    if not records:
        return {}
    summary = {
        "iterations": len(records),
        "robot_time_s": round(sum(r.get("robot_time_s", 0.0) for r in records), 3),
        "travel_m": round(sum(r.get("travel_m", 0.0) for r in records), 4),
        "mission_outcome": bb.get("/outcome"),
        "per_iteration": records,
    }
    if result.world is not None:
        summary["ground_truth"] = ground_truth(result.world)
    if report_dir is not None:
        figures = []
        for detail in bb.get("/iteration_details") or []:
            path = Path(report_dir) / f"iteration-{detail['iteration']}.png"
            save_iteration_figure(detail, path)
            figures.append(path.name)
        summary["figures"] = figures
    return summary


def save_iteration_figure(detail: dict, path: Path) -> Path:
    """Height map with bumps and wrinkles, and the planned path: order, direction, pulls (Fig. 6 style)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    analysis = detail["analysis"]
    hm = analysis.height_map
    fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(13, 5.2), constrained_layout=True)
    extent = _extent(hm)
    for ax in (ax_a, ax_b):
        im = ax.imshow(np.asarray(hm.height) * 1000.0, origin="lower", extent=extent, cmap="viridis")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_aspect("equal")
    fig.colorbar(im, ax=ax_b, label="height (mm)")
    data = analysis.to_json()
    for b in data["bumps"]:
        _ellipse(ax_a, b)
    for w in data["wrinkles"]:
        above = w["probability"] >= data["threshold"]
        ax_a.plot([w["p0"][0], w["p1"][0]], [w["p0"][1], w["p1"][1]], "-", lw=2.5 if above else 1.2,
                  color="lime" if above else "orange")
        ax_a.annotate(f"{w['probability']:.2f}", w["p1"], color="white", fontsize=8)
    ax_a.set_title(f"iteration {detail['iteration']}: bumps (GMM 1, 2 sigma), wrinkles P >= {data['threshold']:.2f} green")
    _plan(ax_b, detail.get("pull_plan"), detail.get("iron_plan"))
    ax_b.set_title("plan: order and direction of the iron, pulls (red)")
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def _extent(hm):
    h, w = hm.shape
    x0, y0 = hm.origin
    return (x0, x0 + w * hm.cell, y0, y0 + h * hm.cell)


def _ellipse(ax, bump) -> None:
    from matplotlib.patches import Ellipse

    for k in (1, 2):
        ax.add_patch(Ellipse(bump["center"], 2 * k * bump["axes"][0], 2 * k * bump["axes"][1],
                             angle=float(np.degrees(bump["angle"])), fill=False, color="red", lw=1.2))


def _plan(ax, pull_plan, iron_plan) -> None:
    if pull_plan is not None:
        for a in pull_plan.actions:
            ax.annotate("", a.end, a.grasp, arrowprops={"arrowstyle": "->", "color": "red", "lw": 2})
            ax.plot(*a.grasp, "o", color="red")
    if iron_plan is not None:
        previous = None
        for k, a in enumerate(iron_plan.actions, 1):
            if previous is not None:
                ax.plot([previous[0], a.start[0]], [previous[1], a.start[1]], ":", color="white", lw=1)
            if a.kind == "slide":
                ax.annotate("", a.end, a.start, arrowprops={"arrowstyle": "-|>", "color": "lime", "lw": 2.5})
            else:
                ax.plot(*a.start, "s", color="lime", ms=9)
            ax.annotate(str(k), a.start, color="white", fontsize=10, weight="bold")
            previous = a.end
        if iron_plan.actions:
            ax.plot(*iron_plan.actions[0].start, "o", mfc="none", mec="white", ms=14, mew=2)
