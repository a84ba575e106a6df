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

import json
import re
from functools import lru_cache
from pathlib import Path

import numpy as np

from .jsondata import jsonable

FORMAT = "ironing-report/1"
SCHEMA_PATH = Path(__file__).resolve().parent / "ironing-report-1.schema.json"
WRINKLE_LEFT = 0.001  # m
WRINKLE_LEFT_LENGTH = 0.01  # m
BUMP_LEFT = 0.005  # m: the default pulling threshold
DIGITS = 5  # decimals of the report's lengths (0.01 mm), times (0.01 ms) and probabilities
_LABEL = re.compile(r"^(pull bump|iron wrinkle) (\d+)")


def rounded(value, digits: int = DIGITS):
    """``value`` (JSON) with every float rounded to ``digits`` decimals."""
    if isinstance(value, float):
        return round(value, digits)
    if isinstance(value, list):
        return [rounded(v, digits) for v in value]
    if isinstance(value, dict):
        return {k: rounded(v, digits) for k, v in value.items()}
    return value


@lru_cache(maxsize=1)
def schema() -> dict:
    """The JSON Schema of ``summary.json`` (shipped as ``executive/ironing-report-1.schema.json``)."""
    return json.loads(SCHEMA_PATH.read_text(encoding="utf-8"))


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
        "wrinkles": [{k: w[k] for k in ("index", "p0", "p1", "height", "max_height", "origin") if k in w}
                     for w in truth.get("wrinkles", [])],  # every wrinkle: its height at the start and now
    }


def overview(blackboard: dict) -> dict | None:
    """The mission in figures (None if the blackboard holds no iteration records: not a mission)."""
    records = blackboard.get("/iterations") or []
    if not records:
        return None
    done = [d for r in records for d in r.get("done") or []]
    pulls = sum(1 for d in done if str(d.get("action", "")).startswith("pull"))
    ironed = {(r.get("iteration"), m.group(2)) for r in records for d in r.get("done") or []
              for m in [_LABEL.match(str(d.get("action", "")))] if m and m.group(1) == "iron wrinkle"}
    return {
        "iterations": len(records),
        "pulls_done": pulls,
        "iron_actions_done": len(done) - pulls,
        "wrinkles_ironed": len(ironed),
        "robot_time_s": round(sum(r.get("robot_time_s", 0.0) for r in records), 3),
        "travel_m": round(sum(r.get("travel_m", 0.0) for r in records), 4),
        "mission_outcome": blackboard.get("/outcome"),
        "left": list(records[-1].get("left") or []),  # the planner's {what, why, check} of the last iteration
    }


def mission_summary(result, report_dir: Path | None) -> dict:
    """Report contributor (``executive.runner``): iterations, robot time, travel, ground truth, figures, index.html."""
    bb = result.blackboard or {}
    summary = overview(bb)
    if summary is None:  # not a mission, or stopped in its first iteration: the cloth's state is still news
        summary = {"ground_truth": ground_truth(result.world)} if result.world is not None else {}
        if "/planned_contacts" in bb:
            summary["planned_contacts"] = int(bb.get("/planned_contacts") or 0)
    else:
        summary["planned_contacts"] = int(bb.get("/planned_contacts") or 0)  # the iron's planned contacts
        summary["per_iteration"] = [jsonable(record) for record in bb.get("/iterations") or []]
        if result.world is not None:
            summary["ground_truth"] = ground_truth(result.world)
        if report_dir is not None:
            start = _scenario_truth(result.world)
            figures = []
            for detail in bb.get("/iteration_details") or []:
                path = Path(report_dir) / f"iteration-{detail['iteration']}.png"
                save_iteration_figure(detail, path, start)
                figures.append(path.name)
            summary["figures"] = figures
    summary = rounded(jsonable(summary))
    if report_dir is not None:
        from .report_html import write_html

        summary["html"] = write_html(Path(report_dir), {**result.summary, **summary}, result.log_path).name
    return summary


def _scenario_truth(world) -> dict | None:
    """The scenario's wrinkles and bumps as they were at the start (a simulated world only)."""
    scenario = getattr(world, "scenario", None)
    if scenario is None:
        return None
    return {"wrinkles": [{"p0": list(w.p0), "p1": list(w.p1)} for w in getattr(scenario, "wrinkles", [])
                         if hasattr(w, "p0") and hasattr(w, "p1")],
            "bumps": [{"center": list(b.center), "sigma": list(b.sigma), "angle_deg": float(np.degrees(b.angle))}
                      for b in getattr(scenario, "bumps", [])]}


def save_iteration_figure(detail: dict, path: Path, truth: dict | None = None) -> Path:
    """Left: the fused height map, bumps (GMM at 1 and 2 sigma), wrinkles with P (green at or above the threshold),
    and in simulation the scenario's wrinkles and bumps as they were at the start (``truth``, dashed).
    Right: the plan on the same map: the iron's actions in order with their direction, each pull as an arrow
    from its bump to the grasp and on in its direction (drawn 3 cm long at least, labelled with its real
    distance); "clear" when there is nothing to do."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Ellipse

    from skills.planning import BumpTarget, Rect, WrinkleTarget
    from skills.planning.figure import draw_plan
    analysis = detail["analysis"]
    data = analysis if isinstance(analysis, dict) else analysis.to_json()
    hm = analysis.height_map
    h, w = hm.shape
    x0, y0 = hm.origin
    extent = (x0, x0 + w * hm.cell, y0, y0 + h * hm.cell)
    fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(13, 5.4), constrained_layout=True)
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
    legend = [Line2D([], [], color="red", lw=1.2, label="bump (1, 2 sigma)"),
              Line2D([], [], color="lime", lw=2.5, label=f"wrinkle, P >= {data['threshold']:.2f}"),
              Line2D([], [], color="orange", lw=1.2, label="wrinkle below the threshold")]
    if truth is not None:
        for tw in truth.get("wrinkles", []):
            ax_a.plot([tw["p0"][0], tw["p1"][0]], [tw["p0"][1], tw["p1"][1]], "--", color="white", lw=0.9)
        for tb in truth.get("bumps", []):
            ax_a.add_patch(Ellipse(tb["center"], 4 * tb["sigma"][0], 4 * tb["sigma"][1], angle=tb["angle_deg"],
                                   fill=False, ls="--", color="white", lw=0.9))
        legend.append(Line2D([], [], color="white", ls="--", lw=0.9, label="scenario at the start (truth)"))
    ax_a.legend(handles=legend, loc="lower left", fontsize=7, facecolor="0.2", labelcolor="white", framealpha=0.7)
    ax_a.set_aspect("equal")
    ax_a.set_xlabel("table x (m)")
    ax_a.set_ylabel("table y (m)")
    ax_a.set_title(f"iteration {detail['iteration']}: what the scan shows")
    area = Rect((extent[0], extent[2]), (extent[1], extent[3]))
    pull_plan, iron_plan = detail.get("pull_plan"), detail.get("iron_plan")
    draw_plan(ax_b, WrinkleTarget.from_analysis(data), BumpTarget.from_analysis(data), iron_plan, pull_plan, area,
              title="plan: iron actions in order (blue), pulls (red)")
    for n, p in enumerate(getattr(pull_plan, "actions", ()), 1):
        centre = data["bumps"][p.bump]["center"] if p.bump < len(data["bumps"]) else p.grasp
        ax_b.plot([centre[0], p.grasp[0]], [centre[1], p.grasp[1]], ":", color="red", lw=1.2)
        shown = max(p.distance, 0.03)
        tip = (p.grasp[0] + shown * p.direction[0], p.grasp[1] + shown * p.direction[1])
        ax_b.annotate("", tip, p.grasp, arrowprops={"arrowstyle": "-|>", "color": "red", "lw": 2})
        ax_b.annotate(f"bump {p.bump}: {1000 * p.distance:.0f} mm", tip, xytext=(4, 4), textcoords="offset points",
                      color="red", fontsize=8)
    if not getattr(pull_plan, "actions", ()) and not getattr(iron_plan, "actions", ()):
        ax_b.text(0.5, 0.5, "clear" if data["clear"] else "nothing could be planned", transform=ax_b.transAxes,
                  ha="center", va="center", fontsize=22, color="tab:green" if data["clear"] else "tab:red",
                  bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "none"})
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
