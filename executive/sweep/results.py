"""The files a sweep writes in ``DIR``: ``sweep.json``, ``sweep.csv``, ``records.jsonl``, and the totals.

``sweep.json`` (format ``ironing-sweep/1``, JSON Schema :data:`SCHEMA_PATH`, docs/sweeps.md) holds
the sweep's settings, ``totals``, one record per finished mission in the sweep's order, and ``run``:
how and where it ran (backend, jobs, wall times, the machine's load). ``run`` and each record's
``wall_time_s`` are the only parts that depend on the machine; :func:`identity` drops them, so two
sweeps of the same missions compare equal whatever the backend or the number of jobs.

``records.jsonl`` gets each record as its mission finishes (in finishing order), so a sweep killed
outright still leaves what it had; ``sweep.json`` and ``sweep.csv`` are written at the end (after
Ctrl-C too, with ``complete: false``).
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

from .faults import describe
from .record import VOLATILE

FORMAT = "ironing-sweep/1"
SCHEMA_PATH = Path(__file__).with_name("ironing-sweep-1.schema.json")
SWEEP_JSON, SWEEP_CSV, RECORDS_JSONL = "sweep.json", "sweep.csv", "records.jsonl"
CSV_COLUMNS = ("index", "mission", "seed", "scenario", "fault", "exit_code", "outcome", "mission_outcome", "passed",
               "cleared", "safe", "failure", "reason", "iterations", "ticks", "sim_time_s", "robot_time_s",
               "wrinkles", "wrinkles_on_bumps", "bumps", "robot_time_per_wrinkle_s", "wrinkles_left", "bumps_left",
               "scorch_marks", "contacts_on_bumps", "iron_contacts", "pulls", "wall_time_s", "command", "report")


def percentile(values: list[float], q: float) -> float | None:
    """The ``q``-th percentile (0-100) with linear interpolation between ranks (numpy's default)."""
    if not values:
        return None
    v = sorted(values)
    k = (len(v) - 1) * q / 100.0
    lo, hi = math.floor(k), math.ceil(k)
    return v[lo] + (v[hi] - v[lo]) * (k - lo)


def totals(records: list[dict], planned: int) -> dict:
    """Counts and figures over the records (see docs/sweeps.md for each)."""
    n = len(records)
    passed = sum(1 for r in records if r["passed"])
    per_wrinkle = [r["robot_time_per_wrinkle_s"] for r in records
                   if r["passed"] and r["robot_time_per_wrinkle_s"] is not None]
    iterations = [r["iterations"] for r in records if r["iterations"] is not None]
    failures: dict[str, int] = {}
    for r in records:
        if r["failure"]:
            failures[r["failure"]] = failures.get(r["failure"], 0) + 1
    out = {
        "planned": planned, "missions": n, "passed": passed, "cleared": sum(1 for r in records if r["cleared"]),
        "success_rate": round(passed / n, 4) if n else None,
        "failures": dict(sorted(failures.items())),
        "robot_time_per_wrinkle_s": {"missions": len(per_wrinkle), "median": _round(percentile(per_wrinkle, 50)),
                                     "p95": _round(percentile(per_wrinkle, 95))},
        "iterations": {"missions": len(iterations), "median": _round(percentile(iterations, 50)),
                       "mean": _round(sum(iterations) / len(iterations)) if iterations else None,
                       "max": max(iterations) if iterations else None},
    }
    with_fault = [r for r in records if r["fault"] is not None]
    if with_fault:
        verdicts = [r["safety"] for r in with_fault if r["safety"] is not None]
        out["faults"] = {"missions": len(with_fault), "reached": sum(1 for v in verdicts if v["fault_reached"]),
                         "safe": sum(1 for v in verdicts if v["safe"]),
                         "unsafe": sum(1 for v in verdicts if not v["safe"])}
    return out


def _round(x: float | None) -> float | None:
    return None if x is None else round(float(x), 3)


def sweep_document(settings: dict, records: list[dict], planned: int, complete: bool, run: dict) -> dict:
    """``sweep.json``'s content."""
    ordered = sorted(records, key=lambda r: r["index"])
    return {"format": FORMAT, **settings, "complete": complete, "totals": totals(ordered, planned),
            "records": ordered, "run": run}


def identity(document: dict) -> dict:
    """A sweep document without what depends on the machine (``run``, each record's wall time)."""
    out = {k: v for k, v in document.items() if k != "run"}
    out["records"] = [{k: v for k, v in r.items() if k not in VOLATILE} for r in document["records"]]
    return out


def write_sweep(out: Path, document: dict) -> list[Path]:
    """Write ``sweep.json`` and ``sweep.csv``; the paths written."""
    json_path, csv_path = out / SWEEP_JSON, out / SWEEP_CSV
    json_path.write_text(json.dumps(document, indent=1) + "\n", encoding="utf-8")
    with csv_path.open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, CSV_COLUMNS)
        writer.writeheader()
        for r in document["records"]:
            writer.writerow(csv_row(r))
    return [json_path, csv_path]


def csv_row(record: dict) -> dict:
    row = {k: record.get(k) for k in CSV_COLUMNS}
    row["fault"] = describe(record["fault"]) if record["fault"] else ""
    row["safe"] = record["safety"]["safe"] if record["safety"] else ""
    return {k: "" if v is None else v for k, v in row.items()}


def append_record(out: Path, record: dict) -> None:
    with (out / RECORDS_JSONL).open("a", encoding="utf-8") as f:
        f.write(json.dumps(record) + "\n")


def load_schema() -> dict:
    return json.loads(SCHEMA_PATH.read_text(encoding="utf-8"))
