"""What a mission run adds to ``summary.json``, and one figure per iteration (like the paper's Fig. 6).

The mission tree keeps one record per iteration in the root-scope key
``iterations`` and the objects behind it (analysis, plans) in
``iteration_details`` (see :mod:`skills.mission`). In simulation the world's
ground truth is added: what is left on the cloth, scorch marks, the longest
dwell of the hot iron, contacts with bumps.

Thresholds of "left" (ground truth): a wrinkle of which at least
``WRINKLE_LEFT_LENGTH`` still stands ``WRINKLE_LEFT`` high (a few millimetres
of a wrinkle's tip just outside the sole are not a wrinkle anyone can see or
iron), a bump at least ``BUMP_LEFT`` high.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

WRINKLE_LEFT = 0.001  # m
WRINKLE_LEFT_LENGTH = 0.01  # m
BUMP_LEFT = 0.005  # m: the default pulling threshold


def ground_truth(world) -> dict:
    """The simulated cloth now, as the report and the scenario tests judge it."""
    truth = world.truth()
    contact = truth.get("iron_contact", {})
    return {
        "wrinkles_left": world.remaining_wrinkles(WRINKLE_LEFT, WRINKLE_LEFT_LENGTH),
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
    if not records:  # not a mission, or stopped in its first iteration: the cloth's state is still news
        early = {"planned_contacts": int(bb.get("/planned_contacts") or 0)} if "/planned_contacts" in bb else {}
        return {**early, "ground_truth": ground_truth(result.world)} if result.world is not None else early
    summary = {
        "iterations": len(records),
        "robot_time_s": round(sum(r.get("robot_time_s", 0.0) for r in records), 3),
        "travel_m": round(sum(r.get("travel_m", 0.0) for r in records), 4),
        "mission_outcome": bb.get("/outcome"),
        "planned_contacts": int(bb.get("/planned_contacts") or 0),  # the iron's planned contacts with the cloth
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
    """Left: the fused height map, bumps (GMM at 1 and 2 sigma), wrinkles with P (green at or above the threshold).
    Right: the plan on the same map: the iron's actions in order with their direction, the pulls (Fig. 6 style)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Ellipse

    from skills.planning import BumpTarget, Rect, WrinkleTarget
    from skills.planning.figure import draw_plan

    analysis = detail["analysis"]
    data = analysis.to_json()
    hm = analysis.height_map
    h, w = hm.shape
    x0, y0 = hm.origin
    extent = (x0, x0 + w * hm.cell, y0, y0 + h * hm.cell)
    fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(13, 5.2), constrained_layout=True)
    heights = np.asarray(hm.height) * 1000.0
    im = ax_a.imshow(heights, origin="lower", extent=extent, cmap="viridis")
    fig.colorbar(im, ax=ax_a, label="height (mm)")
    ax_b.imshow(heights, origin="lower", extent=extent, cmap="gray", alpha=0.6)  # light, so the plan stands out
    for b in data["bumps"]:
        for k in (1, 2):
            ax_a.add_patch(Ellipse(b["center"], 2 * k * b["axes"][0], 2 * k * b["axes"][1],
                                   angle=float(np.degrees(b["angle"])), fill=False, color="red", lw=1.2))
    for wr in data["wrinkles"]:
        above = wr["probability"] >= data["threshold"]
        ax_a.plot([wr["p0"][0], wr["p1"][0]], [wr["p0"][1], wr["p1"][1]], "-", lw=2.5 if above else 1.2,
                  color="lime" if above else "orange")
        ax_a.annotate(f"{wr['probability']:.2f}", wr["p1"], color="white", fontsize=8)
    ax_a.set_aspect("equal")
    ax_a.set_title(f"iteration {detail['iteration']}: bumps, wrinkles (green: P >= {data['threshold']:.2f})")
    area = Rect((extent[0], extent[2]), (extent[1], extent[3]))
    draw_plan(ax_b, WrinkleTarget.from_analysis(data), BumpTarget.from_analysis(data), detail.get("iron_plan"),
              detail.get("pull_plan"), area, title="plan: iron actions in order, pulls in red")
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
