"""What a run prints on the console: one line per status change of a non-trivial node, errors, progress of
long-running skills, and the closing summary.

- ``quiet``: only errors, warnings and the closing summary (the tick log and
  the report keep everything).
- A real-time run whose ticks take longer than ``1/rate`` says so once it
  has fallen :data:`BEHIND_WARNING` s behind, then at most every
  :data:`BEHIND_REPEAT` s of lag more, and in the summary.
- The closing summary: the root's outcome, ticks and times; for a mission
  (a blackboard with iteration records) the pulls done, wrinkles ironed,
  robot time, what is left with the reasons, and where the report is.
- :class:`ConsoleStream`: a closed output (``ironing run ... | head -2``)
  silences the console and nothing else: the run goes on to its end (a robot
  is never stopped mid-motion by a reader going away) and keeps its exit code.
"""

from __future__ import annotations

import os
from typing import IO, TYPE_CHECKING, Callable

from py_trees.common import Status

from .builder import BuiltTree
from .ticker import Change, TickRecord

if TYPE_CHECKING:
    from .runner import RunResult

PROGRESS_INTERVAL = 1.0  # s of clock time between two progress lines of one running skill
BEHIND_WARNING = 0.5  # s behind real time before a real-time run says so
BEHIND_REPEAT = 5.0  # s more behind before it says so again


class ConsoleStream:
    """A text stream that stops writing, silently, once its reader has gone (broken pipe, closed terminal).

    The first failed write points the file descriptor at /dev/null, so that
    Python's flush at exit does not fail either.
    """

    def __init__(self, stream: IO[str]):
        self.stream = stream
        self.closed_by_reader = False

    def write(self, text: str) -> int:
        if not self.closed_by_reader:
            try:
                self.stream.write(text)
            except (BrokenPipeError, ConnectionResetError, ValueError, OSError):
                self._reader_gone()
        return len(text)

    def flush(self) -> None:
        if not self.closed_by_reader:
            try:
                self.stream.flush()
            except (BrokenPipeError, ConnectionResetError, ValueError, OSError):
                self._reader_gone()

    def _reader_gone(self) -> None:
        self.closed_by_reader = True
        try:
            fd = self.stream.fileno()
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, fd)
            os.close(devnull)
        except (OSError, ValueError, AttributeError):
            pass

    def isatty(self) -> bool:
        try:
            return self.stream.isatty()
        except (OSError, ValueError, AttributeError):
            return False

    def __getattr__(self, name: str):
        return getattr(self.stream, name)


def console_stream(stream: IO[str]) -> ConsoleStream:
    return stream if isinstance(stream, ConsoleStream) else ConsoleStream(stream)


class Reporter:
    """Prints one line per status change of a non-trivial node, errors, and the final summary.

    ``period``: the tick period of a real-time run (None under ``--fast``), to
    say when the run falls behind; ``watch_pace = False`` turns that off (the
    debugger, whose prompt waits between ticks).
    """

    def __init__(self, out: IO[str], quiet: bool = False, period: float | None = None):
        self.out = out
        self.quiet = quiet
        self.period = period
        self.watch_pace = period is not None
        self.behind = 0.0  # s the ticks fell behind real time, in all
        self.late_ticks = 0
        self._said_behind = 0.0
        self._shown: dict[str, tuple[str, float]] = {}  # node path -> (feedback last printed, when)

    def _write(self, lines: list[str]) -> None:
        if lines:
            self.out.write("".join(lines))
            self.out.flush()  # a pipe (| tee) shows progress as it happens

    def record(self, record: TickRecord) -> None:
        where = f"tick {record.tick} t={record.time:.2f}" if record.event == "tick" else f"halt t={record.time:.2f}"
        lines = []
        for c in record.changes if not self.quiet else ():
            if c.trivial or c.node is None or not _shown(c):
                continue
            note = " (halted)" if c.new is Status.INVALID else ""
            msg = f": {c.message}" if c.message and c.new is not Status.INVALID else ""
            lines.append(f"{where} {c.node}: {c.old.name} -> {c.new.name}{note}{msg}\n")
        for e in record.errors:
            lines.append(f"{where} {e['path']}: error in {e.get('phase', 'tick')}: {e['error']}\n")
        self._write(lines)

    def progress(self, record: TickRecord, built: BuiltTree, message: Callable) -> None:
        """A RUNNING skill whose feedback changed without a status change: one line, at most every
        ``PROGRESS_INTERVAL`` s of clock time per node (a long slide says where it is, not only "approach")."""
        if self.quiet:
            return
        for c in record.changes:
            if c.node is not None:
                self._shown[c.node] = (c.message, record.time)
        lines = []
        for n in built.nodes:
            if n.trivial or n.inner.status is not Status.RUNNING or n.inner.children:
                continue
            text = message(n.outer)
            last = self._shown.get(n.path)
            if last is not None and (text == last[0] or record.time - last[1] < PROGRESS_INTERVAL):
                continue
            self._shown[n.path] = (text, record.time)
            if last is not None and text:
                lines.append(f"tick {record.tick} t={record.time:.2f} {n.path}: RUNNING: {text}\n")
        self._write(lines)

    def late(self, seconds: float, tick: int, time: float) -> None:
        """A real-time tick ended ``seconds`` after the next one was due (the runner's pacing says so)."""
        if not self.watch_pace or seconds <= 0:
            return
        self.behind += seconds
        self.late_ticks += 1
        threshold = BEHIND_WARNING if self._said_behind == 0.0 else self._said_behind + BEHIND_REPEAT
        if self.behind >= threshold:
            self._said_behind = self.behind
            self._write([f"warning: tick {tick} t={time:.2f}: {self.behind:.1f} s behind real time "
                         f"({self.late_ticks} tick(s) took longer than 1/rate = {self.period:g} s)\n"])

    def summary(self, result: RunResult, root_name: str) -> None:
        self._write(summary_lines(result, root_name, self.behind if self.watch_pace else 0.0,
                                  self.late_ticks, self.period))


def summary_lines(result: RunResult, root_name: str, behind: float = 0.0, late_ticks: int = 0,
                  period: float | None = None) -> list[str]:
    """The closing summary, one string per line."""
    from .mission_report import overview

    clock = "sim" if result.summary.get("clock") == "sim" else "wall clock"
    cause = f": {result.cause['message']}" if getattr(result, "cause", None) else ""
    lines = [f"{root_name}: {result.outcome} after {result.ticks} tick(s), "
             f"{result.sim_time:.2f} s {clock} time, {result.wall_time:.2f} s wall (exit {result.exit_code})"
             f"{cause}\n"]
    if behind >= BEHIND_WARNING:
        lines.append(f"  fell {behind:.1f} s behind real time: {late_ticks} tick(s) took longer than "
                     f"1/rate = {period:g} s\n")
    mission = overview(result.blackboard or {})
    if mission is not None:
        lines.append(f"  {mission['iterations']} iteration(s): {mission['pulls_done']} pull(s), "
                     f"{mission['wrinkles_ironed']} wrinkle(s) ironed in {mission['iron_actions_done']} action(s), "
                     f"robot time {mission['robot_time_s']:.1f} s; outcome {mission['mission_outcome']}\n")
        for record in (result.blackboard or {}).get("/iterations") or []:
            for r in list(record.get("rejected") or []) + list(record.get("skipped") or []):
                if r.get("check") not in ("threshold", "merged"):  # below the threshold, merged: not news
                    lines.append(f"  iteration {record.get('iteration')}: dropped {r.get('what') or r.get('action')}: "
                                 f"{r.get('reason')}\n")
        for item in mission["left"]:
            lines.append(f"  left: {item.get('what')}: {item.get('why')}\n")
    for e in result.errors[:3]:
        lines.append(f"  error: {e.get('path')}: {e.get('error')}\n")
    if len(result.errors) > 3:
        lines.append(f"  ... {len(result.errors) - 3} more error(s) in the report\n")
    if result.report_dir is not None:
        lines.append(f"  report: {result.report_dir}/summary.json"
                     + (f", {result.report_dir}/index.html" if result.summary.get("html") else "") + "\n")
    elif result.log_path is not None:
        lines.append(f"  tick log: {result.log_path}\n")
    return lines


def _shown(c: Change) -> bool:
    # a reset of a finished node (SUCCESS/FAILURE -> INVALID) is bookkeeping, not news
    return not (c.new is Status.INVALID and c.old is not Status.RUNNING)
