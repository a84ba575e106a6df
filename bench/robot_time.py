"""Where the robot time goes (issue 11): a sweep's kept reports summed by part; prints JSON.

``ironing sweep trees/ironing.yaml --seeds 200,202 --jobs 1 --reports all --out DIR`` keeps each mission's
``summary.json``; its iterations' ``done`` list every step with its robot time per segment. This sums them
by part (the ironing's transits, descents, presses, slides and lifts; the parks; the pulls' segments; the
iron set on its rest and taken back) and counts what costs whole steps: re-ironing (iron actions of an
iteration after the first that ironed: a wrinkle ironed twice costs twice) and parks in the middle of an
ironing (an action refused from where the last one ended and done from the park).

Output (``format: robot-time/1``): ``missions`` (per ``DIR:mission``: ``robot_time_s``, ``wrinkles``,
``robot_time_per_wrinkle_s`` and ``iterations`` as the sweep's record has them, ``counts`` of steps,
``parts_s`` seconds by part) and ``all`` (``robot_time_s`` and, per part, ``s`` and ``share_pct`` over
every mission given). Idle time between segments (ticks, scans, planning) is not robot time and is not
counted; the sweep's ``robot_time_s`` is the same sum.

Usage: ``.venv/bin/python bench/robot_time.py DIR [DIR ...]``
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

IRON_PARTS = {"approach": "iron transit (approach)", "descend": "iron descend", "lift": "iron lift",
              "press": "iron press dwell", "slide": "iron slide"}


def part(action: str, segment: str, kind: str, again: bool) -> str:
    """The part of robot time a segment of a step (by its label) belongs to."""
    if action.startswith("iron wrinkle"):
        return ("re-iron: " if again else "") + IRON_PARTS.get(segment, f"iron {segment}")
    if action.startswith("park"):
        return "park (after pulls)" if kind == "pull" else "park (iron)"
    if action.startswith("pull bump"):
        return f"pull {segment}"
    if "rest" in action:
        return "iron rest (set down / take back)"
    return f"{action}: {segment}"


def mission(summary: dict) -> dict:
    """Robot time by part and step counts of one mission's ``summary.json``."""
    parts: dict[str, float] = {}
    counts = {"iron_actions": 0, "re_iron_actions": 0, "pulls": 0, "parks": 0, "mid_iron_parks": 0}
    ironed_before = False
    for it in summary.get("per_iteration", []):
        done = it.get("done", [])
        for k, step in enumerate(done):
            a = step["action"]
            if a.startswith("iron wrinkle"):
                counts["re_iron_actions" if ironed_before else "iron_actions"] += 1
            elif a.startswith("pull bump"):
                counts["pulls"] += 1
            elif a.startswith("park"):
                counts["parks"] += 1
                counts["mid_iron_parks"] += it["kind"] == "iron" and k < len(done) - 1
            for seg, t in step.get("segments", {}).items():
                p = part(a, seg, it["kind"], ironed_before)
                parts[p] = parts.get(p, 0.0) + t
        ironed_before = ironed_before or (it["kind"] == "iron" and bool(done))
    return {"robot_time_s": round(sum(parts.values()), 3), "counts": counts,
            "parts_s": {p: round(t, 3) for p, t in sorted(parts.items(), key=lambda kv: -kv[1])}}


def main(dirs: list[str]) -> dict:
    missions, total = {}, {}
    for d in dirs:
        records = {r["mission"]: r for r in json.loads((Path(d) / "sweep.json").read_text())["records"]}
        for path in sorted(Path(d).glob("reports/*/summary.json")):
            m = mission(json.loads(path.read_text()))
            r = records.get(path.parent.name, {})
            m.update({k: r.get(k) for k in ("wrinkles", "robot_time_per_wrinkle_s", "iterations", "passed")})
            missions[f"{d}:{path.parent.name}"] = m
            for p, t in m["parts_s"].items():
                total[p] = total.get(p, 0.0) + t
    whole = sum(total.values()) or 1.0
    return {"format": "robot-time/1", "missions": missions,
            "all": {"robot_time_s": round(sum(total.values()), 3),
                    "parts": {p: {"s": round(t, 3), "share_pct": round(100.0 * t / whole, 1)}
                              for p, t in sorted(total.items(), key=lambda kv: -kv[1])}}}


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__.split("Usage: ")[1].strip())
    print(json.dumps(main(sys.argv[1:]), indent=1))
