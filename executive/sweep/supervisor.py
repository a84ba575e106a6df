"""The pool task of a sweep: run one mission in a process of its own, and always come back with a record.

Both backends run :func:`supervise` in their workers (a local process pool's, or a Ray task's). It
forks the mission's process from a fork server that has preloaded :mod:`.mission` (one per worker,
started on its first mission), then waits for the record:

- the record arrives: done (with the report's files if the mission keeps one);
- ``timeout_s`` of wall time pass: the mission is halted as Ctrl-C halts ``ironing run`` (SIGINT:
  the tree is halted, the iron lifted, the report written); a second SIGINT after
  :data:`HALT_GRACE_S` interrupts a tick that does not return; after :data:`KILL_GRACE_S` more it is
  killed. The record says ``timeout`` (with the run's figures when the halt got through);
- the process ends without a record (a crash, the OOM killer): the record says ``died``, with the
  signal and the last line the mission printed;
- the sweep is stopped (the pool's stop event, the pool's driver gone, or a Ray cancel's
  KeyboardInterrupt): the mission is halted the same way and its record says ``interrupted``.

The next mission gets a new process, so a worker is never left hung or half dead. The mission
process gets SIGTERM if its fork server exits (and that exits with its supervisor).
"""

from __future__ import annotations

import multiprocessing
import os
import shutil
import signal
import tempfile
import time
from multiprocessing.connection import wait as wait_for
from pathlib import Path

from .jobs import MissionJob
from .record import failed, halted

HALT_GRACE_S = 3.0  # s after the first SIGINT before the second (a tick that does not return)
KILL_GRACE_S = 5.0  # s after the second before SIGKILL
POLL_S = 0.5  # s between two looks at the stop event
OUTPUT = "output.txt"  # the mission's stdout and stderr (executive.sweep.mission.OUTPUT)
REPORT = "report"  # the mission's --report directory (executive.sweep.mission.REPORT)

_stop = None  # a multiprocessing.Event set by the driver to stop the sweep (local pool), or None
_driver = None  # the local pool's driver process: if it dies, the worker's mission is halted


def init_worker(stop_event) -> None:
    """Pool initializer: keep the stop event; leave SIGINT to the missions (the driver stops the sweep)."""
    global _stop, _driver
    _stop, _driver = stop_event, os.getppid()
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _stopping() -> bool:
    return _stop is not None and (_stop.is_set() or os.getppid() != _driver)


def _context():
    """Missions fork from a server that has imported the main module (as every multiprocessing child
    must be able to) and :mod:`.mission`; a fork then re-imports nothing."""
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["__main__", "executive.sweep.mission"])
    return ctx


def _mission_entry(job: MissionJob, workdir: str, conn) -> None:
    from .mission import main  # preloaded in the fork server: no import cost here

    main(job, workdir, conn)


def supervise(job: MissionJob) -> dict:
    """Run ``job``'s mission; ``{"record": dict, "files": {relative path: bytes}}`` (the report's files).

    The record's ``wall_time_s`` (and the timeout) count from the mission process's start: a worker's
    first mission does not pay for its fork server's preloading.
    """
    workdir = tempfile.mkdtemp(prefix=f"ironing-{job.name}-")
    try:
        record, started = _watch(job, workdir)
        record["wall_time_s"] = round(time.monotonic() - started, 3)
        keep = job.reports == "all" or (job.reports == "failures" and not record["passed"])
        return {"record": record, "files": _files(Path(workdir)) if keep else {}}
    finally:
        shutil.rmtree(workdir, ignore_errors=True)


def _watch(job: MissionJob, workdir: str) -> tuple[dict, float]:
    """The mission's record, and the monotonic time its process started."""
    ctx = _context()
    receiver, sender = ctx.Pipe(duplex=False)
    process = ctx.Process(target=_mission_entry, args=(job, workdir, sender), name=f"mission {job.name}")
    process.start()  # returns once the fork server (started and preloaded on first use) has forked it
    started = time.monotonic()
    sender.close()
    deadline = started + job.timeout_s if job.timeout_s else None
    return _outcome(job, workdir, process, receiver, deadline), started


def _outcome(job: MissionJob, workdir: str, process, receiver, deadline: float | None) -> dict:
    try:
        while True:
            timeout = POLL_S if deadline is None else max(0.0, min(POLL_S, deadline - time.monotonic()))
            ready = wait_for([receiver, process.sentinel], timeout)
            if receiver in ready:
                record = _receive(receiver)
                return record if record is not None else _died(job, process, workdir)
            if process.sentinel in ready:  # ended, and nothing in the pipe
                return _died(job, process, workdir)
            if _stopping():
                return halted(job, "interrupted", "interrupted: the sweep was stopped", _halt(process, receiver))
            if deadline is not None and time.monotonic() >= deadline:
                run = _halt(process, receiver)
                if run is not None and run.get("ticks") is not None:
                    where = f" at tick {run['ticks']} (t={run['sim_time_s']:.1f} s sim time); halted"
                elif run is not None:
                    where = " before its first tick; halted"
                else:
                    last = _last_line(Path(workdir))
                    where = "; killed: it did not stop on SIGINT" + (f"; last output: {last}" if last else "")
                return halted(job, "timeout", f"timed out after {job.timeout_s:g} s of wall time{where}", run)
    except KeyboardInterrupt:  # a Ray cancel: halt the mission, then let the cancel go on
        _halt(process, receiver)
        raise
    finally:
        if process.is_alive():
            process.kill()
        process.join(1.0)
        receiver.close()


def _receive(receiver) -> dict | None:
    try:
        return receiver.recv()
    except (EOFError, OSError):
        return None


def _halt(process, receiver) -> dict | None:
    """SIGINT (halt), SIGINT again (interrupt the tick), SIGKILL; the record if the run ended in time."""
    for grace in (HALT_GRACE_S, KILL_GRACE_S):
        try:
            os.kill(process.pid, signal.SIGINT)
        except ProcessLookupError:
            break
        if wait_for([receiver], grace):
            return _receive(receiver)
    process.kill()
    return None


def _died(job: MissionJob, process, workdir: str) -> dict:
    process.join(1.0)
    code = process.exitcode
    how = f"killed by {signal.Signals(-code).name}" if code is not None and code < 0 else \
        f"exited with status {code} without a result"
    last = _last_line(Path(workdir))
    return failed(job, "died", f"the mission's process died: {how}" + (f"; last output: {last}" if last else ""),
                  outcome="DIED")


def _last_line(workdir: Path) -> str:
    try:
        lines = (workdir / OUTPUT).read_text(encoding="utf-8", errors="replace").strip().splitlines()
    except OSError:
        return ""
    return lines[-1].strip()[:300] if lines else ""


def _files(workdir: Path) -> dict[str, bytes]:
    """The report directory's files and the mission's output, by path relative to the report."""
    files = {}
    report = workdir / REPORT
    if report.is_dir():
        for p in sorted(report.rglob("*")):
            if p.is_file():
                files[p.relative_to(report).as_posix()] = p.read_bytes()
    out = workdir / OUTPUT
    if out.is_file():
        files[OUTPUT] = out.read_bytes()
    return files
