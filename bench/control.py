"""Benchmark of the planners and the PlaCo Baxter controller; prints JSON and writes it with a reachability map.

    .venv/bin/python bench/control.py [OUT_DIR]     (default: out/)

Writes OUT_DIR/control.json and OUT_DIR/reachability.png. Figures:

- ik_step_ms: one PlaCo solve() with its task update and kinematics update,
  tracking a target moving 1 mm per step (median, p95);
- ik_solve_ms: a full solve to 2e-5 m from the previous waypoint 1 cm away;
- trajectory_ms_per_action: time to generate all segments of one action;
- slide_tracking: worst deviation of the sampled soleplate from the ideal 20 cm
  slide (position to the line, angle to the target orientation);
- robot_time_s: simulated robot time (sum of the 100 Hz trajectories) for the
  3-wrinkle layout and the 6-wrinkle layout from the home posture, per
  wrinkle, with the paper's 35 s for 3 as the baseline, at 1.0 s presses
  and at the mission's press time (read from trees/act.yaml); segment_s: the time per
  segment kind summed over the layout (accel_x2: the same with the joint
  acceleration limits doubled, a sensitivity figure);
- travel_m: greedy (the paper's rule, the baseline) vs optimised transit length;
- pulls: 40 random bumps (the generator's sizes) anywhere on a cloth filling the work area, planned
  with motions: how many can be pulled, by which arm, planning ms a bump, robot time a pull (with
  the arm's park and, for the iron arm, setting the iron on its rest and taking it back);
- reachability: fraction of the work area the iron arm reaches with the sole
  flat at all four yaws, 2.5 cm grid; base_study: the same on a 5 cm grid for
  a few robot base placements (the rig's default is the chosen one).
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from drivers.rig import Rig  # noqa: E402
from skills.control import BaxterController, reachability_map  # noqa: E402
from skills.control.poses import pose_error, sole_pose  # noqa: E402
from skills.planning import IronAction, PlannerConfig, WrinkleTarget, plan_ironing  # noqa: E402

# A three-wrinkle layout like the paper's example (two slides and a press), and a six-wrinkle one.
LAYOUT_3 = [WrinkleTarget((-0.20, -0.10), (-0.05, -0.12), 0.92),
            WrinkleTarget((0.05, 0.05), (0.22, 0.12), 0.85),
            WrinkleTarget((-0.10, 0.12), (-0.04, 0.15), 0.74)]
LAYOUT_6 = LAYOUT_3 + [WrinkleTarget((0.10, -0.18), (0.25, -0.15), 0.81),
                       WrinkleTarget((-0.25, 0.02), (-0.22, 0.20), 0.66),
                       WrinkleTarget((0.00, -0.05), (0.06, -0.02), 0.58)]
PAPER_SECONDS_FOR_3 = 35.0


def stats(values) -> dict:
    v = np.asarray(values, float)
    return {"median": float(np.median(v)), "p95": float(np.percentile(v, 95)), "n": int(len(v))}


def bench_ik(c: BaxterController) -> dict:
    ik = c.iron_ik
    q = c.home_configuration()
    res = ik.solve(sole_pose(-0.1, 0.0, 0.0, 0.0), q, max_iterations=200)
    c.model.set_q(res.q)
    steps, solves = [], []
    for k in range(2000):  # track a target moving 1 mm per step along x
        T = sole_pose(-0.1 + 0.001 * (k % 200), 0.0, 0.0, 0.0)
        t0 = time.perf_counter()
        ik.step(T)
        steps.append(time.perf_counter() - t0)
    qk = res.q
    for k in range(1, 41):  # full solves along a 1 cm-spaced path
        T = sole_pose(-0.1 + 0.005 * k, 0.0, 0.0, 0.0)
        t0 = time.perf_counter()
        r = ik.solve(T, qk)
        solves.append(time.perf_counter() - t0)
        qk = r.q
    return {"ik_step_ms": stats(np.array(steps) * 1e3), "ik_solve_ms": stats(np.array(solves) * 1e3)}


def run_layout(c: BaxterController, wrinkles, rig, order, press_time: float = 1.0) -> dict:
    plan = plan_ironing(wrinkles, PlannerConfig.for_rig(rig, press_time=press_time), rig, order=order, reach=c.reach)
    q = c.home_configuration()
    total, gen, failed = 0.0, [], []
    segments: dict[str, float] = {}
    for a in plan.actions:
        t0 = time.perf_counter()
        m = c.trajectory_for(a, q)
        gen.append(time.perf_counter() - t0)
        if not m.ok:
            failed.append(m.reason)
            continue
        total += m.duration
        for seg in m.segments:
            segments[seg.label] = round(segments.get(seg.label, 0.0) + seg.duration, 3)
        q = m.final_positions
    n = len(wrinkles)
    return {"order": order, "press_time_s": press_time, "actions": len(plan.actions), "segment_s": segments, "rejected": [r.reason for r in plan.rejected],
            "unreachable": failed, "robot_time_s": total, "per_wrinkle_s": total / n,
            "travel_m": plan.travel, "greedy_travel_m": plan.greedy_travel,
            "optimal_travel_m": plan.optimal_travel, "generation_ms": [g * 1e3 for g in gen]}


def bench_slide(c: BaxterController) -> dict:
    a = IronAction("slide", (-0.10, 0.0), (0.10, 0.0), 0.0, 0.01, 1.0, 0.10)
    m = c.trajectory_for(a, c.home_configuration())
    if not m.ok:
        return {"error": m.reason}
    seg = m.segment("slide")
    worst_p, worst_a = 0.0, 0.0
    for q in seg.trajectory.positions:
        T = c.soleplate_pose(q)
        x = float(np.clip(T[0, 3], -0.10, 0.10))
        z = float(np.clip(T[2, 3], -0.01, 0.0))
        dp, da = pose_error(T, sole_pose(x, 0.0, z, 0.0))
        worst_p, worst_a = max(worst_p, dp), max(worst_a, da)
    return {"slide_length_m": 0.2, "max_position_error_mm": worst_p * 1e3, "max_angle_error_deg": worst_a,
            "slide_segment_s": seg.duration, "action_s": m.duration}


def bench_travel(rig) -> dict:
    rng = np.random.default_rng(7)
    ratios_g, ratios_o = [], []
    for _ in range(40):
        ws = [WrinkleTarget(tuple(rng.uniform(-0.28, 0.28, 2) * (1, 0.85)), tuple(rng.uniform(-0.28, 0.28, 2) * (1, 0.85)),
                            float(rng.uniform(0.5, 1.0))) for _ in range(int(rng.integers(3, 9)))]
        p = plan_ironing(ws, PlannerConfig.for_rig(rig), rig)
        if p.optimal_travel and p.optimal_travel > 1e-9:
            ratios_g.append(p.greedy_travel / p.optimal_travel)
            ratios_o.append(p.travel / p.optimal_travel)
    return {"random_layouts": len(ratios_g), "greedy_over_optimal": stats(ratios_g),
            "optimised_over_optimal": stats(ratios_o)}


def bench_pulls(c: BaxterController, rig, n: int = 40) -> dict:
    """Pull planning with motions on random bumps (the generator's sizes) anywhere on a cloth filling the work
    area: how many are planned, by which arm, the planning time a bump, the robot time a pull."""
    from skills.planning import BumpTarget, plan_pulls, rectangle_outline

    rng = np.random.default_rng(11)
    cloth = rectangle_outline(rig.work_area_min, rig.work_area_max)
    planned, arms, ms, seconds, reasons = 0, {}, [], [], []
    for _ in range(n):
        s_long = float(rng.uniform(0.015, 0.06))
        s_short = max(0.012, s_long * float(rng.uniform(0.35, 1.0)))
        lo, hi = np.array(rig.work_area_min) + 1.5 * s_long, np.array(rig.work_area_max) - 1.5 * s_long
        b = BumpTarget(tuple(rng.uniform(lo, hi)), (max(s_long, s_short), s_short), float(rng.uniform(0, np.pi)),
                       min(float(rng.uniform(0.008, 0.03)), 1.2 * s_short), 1e-4)
        t0 = time.perf_counter()
        plan = plan_pulls([b], cloth, PlannerConfig.for_rig(rig), rig, reach=c.reach, motions=c)
        ms.append((time.perf_counter() - t0) * 1e3)
        if plan.actions:
            planned += 1
            arms[plan.actions[0].arm] = arms.get(plan.actions[0].arm, 0) + 1
            seconds.append(sum(m.duration for _, m in plan.steps))
        else:
            reasons.append(plan.rejected[0].reason[:160])
    return {"bumps": n, "planned": planned, "arms": arms, "planning_ms_per_bump": stats(ms),
            "robot_s_per_pull_incl_parks_and_rest": stats(seconds) if seconds else None, "rejected": reasons}


def reach_png(c: BaxterController, out: Path) -> dict:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t0 = time.perf_counter()
    xs, ys, ok, frac = reachability_map(c, step=0.025)
    seconds = time.perf_counter() - t0
    fig, ax = plt.subplots(figsize=(6, 5))
    ax.imshow(ok, origin="lower", extent=(xs[0], xs[-1], ys[0], ys[-1]), cmap="RdYlGn", vmin=0, vmax=1)
    ax.set_title(f"iron arm ({c.rig.iron.arm}): sole flat at 4 yaws, {100 * frac:.1f}% reachable")
    ax.set_xlabel("table x (m)")
    ax.set_ylabel("table y (m)")
    base = c.rig.robot_base_xyz
    ax.annotate(f"robot base at ({base[0]:.2f}, {base[1]:.2f})", (0.02, 0.02), xycoords="axes fraction")
    fig.savefig(out / "reachability.png", dpi=100, bbox_inches="tight")
    plt.close(fig)
    return {"fraction": frac, "grid_step_m": 0.025, "points": int(ok.size), "map_s": seconds,
            "png": str(out / "reachability.png")}


BASE_CANDIDATES = [(0.0, -0.85, 0.20), (0.0, -0.65, 0.20), (-0.15, -0.60, 0.20), (-0.15, -0.55, 0.20),
                   (-0.15, -0.50, 0.20), (-0.10, -0.45, 0.20)]


def base_study() -> list[dict]:
    """Reachable fraction of the work area (5 cm grid, 4 yaws) for a few robot base placements."""
    from dataclasses import replace

    rows = []
    for xyz in BASE_CANDIDATES:
        c = BaxterController(replace(Rig(), robot_base_xyz=xyz))
        _, _, _, frac = reachability_map(c, step=0.05)
        rows.append({"robot_base_xyz": list(xyz), "reachable_fraction": frac})
    return rows


def mission_press_time(path: Path = Path(__file__).resolve().parents[1] / "trees" / "ironing.yaml") -> float:
    """The press time the mission tree gives PlanActions (trees/act.yaml, read as ``ironing plan`` reads it)."""
    from executive.commands.plan import tree_planner_params

    return float(tree_planner_params(path).get("press_time", PlannerConfig().press_time))


def main(argv: list[str]) -> int:
    out = Path(argv[1] if len(argv) > 1 else "out")
    mission_press = mission_press_time()
    out.mkdir(parents=True, exist_ok=True)
    rig = Rig()
    t0 = time.perf_counter()
    c = BaxterController(rig)
    c.home_configuration()
    setup_s = time.perf_counter() - t0
    result = {"setup_s": setup_s, "rig_base_xyz": list(rig.robot_base_xyz)}
    result.update(bench_ik(c))
    result["slide_tracking"] = bench_slide(c)
    layouts = {}
    gen = []
    for name, ws in (("3_wrinkles", LAYOUT_3), ("6_wrinkles", LAYOUT_6)):
        for order in ("greedy", "optimal"):
            for press in (1.0, mission_press):
                r = run_layout(c, ws, rig, order, press)
                gen += r["generation_ms"]
                layouts[f"{name}_{order}" + ("" if press == 1.0 else "_mission_press")] = r
    result["layouts"] = layouts
    # sensitivity: the acceleration limits are not published for Baxter (defaults 2 / 4 rad/s^2)
    fast = BaxterController(rig, acceleration=c.model.acceleration * 2.0)
    result["accel_x2"] = {name: run_layout(fast, ws, rig, "optimal")["per_wrinkle_s"]
                          for name, ws in (("3_wrinkles_per_wrinkle_s", LAYOUT_3), ("6_wrinkles_per_wrinkle_s", LAYOUT_6))}
    result["trajectory_ms_per_action"] = stats(gen)
    result["mission_press_time_s"] = mission_press
    result["pulls"] = bench_pulls(c, rig)
    result["paper_baseline"] = {"seconds_for_3": PAPER_SECONDS_FOR_3, "per_wrinkle_s": PAPER_SECONDS_FOR_3 / 3}
    result["load_average_1min"] = os.getloadavg()[0]  # the machine is shared: generation times scale with it
    result["travel"] = bench_travel(rig)
    result["reachability"] = reach_png(c, out)
    result["base_study"] = base_study()
    text = json.dumps(result, indent=2, default=float)
    (out / "control.json").write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
