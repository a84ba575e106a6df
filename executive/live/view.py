"""The live view: a run observer that serves one web page following the run, a debug session or a replay.

Threads: the tick thread calls :meth:`LiveView.record` on every tick; it
records which blackboard keys changed (identity checks) and, when the
publisher has asked for one, takes a :class:`~.frames.Snapshot` (copies of
references) and hands it over in a one-slot mailbox: a newer snapshot
replaces one not yet published, so intermediate frames are dropped and the
tick thread never waits. The publisher thread builds the frame's JSON at
most ``max_rate`` times a second shared by the browsers open
(:meth:`LiveView.frame_rate`; 2 a second with none) and
queues it for every browser (:mod:`.server`: bounded queues that drop their
oldest frame). A debug session or replay also takes a snapshot after every
command (:mod:`.commands`).
"""

from __future__ import annotations

import json
import math
import sys
import threading
import time
from collections import OrderedDict, deque
from typing import IO, Any, Callable, Iterable

from .frames import FORMAT, FrameBuilder, LiveSource, ReplaySource, Snapshot, tree_nodes
from .images import colorbar_png
from .server import LiveServer, parse_address
from ..jsondata import jsonable

MAX_RATE = 10.0  # frames per second in all, shared by the browsers open (one browser: 10 a second)
MIN_RATE = 2.0  # frames per second each browser gets at least, however many are open
IDLE_RATE = 2.0  # frames per second with none (the latest frame is ready for the next one that opens)
IMAGES_KEPT = 12
CONSOLE_KEPT = 5000  # console lines kept for browsers that open late
CONSOLE_BATCH = 1000  # lines sent in one /console answer


class Console:
    """The lines the session printed, numbered, the last :data:`CONSOLE_KEPT` of them."""

    def __init__(self) -> None:
        self.lines: deque[str] = deque(maxlen=CONSOLE_KEPT)
        self.count = 0
        self._partial = ""
        self._lock = threading.Lock()

    def write(self, text: str) -> None:
        with self._lock:
            text = self._partial + text
            *done, self._partial = text.split("\n")
            self.lines.extend(done)
            self.count += len(done)

    def since(self, n: int, upto: int | None = None) -> dict:
        """Lines ``n`` onwards (at most :data:`CONSOLE_BATCH`), up to line ``upto`` (default: all printed);
        ``count`` is ``upto``."""
        with self._lock:
            count = self.count if upto is None else min(upto, self.count)
            first = self.count - len(self.lines)
            start = max(n, first)
            lines = list(self.lines)[start - first: max(start, min(count, start + CONSOLE_BATCH)) - first]
            return {"from": start, "next": start + len(lines), "count": count, "lines": lines}


class Tee:
    """A text stream that writes to ``stream`` and to the view's console."""

    def __init__(self, stream: IO[str], console: Console):
        self.stream = stream
        self.console = console

    def write(self, text: str) -> int:
        self.console.write(text)
        return self.stream.write(text)

    def flush(self) -> None:
        self.stream.flush()

    def isatty(self) -> bool:
        return bool(getattr(self.stream, "isatty", lambda: False)())

    def __getattr__(self, name: str) -> Any:
        return getattr(self.stream, name)


class LiveView:
    """Serves the live view on ``address`` (``[HOST:]PORT``); an observer for :class:`~executive.runner.Session`.

    ``mode`` is ``run``, ``debug`` or ``replay``. The port is bound at once (a
    busy port is a UsageError before anything starts); :meth:`close` stops serving.
    """

    name = "live view"

    def __init__(self, address: str | int, *, mode: str = "run", max_rate: float = MAX_RATE,
                 rig: bool = True):
        host, port = parse_address(str(address))
        self.mode = mode
        self.max_rate = float(max_rate)
        self.rig = rig
        self.console = Console()
        self.source: LiveSource | ReplaySource | None = None
        self.gateway: Any = None  # the CommandGateway of a debug session or replay
        self._images: OrderedDict[str, list] = OrderedDict()  # name -> [producer, bytes or None]
        self._images_lock = threading.Lock()
        self.builder = FrameBuilder(self._add_image)
        self._tree = json.dumps({"format": FORMAT, "mode": mode, "tree": None, "nodes": []})
        self._latest: str | None = None
        self._storage: dict = {}  # the blackboard of the latest frame, for /value
        self._mailbox: tuple[Snapshot, int] | None = None  # and the console's line count when it was taken
        self._cond = threading.Condition()
        self._due = True
        self._stopping = False
        self._published = 0
        self._seq = 0
        self._console_sent = 0  # console lines already sent in a frame
        self._publisher_cpu = 0.0
        self.frames_built = 0
        self.server = LiveServer(host, port, self)
        self.server.start()
        self._publisher = threading.Thread(target=self._publish_loop, name="live-view-publisher", daemon=True)
        self._publisher.start()

    def frame_rate(self, browsers: int) -> float:
        """Frames a second with ``browsers`` open: ``max_rate`` shared among them, at least :data:`MIN_RATE`.

        A browser costs its machine CPU for every frame it draws (headless Chromium rendering in software,
        ``bench/live_page.py``: about 30 ms a frame, 0.3 of a core at 10 a second), and a browser on the
        run's own machine takes it from the run: three at 10 frames a second slowed the default mission
        by 11-15 % on two cores (``bench/live.py``). Shared, the frames the view sends, and what drawing
        them costs, stay the same however many browsers follow."""
        return IDLE_RATE if browsers <= 0 else max(MIN_RATE, self.max_rate / browsers)

    @property
    def url(self) -> str:
        return self.server.url

    @property
    def cpu_seconds(self) -> float:
        """CPU time of the view's own threads so far: the publisher and the server (for bench/live.py)."""
        return self._publisher_cpu + self.server.cpu_seconds

    def announce(self, stream: IO[str] | None = None) -> None:
        """Say where the page is (stderr: the run's own lines stay on stdout)."""
        stream = stream or sys.stderr
        stream.write(f"live view: {self.url}\n")
        if not self.server.loopback:
            stream.write(f"warning: the live view listens on {self.server.host}: anyone who can reach this "
                         "machine can watch" + (" and drive the session\n" if self.mode != "run" else "\n"))
        stream.flush()

    def tee(self, stream: IO[str]) -> Tee:
        """``stream``, also copied to the page's console."""
        return Tee(stream, self.console)

    # ------------------------------------------------------------ observer
    def started(self, session: Any) -> None:
        self.source = LiveSource(session, rig=self.rig)
        self._set_tree(self.source.yaml_entries(), str(session.tree_path))
        self.capture("running", force=True)

    def record(self, record: Any) -> None:
        source = self.source
        if source is None:
            return
        source.note(record)
        if self._due:
            self.capture("running")

    def closed(self, result: Any) -> None:
        if self.source is None:
            return
        end = {"outcome": "ERROR", "exit_code": 1} if result is None else {
            "outcome": result.outcome, "exit_code": result.exit_code, "ticks": result.ticks,
            "sim_time": round(result.sim_time, 6), "wall_time": round(result.wall_time, 3)}
        if isinstance(self.source, LiveSource):
            self.source.note(None)
        self.capture("ended", end=end, force=True)

    # ------------------------------------------------------------ debug and replay
    def attach(self, target: Any) -> None:
        """Show ``target``'s breakpoints (a Debugger; a Replay becomes the source itself)."""
        if self.source is None and hasattr(target, "records") and hasattr(target, "goto"):
            self.source = ReplaySource(target)
            self._set_tree(self.source.yaml_entries(), str(target.log.header.get("tree")),
                           records=self.source.records())
        elif isinstance(self.source, LiveSource):
            self.source.target = target

    def commands(self, terminal: Iterable[str] | None, target: Any, out: IO[str], echo: bool) -> Iterable[str]:
        """The command lines for ``target.run()``: the terminal's and the browser's (see :mod:`.commands`)."""
        from .commands import CommandGateway

        self.attach(target)
        self.gateway = CommandGateway(self, target, out, terminal, echo=echo)
        return self.gateway

    # ------------------------------------------------------------ snapshots
    def capture(self, state: str, end: dict | None = None, force: bool = False) -> None:
        """Take a snapshot now (in the thread that owns the tree) and hand it to the publisher."""
        if self.source is None or (not force and not self._due):
            return
        snap = self.source.capture(state, end)
        with self._cond:
            self._mailbox = snap, self.console.count  # replaces one not yet published
            self._due = False
            self._seq += 1
            self._cond.notify()

    def _publish_loop(self) -> None:
        while True:
            with self._cond:
                while self._mailbox is None and not self._stopping:
                    self._cond.wait()
                if self._mailbox is None:
                    return
                (snap, lines), seq = self._mailbox, self._seq
                self._mailbox = None
            started = time.perf_counter()
            try:
                self._publish(snap, seq, lines)
            except Exception as e:  # a frame that cannot be built must not end the view
                sys.stderr.write(f"warning: live view: frame {seq} not built: {type(e).__name__}: {e}\n")
            self._publisher_cpu = time.thread_time()
            with self._cond:
                self._published = seq
                self._cond.notify_all()
            rate = self.frame_rate(self.server.clients)
            pause = 1.0 / rate - (time.perf_counter() - started)
            if pause > 0 and not self._stopping:
                with self._cond:
                    self._cond.wait_for(lambda: self._stopping, timeout=pause)
            self._due = True

    def _publish(self, snap: Snapshot, seq: int, lines: int) -> None:
        frame = self.builder.build(snap, seq)
        # the lines printed since the last frame, up to the snapshot (``lines``: what was printed when it was
        # taken, so a frame's lines go with its tree whenever it is published), ride along; a browser that
        # missed a frame asks /console
        batch = self.console.since(self._console_sent, lines)
        self._console_sent = batch["next"]
        frame["console"] = {"from": batch["from"], "count": batch["count"], "lines": batch["lines"]}
        text = _dumps(frame)
        self.frames_built += 1
        self._latest, self._storage = text, snap.storage
        self.server.broadcast("frame", text)
        if snap.end is not None:
            self.server.broadcast("end", _dumps(snap.end))

    def flush(self, timeout: float = 2.0) -> None:
        """Wait until the last snapshot taken is published (at most ``timeout`` s)."""
        with self._cond:
            self._cond.wait_for(lambda: self._published >= self._seq, timeout=timeout)

    def close(self) -> None:
        """Publish the last frame, let the browsers read it (at most 1 s), stop serving."""
        self.flush()
        self.server.drain(1.0)
        with self._cond:
            self._stopping = True
            self._cond.notify_all()
        self.server.close()
        self._publisher.join(timeout=2.0)
        if self.gateway is not None:
            self.gateway.close()

    # ------------------------------------------------------------ what the server asks
    def _set_tree(self, entries: list[dict], tree: str, records: list | None = None) -> None:
        data = {"format": FORMAT, "mode": self.mode, "tree": tree, "nodes": tree_nodes(entries)}
        if records is not None:
            data["records"] = records
        self._tree = _dumps(data)
        self.server.broadcast("tree", self._tree)

    def tree_event(self) -> str:
        return self._tree

    def latest_frame(self) -> str | None:
        return self._latest

    def _add_image(self, name: str, producer: Callable[[], tuple[bytes, str]]) -> None:
        with self._images_lock:
            self._images[name] = [producer, None]
            while len(self._images) > IMAGES_KEPT:
                self._images.popitem(last=False)

    def image(self, name: str) -> tuple[bytes, str] | None:
        if name == "colorbar.png":
            return colorbar_png(), "image/png"
        with self._images_lock:
            entry = self._images.get(name)
        if entry is None:
            return None
        if entry[1] is None:
            entry[1] = entry[0]()  # encoded once, in the server's thread
        return entry[1]

    def value(self, key: str) -> Any:
        """The whole blackboard value at ``key`` as the latest snapshot holds it (JSON-able)."""
        storage = self._storage
        if key not in storage:
            return {"key": key, "error": "not on the blackboard"}
        try:
            return {"key": key, "value": jsonable(storage[key])}
        except Exception as e:
            return {"key": key, "error": f"cannot render it: {type(e).__name__}: {e}"}

    def console_since(self, n: int) -> dict:
        return self.console.since(n)

    def command(self, line: str) -> tuple[int, dict]:
        if self.gateway is None:
            return 409, {"error": f"a {self.mode} view takes no commands (ironing debug --serve does)"}
        return self.gateway.submit(line)


def _dumps(data: Any) -> str:
    try:
        return json.dumps(data, separators=(",", ":"), allow_nan=False, default=str)
    except ValueError:  # a NaN somewhere: JSON has none
        return json.dumps(_finite(data), separators=(",", ":"), default=str)


def _finite(v: Any) -> Any:
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, dict):
        return {k: _finite(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_finite(x) for x in v]
    return v
