"""What a sweep prints while it runs, and its summary at the end.

On a terminal, one live line is redrawn in place (done/total, passed so far and the pass rate,
missions running, elapsed, ETA), and each failed mission is printed above it as it finishes.
Elsewhere (a pipe, a CI log) nothing is redrawn: one line per finished mission, failures with
their reason, so the log reads as a list.
"""

from __future__ import annotations

import shutil
import sys
import time
from typing import IO


def plural(n: int, word: str) -> str:
    return f"{n} {word}" + ("" if n == 1 else "s")


def clock(seconds: float | None) -> str:
    """``1:02:03`` / ``2:03``; ``?`` when unknown."""
    if seconds is None:
        return "?"
    s = int(round(seconds))
    h, rest = divmod(s, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


def mission_line(record: dict) -> str:
    """One finished mission: ``seed-12: ok (2 iterations, 11.2 s)`` or ``seed-14: FAILED gave_up: ...``."""
    wall = f"{record['wall_time_s']:.1f} s" if record.get("wall_time_s") is not None else "?"
    if record["passed"]:
        how = f"{record['iterations']} iteration(s), " if record.get("iterations") is not None else ""
        safe = ", fault handled safely" if record.get("safety") and record["safety"]["fault_reached"] else ""
        return f"{record['mission']}: ok ({how}{wall}{safe})"
    code = f"exit {record['exit_code']}" if record.get("exit_code") is not None else record["outcome"]
    return f"{record['mission']}: FAILED ({code}, {wall}) {record['failure']}: {record['reason']}"


class Progress:
    """Tells the user how the sweep goes; ``stream`` is stdout unless a test gives another."""

    def __init__(self, total: int, stream: IO[str] | None = None, tty: bool | None = None):
        self.stream = stream if stream is not None else sys.stdout
        self.tty = self.stream.isatty() if tty is None else tty
        self.total = total
        self.done = 0
        self.passed = 0
        self.running = 0
        self.start = time.monotonic()
        self._shown = False

    def line(self) -> str:
        elapsed = time.monotonic() - self.start
        rate = f" ({100.0 * self.passed / self.done:.0f}%)" if self.done else ""
        eta = elapsed / self.done * (self.total - self.done) if self.done else None
        return (f"[{self.done}/{self.total}] {self.passed} passed{rate}, {self.running} running, "
                f"elapsed {clock(elapsed)}, ETA {clock(eta)}")

    def say(self, text: str) -> None:
        """A line of its own (above the live line on a terminal)."""
        self._clear()
        self.stream.write(text + "\n")
        self.redraw()

    def finished(self, record: dict, running: int) -> None:
        self.done += 1
        self.passed += bool(record["passed"])
        self.running = running
        if not self.tty:
            self.stream.write(f"[{self.done}/{self.total}] {mission_line(record)}\n")
            self.stream.flush()
        elif not record["passed"]:
            self.say(mission_line(record))
        else:
            self.redraw()

    def update(self, running: int) -> None:
        self.running = running
        self.redraw()

    def redraw(self) -> None:
        if not self.tty:
            return
        width = shutil.get_terminal_size((100, 24)).columns
        self.stream.write("\r" + self.line()[: max(20, width - 1)] + "\x1b[K")
        self.stream.flush()
        self._shown = True

    def close(self) -> None:
        self._clear()

    def _clear(self) -> None:
        if self.tty and self._shown:
            self.stream.write("\r\x1b[K")
            self._shown = False
        self.stream.flush()


def summary_lines(document: dict, written: list[str]) -> list[str]:
    """The summary a sweep prints at its end: totals, one line per failure, the files written."""
    t = document["totals"]
    lines = []
    if not document["complete"]:
        lines.append(f"interrupted: {t['missions']} of {t['planned']} missions finished")
    rate = f"{100.0 * t['success_rate']:.1f}%" if t["success_rate"] is not None else "-"
    lines.append(f"{plural(t['missions'], 'mission')}: {t['passed']} passed ({rate}), {t['cleared']} cleared")
    pw, it = t["robot_time_per_wrinkle_s"], t["iterations"]
    if pw["median"] is not None:
        lines.append(f"robot time per wrinkle (passed missions): median {pw['median']:.2f} s, p95 {pw['p95']:.2f} s "
                     f"over {plural(pw['missions'], 'mission')}")
    if it["median"] is not None:
        lines.append(f"iterations: median {it['median']:g}, mean {it['mean']:.2f}, max {it['max']}")
    if "faults" in t:
        f = t["faults"]
        lines.append(f"faults: {plural(f['missions'], 'mission')}, {f['reached']} reached, {f['safe']} safe, "
                     f"{f['unsafe']} unsafe")
    failed = [r for r in document["records"] if not r["passed"]]
    if failed:
        counts = ", ".join(f"{n} {k}" for k, n in t["failures"].items())
        lines.append(f"failures ({counts}):")
        lines += [f"  {mission_line(r)}" for r in failed]
    lines.append("wrote " + ", ".join(written))
    return lines
