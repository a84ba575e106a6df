"""What a run prints on the console: one line per status change of a non-trivial node, errors, progress of
long-running skills, and the closing summary."""

from __future__ import annotations

from typing import IO, TYPE_CHECKING, Callable

from py_trees.common import Status

from .builder import BuiltTree
from .ticker import Change, TickRecord

if TYPE_CHECKING:
    from .runner import RunResult

PROGRESS_INTERVAL = 1.0  # s of clock time between two progress lines of one running skill


class Reporter:
    """Prints one line per status change of a non-trivial node, errors, and the final summary."""

    def __init__(self, out: IO[str]):
        self.out = out
        self._shown: dict[str, tuple[str, float]] = {}  # node path -> (feedback last printed, when)

    def record(self, record: TickRecord) -> None:
        where = f"tick {record.tick} t={record.time:.2f}" if record.event == "tick" else f"halt t={record.time:.2f}"
        lines = []
        for c in record.changes:
            if c.trivial or c.node is None or not _shown(c):
                continue
            note = " (halted)" if c.new is Status.INVALID else ""
            msg = f": {c.message}" if c.message and c.new is not Status.INVALID else ""
            lines.append(f"{where} {c.node}: {c.old.name} -> {c.new.name}{note}{msg}\n")
        for e in record.errors:
            lines.append(f"{where} {e['path']}: error in {e.get('phase', 'tick')}: {e['error']}\n")
        if lines:
            self.out.write("".join(lines))
            self.out.flush()  # a pipe (| tee) shows progress as it happens

    def progress(self, record: TickRecord, built: BuiltTree, message: Callable) -> None:
        """A RUNNING skill whose feedback changed without a status change: one line, at most every
        ``PROGRESS_INTERVAL`` s of clock time per node (a long slide says where it is, not only "approach")."""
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
        if lines:
            self.out.write("".join(lines))
            self.out.flush()

    def summary(self, result: RunResult, root_name: str) -> None:
        clock = "sim" if result.summary.get("clock") == "sim" else "wall clock"
        cause = f": {result.cause['message']}" if result.cause else ""
        self.out.write(f"{root_name}: {result.outcome} after {result.ticks} tick(s), "
                       f"{result.sim_time:.2f} s {clock} time, {result.wall_time:.2f} s wall (exit {result.exit_code})"
                       f"{cause}\n")
        self.out.flush()


def _shown(c: Change) -> bool:
    # a reset of a finished node (SUCCESS/FAILURE -> INVALID) is bookkeeping, not news
    return not (c.new is Status.INVALID and c.old is not Status.RUNNING)
