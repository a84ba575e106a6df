"""One command stream for a debug session or a replay: the terminal's lines and the browser's, in order.

A :class:`CommandGateway` is the iterable a :class:`~executive.debugger.Debugger`
or :class:`~executive.replay.Replay` runs (``target.run(gateway)``), so the
browser's buttons are the terminal's commands, executed by the same
interpreter in the same thread, one after the other. A thread reads the
terminal into the queue; the browser's ``POST /command`` puts its lines there
too. Between two commands the gateway has the view take a snapshot, so the
page shows what each command did.

``pause`` is not queued: it asks the debugger to stop a running ``continue``
or ``step N`` after the current tick (:meth:`Debugger.request_pause`).
``goto INDEX`` (the replay's timeline slider) moves a replay to a record.
With the view open, the end of the terminal's input does not end the session:
the browser drives it until ``quit`` (or Ctrl-C).
"""

from __future__ import annotations

import queue
import threading
from typing import IO, Any, Iterable, Iterator

from .._cli_util import PROMPT

QUEUED = 32  # commands waiting at most; more are refused (the browser says so)
_EOF = object()


class CommandGateway:
    def __init__(self, view: Any, target: Any, out: IO[str], terminal: Iterable[str] | None, *, echo: bool):
        self.view = view
        self.target = target
        self.out = out
        self.echo = echo  # the target echoes every line itself (piped input)
        self.queue: queue.Queue = queue.Queue(QUEUED)
        self.busy = False
        self._closed = threading.Event()
        if terminal is not None:
            threading.Thread(target=self._read, args=(terminal,), name="live-view-terminal", daemon=True).start()

    def _read(self, terminal: Iterable[str]) -> None:
        try:
            for line in terminal:
                if line.strip().split()[:1] == ["pause"]:
                    self._pause()
                    continue
                self.queue.put((line, "terminal"))
        except Exception:  # a terminal that cannot be read is an ended one
            pass
        self.queue.put((_EOF, "terminal"))

    def _pause(self) -> str:
        request = getattr(self.target, "request_pause", None)
        if request is None:
            return "nothing runs here to pause"
        request()
        return "pause requested" if self.busy else "nothing is running (pause applies to continue and step N)"

    def submit(self, line: str) -> tuple[int, dict]:
        """A line from the browser: 202 queued (or done, for ``pause``), 400/503 refused."""
        line = " ".join(line.split())
        if not line:
            return 400, {"error": "an empty command"}
        if line == "pause":
            return 202, {"done": self._pause()}
        if self._closed.is_set():
            return 409, {"error": "the session has ended"}
        if line.startswith("goto "):  # a slider moved: only its last position matters
            self._drop_pending_gotos()
        try:
            self.queue.put_nowait((line, "browser"))
        except queue.Full:
            return 503, {"error": f"{QUEUED} commands are already waiting"}
        return 202, {"queued": line, "busy": self.busy}

    def _drop_pending_gotos(self) -> None:
        kept = []
        try:
            while True:
                item = self.queue.get_nowait()
                if not (isinstance(item[0], str) and item[0].startswith("goto ")):
                    kept.append(item)
        except queue.Empty:
            pass
        for item in kept:
            self.queue.put_nowait(item)

    def close(self) -> None:
        self._closed.set()

    def __iter__(self) -> Iterator[str]:
        said_eof = False
        while not self._closed.is_set():
            self.busy = False
            self.view.capture("paused", force=True)  # what the last command did
            line, source = self.queue.get()
            if line is _EOF:
                if not said_eof:
                    said_eof = True
                    self.out.write(f"(the terminal's input ended; the browser at {self.view.url} drives the "
                                   "session until quit, or Ctrl-C)\n")
                    self.out.flush()
                continue
            if source == "browser" and not self.echo:
                self.out.write(f"{PROMPT}{line}    # from the browser\n")
            if line.startswith("goto "):
                self._goto(line)
                continue
            self.busy = True
            yield line

    def _goto(self, line: str) -> None:
        """``goto INDEX``: a replay to its record INDEX (-1: before the first tick)."""
        goto = getattr(self.target, "goto", None)
        records = getattr(self.target, "records", None)
        try:
            index = int(line.split()[1])
        except (IndexError, ValueError):
            index = None
        if goto is None or records is None or index is None or not -1 <= index < len(records):
            self.out.write("goto takes a record index of a replay\n")
            return
        goto(index)  # quietly: the page shows where the replay stands
