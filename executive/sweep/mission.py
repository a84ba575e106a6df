"""What a mission's process does: the mission's ``ironing run``, then its record.

The process is forked from the supervisor's fork server (:mod:`.supervisor`), which has preloaded
this module and with it what a mission imports (:func:`preload`): a fork costs milliseconds, and
every mission starts from the same state, whatever worker runs it and whatever ran there before
(so records do not depend on the backend or the number of jobs).

Each mission computes on one thread (:func:`one_thread`): J jobs on J cores do not oversubscribe
the machine (alone, a mission's BLAS, OpenCV and Open3D pools keep about 1.1 cores busy, and two
such missions slowed each other down), and a mission's figures do not depend on how many cores its
worker has.

The run is ``ironing run TREE --scenario S --fast [--hardware P] [--report R]`` parsed by the
``ironing`` parser itself and handed to :func:`~executive.runner.run_tree` through ``ironing
run``'s own option mapping; an error it raises becomes the exit code and message ``ironing`` would
give (:func:`executive.cli.exit_status`). The process's stdout and stderr go to
``output.txt`` in its work directory (part of the report when one is kept).
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
from pathlib import Path

from executive.cli import build_parser, exit_status
from executive.commands.run import run_options
from executive.runner import run_tree

from .jobs import MissionJob, opened
from .record import failure_cause, of_error, of_run
from .supervisor import OUTPUT, REPORT

TICK_LOG = "ticks.jsonl"  # the runner's name for it in a report directory

_PR_SET_PDEATHSIG = 1


def preload() -> None:
    """Import what a simulated mission needs (behaviours, simulated profiles' drivers) once, before forks."""
    import importlib

    from drivers.profile import load_profile
    from executive.registry import BUILTIN

    for target in BUILTIN.values():
        importlib.import_module(target.split(":")[0])
    for profile in ("sim", "sim_direct"):
        try:
            load_profile(profile)  # imports its drivers' modules
        except Exception:  # noqa: BLE001 - a profile another checkout lacks: nothing to preload
            pass


def one_thread() -> None:
    """This process's compute libraries use one thread each from now on."""
    import cv2
    from threadpoolctl import threadpool_limits

    from drivers.sim.render import set_cast_threads

    threadpool_limits(1)  # OpenBLAS (numpy's, scipy's, OpenCV's), OpenMP
    cv2.setNumThreads(1)
    set_cast_threads(1)  # Open3D's ray casting runs on TBB, which threadpoolctl does not reach


def main(job: MissionJob, workdir: str, conn) -> None:
    """The mission process: run, send the record through ``conn`` (nothing if the process dies first)."""
    _die_with_parent()
    one_thread()
    fd = os.open(os.path.join(workdir, OUTPUT), os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
    os.dup2(fd, 1)
    os.dup2(fd, 2)  # C libraries' messages too: nothing of a mission reaches the sweep's terminal
    os.close(fd)
    try:
        record = run(job, Path(workdir))
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
    try:
        conn.send(record)
    except (BrokenPipeError, EOFError, OSError):  # the supervisor is gone (the sweep was stopped)
        pass


def run(job: MissionJob, workdir: Path) -> dict:
    """The mission's record (see :mod:`.record`)."""
    scenario = _scenario_file(job, workdir)
    tree = str(opened(job.tree_at))
    hardware = str(opened(job.hardware_at)) if job.hardware_at and job.hardware != job.hardware_at else job.hardware
    report = str(workdir / REPORT) if job.reports != "none" else None
    log = str(workdir / REPORT / TICK_LOG) if report else str(workdir / TICK_LOG)  # the failure's cause is read there
    shown = {scenario: job.scenario, tree: job.tree, hardware: job.hardware}
    args = build_parser().parse_args(job.argv(tree, scenario, hardware, report, None if report else log))
    try:
        result = run_tree(**run_options(args))
    except BaseException as e:  # noqa: BLE001 - what ironing run would turn into its exit code
        code, message = exit_status(e)
        return of_error(job, code, _as_shown(message, shown))
    sys.stdout.flush()
    said = "\n".join([result.outcome] + [str(e.get("error", "")) for e in result.errors] + [_read(workdir / OUTPUT)])
    record = of_run(job, result, said, failure_cause(log))
    if record["reason"]:
        record["reason"] = _as_shown(record["reason"], shown)
    return record


def _scenario_file(job: MissionJob, workdir: Path) -> str:
    """The scenario file itself when this worker sees it unchanged, else a private copy of its text."""
    path = opened(job.scenario_at)
    if job.scenario_text is None:
        return str(path)  # could not be read by the driver: the run says why here
    try:
        if path.read_text(encoding="utf-8") == job.scenario_text:
            return str(path)
    except (OSError, UnicodeDecodeError):
        pass
    copy = workdir / Path(job.scenario).name
    copy.write_text(job.scenario_text, encoding="utf-8")
    return str(copy)


def _as_shown(text: str, shown: dict) -> str:
    """Messages name files as the user named them, not as this worker opened them."""
    for opened_as, named in sorted(shown.items(), key=lambda kv: -len(kv[0] or "")):
        if opened_as and named and opened_as != named:
            text = text.replace(opened_as, named)
    return text


def _read(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return ""


def _die_with_parent() -> None:
    """SIGTERM when the fork server exits (it does when its supervisor dies): the run halts and ends."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
    except (OSError, AttributeError):  # not Linux: the supervisor's cleanup is all there is
        pass


preload()
