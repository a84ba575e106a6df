"""What the live view and the recorder cost a run: the default mission's tick rate with and without them; prints JSON.

In one process, ``--repeat`` rounds (after one warm-up run); in each round every configuration runs right
next to a baseline run of its own (after it in even rounds, before it in odd ones: the later run of two was
often dearer whatever it ran), and its slowdown is taken against that one (paired: the machine's speed
drifts over minutes, and a round's later runs were slower whatever they ran):

- ``baseline``: ``run_tree(trees/ironing.yaml, fast=True)`` (the default scenario, the sim profile);
- ``serve_3_sse``: the same with a :class:`executive.live.LiveView` and three bare event-stream
  readers open on it all the time (threads of this process reading every byte: the view's own
  cost, as with browsers on other machines);
- ``serve_3_chromium``: the same with three pages of Debian's headless Chromium on this machine
  following it (their rendering competes with the run for the same cores);
- ``serve_3_bare``: the same with three headless Chromium processes started by hand on the page's
  address, with nothing attached to them (Playwright follows every event of its pages through the
  DevTools protocol, which costs their browser and its driver CPU on every frame: these are what
  a user's browser costs);
- ``record``: the same with an :class:`executive.recording.McapRecorder`.

The browsers are started and opened on the page before the run, and the run starts once they have
settled (``browsers_startup_cpu_s``: what their start-up took, not counted in the run).
Per configuration (medians over the rounds): ``tick_rate`` = ticks / the tick
loop's wall time, and its ``slowdown_pct``: the median over the rounds of its slowdown against the
baseline run just before it (``slowdown_pct_runs``); on a loaded
machine that figure is noise, so the CPU is accounted too, per tick:
``tick_thread_ms`` (the thread that ticks, observers included),
``observer_ms`` (what the observers' calls took in it), ``other_threads_ms``
(every other thread of this process: the publisher, the server, the writer,
the simulated CAN nodes), of which ``feature_threads_ms`` are the view's
(publisher and server) or the recorder's (writer), ``browsers_ms`` (the
Chromium processes; ``browser_ms_per_page_frame``: per frame and page), ``driver_ms``
(Playwright's driver, which follows the pages' events for the bench: no cost of a user's browser), and ``cpu_overhead_pct`` = (observer_ms +
feature_threads_ms) / the baseline's tick_thread_ms: what the feature adds
to the run's own CPU, which is what slows a run on a machine with a core to spare;
``within_target`` compares both with the target.
What the ticking thread pays outside the observers' calls, per tick: ``tee_ms`` (the run's output through the
view's or the recorder's tee), ``tick_thread_sys_ms`` (its kernel time, from ``/proc/thread-self/stat``),
``tick_thread_switches`` (its voluntary context switches: waits, mostly for the interpreter lock another thread
holds), ``tick_thread_preempted`` (involuntary ones) and ``tick_thread_faults`` (minor page faults).
Targets (issue 16): <= 5 % slower with the view and 3 clients, <= 10 % with the recording.
``--clients sse,chromium,bare`` chooses the served configurations (default ``sse,chromium``; ``both``: the same).
``--pin`` runs every thread of this process (the run, the view's publisher and server, the recorder's writer, the
simulated CAN nodes) on the first core and the browsers and event-stream readers on the others (``pinned`` in the
JSON): the browsers then no longer compete with the run for its core, as on a user's machine with a core to spare,
while the view's and the recorder's own threads still do; the tick rates then measure what the feature costs
the run (on a 2-core machine that is the only way to see it within the noise of two runs sharing both cores).
``--realtime`` paces every run in real time at the tree's rate, as on a rig (the default mission then takes
about a minute a run): a feature slows such a run only where a tick overruns 1/rate, which ``late_ticks_runs``
and ``behind_s_runs`` count (from the run's summary), and the tick rate stays the tree's otherwise.
Usage: ``.venv/bin/python bench/live.py [--repeat N] [--clients sse,chromium,bare] [--max-rate FPS] [--pin] [--realtime]``
"""

from __future__ import annotations

import argparse
import atexit
import http.client
import io
import json
import os
import shutil
import statistics
import tempfile
import threading
import time
from pathlib import Path

from _project import ROOT  # noqa: E402  (first: bench/executive.py must not shadow the package)

from executive.live import LiveView  # noqa: E402
from executive.live.view import MAX_RATE  # noqa: E402
from executive.recording import McapRecorder  # noqa: E402
from executive.runner import run_tree  # noqa: E402

MISSION = ROOT / "trees" / "ironing.yaml"
TARGETS = {"serve_3_sse": 5.0, "serve_3_chromium": 5.0, "serve_3_bare": 5.0, "record": 10.0}  # % slower than the baseline at most (issue 16)
THREAD_ACCOUNTS = ("tee_ms", "tick_thread_sys_ms", "tick_thread_switches", "tick_thread_preempted",
                   "tick_thread_faults")  # per tick, medians in "tick_thread"
CHROMIUM_FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync"]


class Timed:
    """An observer's calls, timed on the calling thread's CPU clock."""

    def __init__(self, inner):
        self.inner = inner
        self.name = getattr(inner, "name", type(inner).__name__)
        self.seconds = 0.0

    def _call(self, method: str, arg) -> None:
        t = time.thread_time()
        try:
            getattr(self.inner, method)(arg)
        finally:
            self.seconds += time.thread_time() - t

    def started(self, session) -> None:
        self._call("started", session)

    def record(self, record) -> None:
        self._call("record", record)

    def closed(self, result) -> None:
        self._call("closed", result)


class TimedStream:
    """A text stream whose writes are timed on the calling thread's CPU clock (the tee of the run's output)."""

    def __init__(self, inner):
        self.inner = inner
        self.seconds = 0.0

    def write(self, text: str):
        t = time.thread_time()
        try:
            return self.inner.write(text)
        finally:
            self.seconds += time.thread_time() - t

    def flush(self) -> None:
        self.inner.flush()

    def __getattr__(self, name: str):
        return getattr(self.inner, name)


def thread_counters() -> dict[str, float]:
    """The calling thread's kernel CPU seconds, context switches and minor page faults so far (Linux)."""
    with open("/proc/thread-self/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    with open("/proc/thread-self/status") as f:
        status = dict(line.split(":", 1) for line in f if "ctxt_switches" in line)
    return {"sys": int(fields[12]) / os.sysconf("SC_CLK_TCK"), "faults": int(fields[7]),
            "switches": int(status["voluntary_ctxt_switches"]), "preempted": int(status["nonvoluntary_ctxt_switches"])}


def descendants_cpu() -> tuple[float, float]:
    """CPU seconds (user + system) of this process's descendants now: (Chromium's processes, the others:
    Playwright's driver, which a user's browser does not have)."""
    parents: dict[int, int] = {}
    times: dict[int, float] = {}
    tick = os.sysconf("SC_CLK_TCK")
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        parents[int(entry)] = int(fields[1])
        times[int(entry)] = (int(fields[11]) + int(fields[12])) / tick
    mine, frontier = set(), {os.getpid()}
    while frontier:
        frontier = {p for p, parent in parents.items() if parent in frontier} - mine
        mine |= frontier
    chromium = 0.0
    for p in mine:
        try:
            with open(f"/proc/{p}/cmdline", "rb") as f:
                argv0 = f.read().replace(b"\0", b" ").split(b" ", 1)[0]  # Chromium rewrites its own title
        except OSError:
            argv0 = b""
        if b"chrom" in argv0:
            chromium += times[p]
    return chromium, sum(times[p] for p in mine) - chromium


BROWSER_CORES: set[int] | None = None  # with --pin: the cores the browsers and readers run on


def on_browser_cores() -> None:
    """The calling thread (and what it starts from now on) on :data:`BROWSER_CORES`, when pinned."""
    if BROWSER_CORES:
        os.sched_setaffinity(0, BROWSER_CORES)


def pin_process(cores: set[int]) -> None:
    """Every thread of this process on ``cores``; threads started later inherit it from their starter."""
    for tid in os.listdir("/proc/self/task"):
        try:
            os.sched_setaffinity(int(tid), cores)
        except ProcessLookupError:  # a thread that ended meanwhile
            pass


class SSEClients:
    """Bare event-stream readers (threads), each reading every byte the server sends."""

    def __init__(self, url_port: int, n: int):
        self.bytes = [0] * n
        self.stop = threading.Event()
        self.threads = [threading.Thread(target=self._read, args=(url_port, i), daemon=True) for i in range(n)]
        for t in self.threads:
            t.start()

    def _read(self, port: int, i: int) -> None:
        on_browser_cores()
        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
        conn.request("GET", "/events")
        resp = conn.getresponse()
        while not self.stop.is_set():
            chunk = resp.fp.read1(65536)
            if not chunk:
                break
            self.bytes[i] += len(chunk)

    def close(self) -> None:
        self.stop.set()


def chromium_executable() -> str:
    """Chromium, started so that it keeps the priority it is given.

    As root, Chromium raises its own processes' and threads' priority (its browser and GPU processes
    at nice -8, renderers at 0), above a run started with ``nice``, which no user's browser can do:
    as root it is started through ``setpriv`` without CAP_SYS_NICE (a wrapper script in a temporary
    folder, since Playwright takes one executable).
    """
    exe = shutil.which("chromium") or "/usr/bin/chromium"
    setpriv = shutil.which("setpriv")
    if os.geteuid() != 0 or setpriv is None:
        return exe
    folder = tempfile.mkdtemp(prefix="live-bench-")
    atexit.register(shutil.rmtree, folder, ignore_errors=True)
    wrapper = Path(folder) / "chromium"
    wrapper.write_text(f'#!/bin/sh\nexec {setpriv} --inh-caps=-sys_nice --bounding-set=-sys_nice {exe} "$@"\n')
    wrapper.chmod(0o755)
    return str(wrapper)


class ChromiumClients:
    """Pages of one headless Chromium, each following the live view as a user's browser does."""

    def __init__(self, url: str, n: int):
        from playwright.sync_api import sync_playwright

        run_cores = os.sched_getaffinity(0)
        on_browser_cores()  # the driver and the browser it launches inherit the cores of this thread
        try:
            self._pw = sync_playwright().start()
            self.browser = self._pw.chromium.launch(executable_path=chromium_executable(),
                                                    args=CHROMIUM_FLAGS)
        finally:
            os.sched_setaffinity(0, run_cores)
        self.pages = []
        for _ in range(n):
            page = self.browser.new_page(viewport={"width": 1400, "height": 1000})
            page.goto(url)
            self.pages.append(page)

    def frames_seen(self) -> list[int]:
        return [int(p.evaluate("() => Number(document.body.dataset.seq || 0)")) for p in self.pages]

    def close(self) -> None:
        self.browser.close()
        self._pw.stop()


class BareChromium:
    """Headless Chromium processes, each with its own profile, opening the page with nothing attached to them."""

    def __init__(self, url: str, n: int):
        import subprocess

        self.dirs = [tempfile.mkdtemp(prefix="live-bench-chromium-") for _ in range(n)]
        exe = chromium_executable()
        self.procs = [subprocess.Popen([exe, "--headless", *CHROMIUM_FLAGS, f"--user-data-dir={d}",
                                        "--window-size=1400,1000", url],
                                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                       preexec_fn=on_browser_cores) for d in self.dirs]
        self.pages = self.procs

    def close(self) -> None:
        for p in self.procs:
            p.terminate()
        for p in self.procs:
            try:
                p.wait(10)
            except Exception:
                p.kill()
        for d in self.dirs:
            shutil.rmtree(d, ignore_errors=True)


SETTLED_CORES = 0.05  # the browsers are started up when they use less than this share of a core ...
SETTLE_WINDOW = 1.0  # ... over this many seconds
SETTLE_LIMIT = 60.0  # s waited at most


def settle() -> tuple[float, float]:
    """Wait until the browsers have started up (their processes together below :data:`SETTLED_CORES` of a core
    over :data:`SETTLE_WINDOW`, at most :data:`SETTLE_LIMIT` s); (their CPU seconds, wall seconds) waited.

    A headless Chromium takes about 4 s of CPU to start and 4 s more to open the page (measured on this
    machine): a browser a user opens once, not a cost of each tick. Counted in the run, it was most of
    ``browsers_ms`` at any frame rate."""
    start, t0 = descendants_cpu()[0], time.monotonic()
    before, t = start, t0
    while t - t0 < SETTLE_LIMIT:
        time.sleep(SETTLE_WINDOW)
        now, t1 = descendants_cpu()[0], time.monotonic()
        if now - before < SETTLED_CORES * (t1 - t):
            return now - start, t1 - t0
        before, t = now, t1
    return before - start, t - t0


def one_run(config: str, workdir: Path, max_rate: float | None = None, fast: bool = True) -> dict:
    observers, view, watchers, recorder, startup = [], None, None, None, None
    if config.startswith("serve_3_"):
        view = LiveView("127.0.0.1:0") if max_rate is None else LiveView("127.0.0.1:0", max_rate=max_rate)
        observers.append(Timed(view))
        watchers = (ChromiumClients(view.url, 3) if config == "serve_3_chromium" else
                    BareChromium(view.url, 3) if config == "serve_3_bare" else SSEClients(view.server.port, 3))
        deadline = time.monotonic() + 30
        while view.server.clients < 3 and time.monotonic() < deadline:
            time.sleep(0.05)
        startup = settle() if isinstance(watchers, (ChromiumClients, BareChromium)) else None
    elif config == "record":
        recorder = McapRecorder(workdir / "run.mcap")
        observers.append(Timed(recorder))
    out = io.StringIO()
    if view is not None:
        out = view.tee(out)
    if recorder is not None:
        out = recorder.tee(out)
    out = TimedStream(out)
    counters0 = thread_counters()
    (browsers0, driver0), process0, thread0 = descendants_cpu(), time.process_time(), time.thread_time()
    result = run_tree(MISSION, fast=fast, max_ticks=20000, out=out, observers=observers)
    if view is not None:
        view.flush()
    thread = time.thread_time() - thread0
    process = time.process_time() - process0
    counters = {k: v - counters0[k] for k, v in thread_counters().items()}
    browsers, driver = descendants_cpu()
    browsers, driver = browsers - browsers0, driver - driver0
    ms = 1000 / result.ticks
    row = {"ticks": result.ticks, "outcome": result.outcome, "tick_rate": result.ticks / result.wall_time,
           "tick_thread_ms": thread * ms, "observer_ms": sum(o.seconds for o in observers) * ms,
           "other_threads_ms": (process - thread) * ms, "browsers_ms": browsers * ms, "driver_ms": driver * ms,
           "feature_threads_ms": (view or recorder).cpu_seconds * ms if (view or recorder) else 0.0,
           "tee_ms": out.seconds * ms, "tick_thread_sys_ms": counters["sys"] * ms,
           "tick_thread_switches": counters["switches"] / result.ticks,
           "tick_thread_preempted": counters["preempted"] / result.ticks,
           "tick_thread_faults": counters["faults"] / result.ticks,
           "late_ticks": result.summary.get("late_ticks", 0), "behind_s": result.summary.get("behind_s", 0.0)}
    if view is not None:
        row["frames_built"] = view.frames_built
        if startup is not None:
            row["browsers_startup_cpu_s"], row["browsers_startup_wall_s"] = startup
        if isinstance(watchers, (ChromiumClients, BareChromium)):  # one page's frame to its browser (all processes)
            row["browser_ms_per_page_frame"] = 1000 * browsers / max(1, view.frames_built) / len(watchers.pages)
        if isinstance(watchers, ChromiumClients):
            row["frames_shown_by_each_page"] = watchers.frames_seen()
        view.close()
        watchers.close()
    if recorder is not None:
        row["mcap_bytes"] = (workdir / "run.mcap").stat().st_size
        row["mcap_messages"] = recorder.messages
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--clients", default="sse,chromium",
                        help="the served configurations, comma-separated: sse, chromium, bare (default: sse,chromium)")
    parser.add_argument("--max-rate", type=float, default=None,
                        help="the live view's frames a second in all, shared by its browsers (default: the view's own, 10)")
    parser.add_argument("--realtime", action="store_true",
                        help="every run paced in real time at the tree's rate (as on a rig), not on the fast clock")
    parser.add_argument("--pin", action="store_true",
                        help="this process on the first core, the browsers and readers on the others")
    args = parser.parse_args()
    global BROWSER_CORES
    pinned = None
    if args.pin:
        cores = sorted(os.sched_getaffinity(0))
        if len(cores) < 2:
            parser.error(f"--pin needs 2 cores or more; this process may use {len(cores)}")
        BROWSER_CORES = set(cores[1:])
        pin_process({cores[0]})
        pinned = {"run": [cores[0]], "browsers": cores[1:]}
    kinds = ["sse", "chromium"] if args.clients == "both" else [c for c in args.clients.split(",") if c]
    if not kinds or set(kinds) - {"sse", "chromium", "bare"}:
        parser.error("--clients: a comma-separated list of sse, chromium and bare")
    served = tuple(f"serve_3_{c}" for c in kinds)
    configs = ("baseline", *served, "record")
    runs: dict[str, list[dict]] = {c: [] for c in configs}
    fast = not args.realtime
    load_at_start = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        workdir = Path(tmp)
        run_tree(MISSION, fast=True, max_ticks=75, out=io.StringIO())  # warm-up: imports, model, caches
        pairs: dict[str, list[float]] = {c: [] for c in configs[1:]}  # per config: its rate / its baseline's
        for round_ in range(args.repeat):
            for c in configs[1:]:
                if round_ % 2 == 0:  # odd rounds: the configuration first, then its baseline (ABBA)
                    base_run = one_run("baseline", workdir, fast=fast)
                    run = one_run(c, workdir, args.max_rate, fast)
                else:
                    run = one_run(c, workdir, args.max_rate, fast)
                    base_run = one_run("baseline", workdir, fast=fast)
                runs["baseline"].append(base_run)
                runs[c].append(run)
                pairs[c].append(run["tick_rate"] / base_run["tick_rate"])
    med = {c: {k: statistics.median(r[k] for r in runs[c]) for k in
               ("tick_rate", "tick_thread_ms", "observer_ms", "feature_threads_ms", "other_threads_ms",
                "browsers_ms", "driver_ms", *THREAD_ACCOUNTS)} for c in configs}
    base = med["baseline"]
    report = {"mission": str(MISSION.relative_to(ROOT)), "repeat": args.repeat, "clock": "fast" if fast else "real time",
              "max_rate": args.max_rate or MAX_RATE,
              "cores": os.cpu_count(), "pinned": pinned, "load_average": [round(load_at_start, 2), round(os.getloadavg()[0], 2)]}
    for c in configs:
        m = med[c]
        entry = {"tick_rate_median": round(m["tick_rate"], 2),
                 "tick_rate_runs": [round(r["tick_rate"], 2) for r in runs[c]],
                 "ms_per_tick": {k: round(m[k], 3) for k in ("tick_thread_ms", "observer_ms", "feature_threads_ms",
                                                              "other_threads_ms", "browsers_ms", "driver_ms")},
                 "tick_thread": {k: round(m[k], 3) for k in THREAD_ACCOUNTS},
                 "ticks": runs[c][0]["ticks"], "outcomes": sorted({r["outcome"] for r in runs[c]}),
                 "late_ticks_runs": [r["late_ticks"] for r in runs[c]],
                 "behind_s_runs": [r["behind_s"] for r in runs[c]]}
        if c != "baseline":
            entry["slowdown_pct"] = round(100 * (1 - statistics.median(pairs[c])), 2)
            entry["slowdown_pct_runs"] = [round(100 * (1 - r), 2) for r in pairs[c]]
            entry["cpu_overhead_pct"] = round(100 * (m["observer_ms"] + m["feature_threads_ms"])
                                              / base["tick_thread_ms"], 2)
            entry["target_pct"] = TARGETS[c]
            entry["within_target"] = {"slowdown": entry["slowdown_pct"] <= TARGETS[c],
                                      "cpu_overhead": entry["cpu_overhead_pct"] <= TARGETS[c]}
        for extra in ("frames_built", "frames_shown_by_each_page", "mcap_bytes", "mcap_messages"):
            if extra in runs[c][-1]:
                entry[extra] = runs[c][-1][extra]
        for extra in ("browsers_startup_cpu_s", "browsers_startup_wall_s"):
            if extra in runs[c][0]:
                entry[extra + "_median"] = round(statistics.median(r[extra] for r in runs[c]), 2)
        if "browser_ms_per_page_frame" in runs[c][0]:
            entry["browser_ms_per_page_frame_median"] = round(statistics.median(
                r["browser_ms_per_page_frame"] for r in runs[c]), 2)
        report[c] = entry
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
