"""A throwaway Ray head on the loopback interface, for the sweep's tests and benchmark.

:class:`LocalHead` runs ``ray start --head --block`` in a session of its own, bound to 127.0.0.1
(``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0`` keeps Ray from swapping the loopback address for the
host's), small (2 CPUs, no dashboard, a 100 MB object store), with its own temporary directory and
authentication token; :attr:`env` is the environment a driver needs to join it. ``worker_niceness``
sets the niceness Ray gives its workers (``RAY_worker_niceness``; Ray's default is 15, which on a
shared machine hands the workers' CPU to any other load). Leaving the
``with`` block stops the head (and, if it lingers, kills its process group).
"""

from __future__ import annotations

import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

START_DEADLINE_S = 60.0


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def loopback_env(directory: Path) -> dict:
    """The environment of a Ray head or driver on 127.0.0.1 only, with a token of its own in ``directory``."""
    token = Path(directory) / "auth_token"
    if not token.exists():
        token.write_text(secrets.token_hex(32))
    return dict(os.environ, RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER="0", RAY_AUTH_TOKEN_PATH=str(token),
                RAY_USAGE_STATS_ENABLED="0", RAY_GRACEFUL_SHUTDOWN_DRAIN_TIMEOUT_S="0",
                RAY_TMPDIR=str(directory))  # a driver's session files too: not in the machine's /tmp/ray


class LocalHead:
    def __init__(self, cpus: int = 2, worker_niceness: int | None = None):
        self.cpus = cpus
        self.worker_niceness = worker_niceness
        self.dir = Path(tempfile.mkdtemp(prefix="ray-sweep-", dir="/tmp"))  # short: Ray's socket paths are limited
        self.env = loopback_env(self.dir)
        self.port = free_port()
        self.address = f"127.0.0.1:{self.port}"
        self._process: subprocess.Popen | None = None

    def __enter__(self) -> "LocalHead":
        ray = str(Path(sys.executable).with_name("ray"))
        log = (self.dir / "head.log").open("w")
        env = dict(self.env)
        if self.worker_niceness is not None:
            env["RAY_worker_niceness"] = str(self.worker_niceness)
        self._process = subprocess.Popen(
            [ray, "start", "--head", "--block", "--node-ip-address=127.0.0.1", f"--port={self.port}",
             f"--num-cpus={self.cpus}", "--include-dashboard=false", "--disable-usage-stats",
             f"--temp-dir={self.dir}/ray", f"--dashboard-agent-listen-port={free_port()}",
             "--object-store-memory=100000000"],
            env=env, start_new_session=True, stdout=log, stderr=subprocess.STDOUT)
        log.close()
        deadline = time.monotonic() + START_DEADLINE_S
        try:
            while True:
                if self._process.poll() is not None:
                    raise RuntimeError(f"the Ray head exited: {self.log()[-2000:]}")
                if time.monotonic() > deadline:
                    raise RuntimeError(f"the Ray head did not open {self.address} within {START_DEADLINE_S:g} s")
                try:
                    socket.create_connection(("127.0.0.1", self.port), timeout=1).close()
                    return self
                except OSError:
                    time.sleep(0.2)
        except BaseException:
            self.__exit__()
            raise

    def log(self) -> str:
        return (self.dir / "head.log").read_text(errors="replace")

    def __exit__(self, *exc) -> None:
        if self._process is not None:
            self._process.terminate()  # ray start --block stops what it started
            try:
                self._process.wait(20)
            except subprocess.TimeoutExpired:
                pass
            try:
                os.killpg(self._process.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        shutil.rmtree(self.dir, ignore_errors=True)
