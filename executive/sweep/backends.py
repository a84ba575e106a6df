"""Where a sweep's missions run: a local process pool, or a Ray cluster. One interface, one task.

Both backends run the same function, :func:`~executive.sweep.supervisor.supervise`, one call per
mission, and hand back a :class:`concurrent.futures.Future` of its result:

- :class:`ProcessBackend`: a :class:`~concurrent.futures.ProcessPoolExecutor` of ``jobs`` spawned
  workers (the pool hands the next mission to whichever worker is free);
- :class:`RayBackend`: one Ray task per mission (``num_cpus=1``, no retry: a lost worker is a record),
  scheduled by Ray over the cluster's CPUs; its future is Ray's own ``ObjectRef.future()``.

``slots`` is how many missions the driver keeps submitted at once (a window, so a sweep of ten
thousand missions does not queue ten thousand tasks); ``stop()`` asks every running mission to halt
(the local pool's stop event; Ray's cancel, a KeyboardInterrupt in the task).

Joining a cluster (``--ray auto`` or ``--ray HOST:PORT``) ships the project to the workers as Ray's
``runtime_env`` working directory (the project root, without ``.venv``, ``.git`` and the sweep's
output), so they run this checkout's code and trees; their Python environment must have the
project's dependencies (an image, or ``bash .ci/setup`` on each node: docs/sweeps.md). A head that
does not answer fails the sweep within :data:`CONNECT_DEADLINE_S` with one line.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import socket
import threading
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

from ..errors import UsageError
from .jobs import PROJECT_ROOT, MissionJob
from .record import one_line
from .supervisor import init_worker, supervise

REACH_TIMEOUT_S = 5.0  # s for the head's port to accept a TCP connection
CONNECT_DEADLINE_S = 20.0  # s for ray.init to join once the port answers (the whole failure within 30 s)
UPLOAD_EXCLUDES = [".venv", ".git", "**/__pycache__", "*.egg-info", ".pytest_cache", ".hypothesis"]


class ProcessBackend:
    kind = "processes"

    def __init__(self, jobs: int):
        self.slots = jobs
        self._ctx = multiprocessing.get_context("spawn")  # workers that share nothing with the driver
        self._stop = self._ctx.Event()
        self._executor = self._pool()

    def _pool(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(self.slots, mp_context=self._ctx, initializer=init_worker, initargs=(self._stop,))

    def submit(self, job: MissionJob) -> Future:
        try:
            return self._executor.submit(supervise, job)
        except BrokenProcessPool:  # a worker was killed from outside: its missions are records, go on
            self._executor.shutdown(wait=False, cancel_futures=True)
            self._executor = self._pool()
            return self._executor.submit(supervise, job)

    def stop(self) -> None:
        self._stop.set()

    def close(self, wait: bool = True) -> None:
        self._executor.shutdown(wait=wait, cancel_futures=True)

    def describe(self) -> dict:
        return {"backend": self.kind, "jobs": self.slots}


class RayUnreachable(UsageError):
    """No Ray cluster answered in time; ``ray.init`` may still be waiting in a thread (exit at once)."""


class RayBackend:
    kind = "ray"

    def __init__(self, address: str, jobs: int | None = None, exclude: list[str] | None = None):
        try:
            import ray
        except ImportError:
            raise UsageError("--ray needs Ray: pip install -e '.[cluster]'") from None
        self._ray = ray
        self.address = address
        connect(ray, address, {"working_dir": str(PROJECT_ROOT), "excludes": UPLOAD_EXCLUDES + list(exclude or [])})
        self.cpus = int(ray.cluster_resources().get("CPU", 0))
        if self.cpus < 1:
            ray.shutdown()
            raise UsageError(f"--ray {address}: the cluster has no CPU to run missions on")
        self.slots = jobs or self.cpus
        self._task = ray.remote(num_cpus=1, max_retries=0)(supervise)
        self._refs: dict[Future, object] = {}

    def submit(self, job: MissionJob) -> Future:
        ref = self._task.remote(job)
        future = ref.future()
        self._refs[future] = ref
        future.add_done_callback(lambda f: self._refs.pop(f, None))
        return future

    def stop(self) -> None:
        for ref in list(self._refs.values()):
            self._ray.cancel(ref)  # a KeyboardInterrupt in supervise: it halts its mission

    def close(self, wait: bool = True) -> None:
        self._ray.shutdown()

    def describe(self) -> dict:
        return {"backend": self.kind, "jobs": self.slots, "ray_address": self.address, "cluster_cpus": self.cpus}


def _host_port(address: str) -> tuple[str, int] | None:
    host, sep, port = address.rpartition(":")
    if not sep or not port.isdigit():
        return None
    return host.strip("[]") or "127.0.0.1", int(port)


def connect(ray, address: str, runtime_env: dict) -> None:
    """``ray.init`` on ``address`` ("auto" or HOST:PORT) within the deadlines; UsageError (one line) if not."""
    target = _host_port(address) if address != "auto" else None
    if address != "auto" and target is None:
        raise UsageError(f"--ray {address}: expected auto or HOST:PORT (the address `ray start --head` prints)")
    if target is not None:
        try:
            socket.create_connection(target, timeout=REACH_TIMEOUT_S).close()
        except OSError as e:
            raise UsageError(f"--ray {address}: cannot reach a Ray head there: {e.strerror or e}") from None
    outcome: dict = {}

    def join() -> None:
        try:
            ray.init(address=address, runtime_env=runtime_env, logging_level=logging.ERROR, log_to_driver=False)
            outcome["ok"] = True
        except BaseException as e:  # noqa: BLE001 - reported as one line below
            outcome["error"] = e

    with _quiet_stderr():  # Ray's C++ client logs its retries there; the sweep says it in one line
        thread = threading.Thread(target=join, name="ray-connect", daemon=True)
        thread.start()
        thread.join(CONNECT_DEADLINE_S)
    if thread.is_alive():
        raise RayUnreachable(f"--ray {address}: no Ray cluster answered within {CONNECT_DEADLINE_S:g} s "
                             "(is it the GCS address `ray start --head` prints?)")
    if "error" in outcome:
        e = outcome["error"]
        raise UsageError(f"--ray {address}: cannot join the cluster: {type(e).__name__}: {one_line(str(e))}")


class _quiet_stderr:
    """Send file descriptor 2 to /dev/null for the duration (C++ libraries write there directly)."""

    def __enter__(self):
        self._saved = os.dup(2)
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 2)
        os.close(null)

    def __exit__(self, *exc):
        os.dup2(self._saved, 2)
        os.close(self._saved)


def exclude_of(out: Path) -> list[str]:
    """The sweep's output directory, as an upload exclude when it lies inside the project."""
    try:
        return [Path(out).resolve().relative_to(PROJECT_ROOT).as_posix()]
    except ValueError:
        return []
