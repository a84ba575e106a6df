"""The one-page HTML report (``index.html`` beside ``summary.json``): what a person reads after a run.

One self-contained page (no script from elsewhere, no build step): the
summary table; what is left, with reasons; per iteration its figure and what
was found, planned, done, skipped and dropped; in simulation each wrinkle's
height before and after (the ground truth); the robot's time per segment
kind (approach, press, pull, ...); and a timeline of the node states from
the tick log. Everything shown comes from the summary and the tick log, so
the page says nothing the data does not.
"""

from __future__ import annotations

import html
import json
from pathlib import Path

STATUS_COLOURS = {"RUNNING": "#4e79a7", "SUCCESS": "#59a14f", "FAILURE": "#e15759"}
TIMELINE_ROWS = 40  # nodes at most in the timeline (the shallowest first)

_CSS = """
body{font:14px/1.4 system-ui,sans-serif;margin:24px;color:#222;max-width:1400px}
h1{font-size:22px}h2{font-size:18px;margin-top:28px;border-bottom:1px solid #ddd}
table{border-collapse:collapse;margin:8px 0}td,th{border:1px solid #ccc;padding:3px 8px;text-align:left;
vertical-align:top}th{background:#f3f3f3}.ok{color:#2e7d32;font-weight:bold}.bad{color:#c62828;font-weight:bold}
img{max-width:100%;border:1px solid #ddd}.num{text-align:right;font-variant-numeric:tabular-nums}
svg text{font:11px system-ui,sans-serif}
"""


def _e(value) -> str:
    return html.escape(str(value))


def _table(rows: list[tuple], header: tuple | None = None, cls: str = "") -> str:
    out = [f'<table class="{cls}">']
    if header:
        out.append("<tr>" + "".join(f"<th>{_e(h)}</th>" for h in header) + "</tr>")
    for row in rows:
        out.append("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>")
    out.append("</table>")
    return "".join(out)


def _summary(s: dict) -> str:
    good = s.get("exit_code") == 0
    rows = [("outcome", f'<span class="{"ok" if good else "bad"}">{_e(s.get("outcome"))}</span>'
             + (f" ({_e(s['mission_outcome'])})" if s.get("mission_outcome") else "")),
            ("exit code", _e(s.get("exit_code"))), ("tree", _e(s.get("tree"))),
            ("scenario", _e(s.get("scenario"))), ("hardware", _e(s.get("hardware"))),
            ("ticks", _e(s.get("ticks"))), ("clock time", f"{s.get('sim_time', 0):.2f} s ({_e(s.get('clock'))})"),
            ("wall time", f"{s.get('wall_time', 0):.2f} s")]
    if "iterations" in s:
        rows += [("iterations", _e(s["iterations"])), ("pulls done", _e(s.get("pulls_done"))),
                 ("wrinkles ironed", f"{_e(s.get('wrinkles_ironed'))} in {_e(s.get('iron_actions_done'))} action(s)"),
                 ("robot time", f"{s.get('robot_time_s', 0):.1f} s"), ("iron travel", f"{s.get('travel_m', 0):.3f} m")]
    if s.get("behind_s"):
        rows.append(("behind real time", f"{s['behind_s']:.2f} s"))
    return _table([(f"<b>{_e(k)}</b>", v) for k, v in rows], cls="summary")


def _left(s: dict) -> str:
    items = s.get("left") or []
    truth = s.get("ground_truth") or {}
    parts = []
    if items:
        parts.append(_table([(_e(i.get("what")), _e(i.get("why")), _e(i.get("check", ""))) for i in items],
                            ("what", "why it is left", "check"), cls="left"))
    elif "iterations" in s:
        parts.append("<p>Nothing the last scan found is left undone.</p>")
    if truth:
        parts.append(f"<p>Ground truth: {len(truth.get('wrinkles_left', []))} wrinkle(s) and "
                     f"{len(truth.get('bumps_left', []))} bump(s) left, {len(truth.get('scorch_marks', []))} scorch "
                     f"mark(s), {len(truth.get('contacts_on_bumps', []))} iron contact(s) on a bump, longest dwell "
                     f"{truth.get('max_dwell_s', 0):.2f} s.</p>")
    if s.get("errors"):
        parts.append(_table([(_e(e.get("path")), _e(e.get("phase", "")), _e(e.get("error"))) for e in s["errors"]],
                            ("node", "phase", "error"), cls="errors"))
    return "".join(parts)


def _iterations(s: dict) -> str:
    figures = set(s.get("figures") or [])
    parts = []
    for r in s.get("per_iteration") or []:
        n = r.get("iteration")
        parts.append(f'<h3 id="iteration-{_e(n)}">Iteration {_e(n)}{" — clear" if r.get("clear") else ""}</h3>')
        if f"iteration-{n}.png" in figures:
            parts.append(f'<img class="figure" src="iteration-{_e(n)}.png" alt="iteration {_e(n)}">')
        rows = [("found", f"{r.get('bumps_found', 0)} bump(s) ({r.get('bumps_to_pull', 0)} to pull), "
                          f"{r.get('wrinkles_found', 0)} wrinkle(s) ({r.get('wrinkles_to_iron', 0)} to iron)"),
                ("planned", f"{r.get('pulls_planned', 0)} pull(s), {r.get('iron_actions_planned', 0)} ironing action(s)"),
                ("done", ", ".join(f"{_e(d['action'])} ({d['robot_time']:.1f} s)" for d in r.get("done", [])) or "—")]
        rows += [("skipped", f"{_e(x['action'])}: {_e(x['reason'])}") for x in r.get("skipped", [])]
        rows += [("dropped", f"{_e(x['what'])}: {_e(x['reason'])}") for x in r.get("rejected", [])]
        rows += [("left", f"{_e(x.get('what'))}: {_e(x.get('why'))}") for x in r.get("left", [])]
        parts.append(_table([(f"<b>{k}</b>", v) for k, v in rows], cls="iteration"))
    return "".join(parts)


def _wrinkle_heights(s: dict) -> str:
    if "ground_truth" not in s:
        return "<p>No ground truth (not a simulated run).</p>"
    wrinkles = s["ground_truth"].get("wrinkles") or []
    if not wrinkles:
        return "<p>The scenario has no wrinkles.</p>"
    top = max(max(w["height"], w["max_height"]) for w in wrinkles) or 1.0
    rows = []
    for w in wrinkles:
        before, after = 1000 * w["height"], 1000 * w["max_height"]
        bar = (f'<svg width="204" height="14"><rect width="{200 * w["height"] / top:.1f}" height="6" fill="#bbb"/>'
               f'<rect y="7" width="{200 * w["max_height"] / top:.1f}" height="6" fill="#e15759"/></svg>')
        rows.append((_e(w["index"]), _e(w.get("origin", "")), f'<span class="num">{before:.2f}</span>',
                     f'<span class="num">{after:.2f}</span>', bar))
    return _table(rows, ("wrinkle", "origin", "before (mm)", "after (mm)", "grey before, red after"), cls="heights")


def _segment_times(s: dict) -> str:
    totals: dict[str, float] = {}
    for r in s.get("per_iteration") or []:
        for d in r.get("done", []):
            kind = "pull" if str(d.get("action", "")).startswith("pull") else "iron"
            for label, t in (d.get("segments") or {}).items():
                totals[f"{kind}: {label}"] = totals.get(f"{kind}: {label}", 0.0) + float(t)
    if not totals:
        return "<p>No robot motion.</p>"
    whole = sum(totals.values()) or 1.0
    rows = [(_e(k), f'<span class="num">{v:.2f}</span>', f'<span class="num">{100 * v / whole:.0f}%</span>')
            for k, v in sorted(totals.items(), key=lambda kv: -kv[1])]
    return _table(rows, ("segment", "robot time (s)", "share"), cls="segments")


def node_intervals(log_path: Path | None) -> tuple[list[tuple[str, list[tuple[float, float, str]]]], float]:
    """Per YAML node (shallowest first): (start, end, status) intervals from the tick log; and the end time."""
    if log_path is None or not Path(log_path).exists():
        return [], 0.0
    from .ticklog import read_log

    log = read_log(log_path)
    yaml = [n for n in log.header.get("yaml") or [] if not n.get("trivial")]
    outer = {n["outer"]: n["path"] for n in yaml}
    state: dict[str, tuple[str, float]] = {}
    spans: dict[str, list[tuple[float, float, str]]] = {n["path"]: [] for n in yaml}
    t = 0.0
    for record in log.records:
        t = float(record["time"])
        for c in record["changes"]:
            path = outer.get(c["path"])
            if path is None:
                continue
            if path in state:
                status, since = state.pop(path)
                spans[path].append((since, t, status))
            if c["to"] != "INVALID":
                state[path] = (c["to"], t)
    end = float(log.end["time"]) if log.end else t
    end = max(end, t)
    for path, (status, since) in state.items():
        spans[path].append((since, end, status))
    rows = [(p, [(a, max(b, a + 1e-3), st) for a, b, st in spans[p]]) for p in sorted(
        (p for p in spans if spans[p]), key=lambda p: (p.count("/"), [n["path"] for n in yaml].index(p)))]
    return rows[:TIMELINE_ROWS], end


def _timeline(log_path: Path | None) -> str:
    rows, end = node_intervals(log_path)
    if not rows:
        return "<p>No tick log.</p>"
    label_w, width, row_h = 330, 900, 16
    scale = width / max(end, 1e-6)
    rows = sorted(rows, key=lambda r: r[0])  # tree order reads like the tree
    out = [f'<svg class="timeline" width="{label_w + width + 10}" height="{row_h * len(rows) + 30}">']
    for i, (path, spans) in enumerate(rows):
        y = i * row_h
        out.append(f'<text x="0" y="{y + 12}">{_e(path)}</text>')
        for a, b, status in spans:
            out.append(f'<rect class="span" x="{label_w + a * scale:.1f}" y="{y + 2}" '
                       f'width="{max((b - a) * scale, 1):.1f}" height="{row_h - 4}" fill="{STATUS_COLOURS[status]}">'
                       f"<title>{_e(path)}: {status} {a:.1f}-{b:.1f} s</title></rect>")
    y = row_h * len(rows) + 14
    for k in range(0, 11):
        x = label_w + k * width / 10
        out.append(f'<text x="{x:.0f}" y="{y}" text-anchor="middle">{end * k / 10:.0f}</text>')
    out.append(f'<text x="{label_w + width / 2:.0f}" y="{y + 14}" text-anchor="middle">clock time (s)</text></svg>')
    legend = " ".join(f'<span style="color:{c}">&#9632;</span> {s}' for s, c in STATUS_COLOURS.items())
    return "".join(out) + f"<p>{legend}</p>"


def render_html(summary: dict, log_path: Path | None) -> str:
    title = f"{Path(str(summary.get('tree', 'run'))).name}: {summary.get('outcome')}"
    sections = [("Summary", _summary(summary)), ("What is left", _left(summary))]
    if summary.get("per_iteration"):
        sections += [("Iterations", _iterations(summary)), ("Wrinkle heights (ground truth)", _wrinkle_heights(summary)),
                     ("Robot time per segment", _segment_times(summary))]
    sections.append(("Timeline of the node states", _timeline(log_path)))
    body = "".join(f"<h2>{_e(name)}</h2>{content}" for name, content in sections)
    data = html.escape(json.dumps({"format": summary.get("format"), "outcome": summary.get("outcome")}))
    return (f'<!DOCTYPE html><html lang="en"><head><meta charset="utf-8"><title>{_e(title)}</title>'
            f"<style>{_CSS}</style></head><body data-summary=\"{data}\"><h1>{_e(title)}</h1>{body}"
            "<p>Data: <a href=\"summary.json\">summary.json</a> (ironing-report/1), "
            "<a href=\"ticks.jsonl\">ticks.jsonl</a> (ironing-ticklog/1).</p></body></html>\n")


def write_html(report_dir: Path, summary: dict, log_path: Path | None) -> Path:
    """Write ``index.html`` into ``report_dir``; its path."""
    path = Path(report_dir) / "index.html"
    path.write_text(render_html(summary, log_path), encoding="utf-8")
    return path
