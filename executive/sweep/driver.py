"""The sweep's loop: keep the backend's slots full, collect each result, write what finished.

Each finished mission's record goes to ``records.jsonl`` and the progress display at once; its
report's files (when kept) to ``DIR/reports/NAME/``. A future that fails (the worker running it was
lost) is a ``lost`` record. Ctrl-C stops the sweep: no new mission starts, the running ones are
halted (their iron lifted) and dropped, and ``sweep.json`` / ``sweep.csv`` are written with the
missions that had finished (``complete: false``, exit 130); a second Ctrl-C stops waiting for the
halts. SIGTERM does the same (exit 143).
"""

from __future__ import annotations

import os
import shutil
import time
from concurrent.futures import FIRST_COMPLETED, CancelledError, Future, wait
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

from ..errors import UsageError
from ..signals import exit_code_of
from .jobs import MissionJob
from .progress import Progress
from .record import failed, one_line
from .results import RECORDS_JSONL, SWEEP_CSV, SWEEP_JSON, append_record, sweep_document, write_sweep

REFRESH_S = 0.5  # s between two redraws of the progress line
STOP_GRACE_S = 15.0  # s to wait for the running missions to halt after Ctrl-C
OWNED = (SWEEP_JSON, SWEEP_CSV, RECORDS_JSONL, "reports", "scenarios")  # what a new sweep replaces in DIR


@dataclass
class SweepOutcome:
    document: dict
    written: list[str]
    stopped_by: str | None = None  # the signal that stopped the sweep (SIGINT, SIGTERM), if one did

    @property
    def exit_code(self) -> int:
        """0 every mission passed, 1 one did not; 130 / 143 stopped by SIGINT / SIGTERM."""
        if not self.document["complete"]:
            return exit_code_of(self.stopped_by)
        return 0 if all(r["passed"] for r in self.document["records"]) else 1


def check_out(out: Path) -> None:
    """Refuse an ``--out`` that cannot be a sweep's directory (before any work)."""
    if out.exists() and not out.is_dir():
        raise UsageError(f"{out}: --out names a directory, but this is a file")


def prepare_out(out: Path) -> None:
    """Make ``out`` ready for a sweep: created, a previous sweep's files there removed."""
    check_out(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
        for name in OWNED:
            p = out / name
            if p.is_dir():
                shutil.rmtree(p)
            elif p.exists():
                p.unlink()
    except OSError as e:
        raise UsageError(f"{out}: cannot prepare the output directory: {e.strerror or e}") from None


def run_sweep(jobs: list[MissionJob], backend, out: Path, settings: dict, progress: Progress) -> SweepOutcome:
    """Run every job on ``backend`` (already connected); write the results to ``out``."""
    records: list[dict] = []
    pending = iter(jobs)
    in_flight: dict[Future, MissionJob] = {}
    complete = True
    stopped_by = None
    started_at = datetime.now(timezone.utc).isoformat(timespec="seconds")
    load_before = _load()
    t0 = time.monotonic()

    def take(done: set) -> None:
        for future in done:
            job = in_flight.pop(future)
            record = _collect(future, job, out)
            if record is None or (not complete and record["failure"] == "interrupted"):
                continue  # halted by the stop: not a finished mission
            records.append(record)
            append_record(out, record)
            progress.finished(record, len(in_flight))

    wait_on_close = True
    try:
        try:
            while True:
                while len(in_flight) < backend.slots and (job := next(pending, None)) is not None:
                    in_flight[backend.submit(job)] = job
                if not in_flight:
                    break
                done, _ = wait(in_flight, timeout=REFRESH_S, return_when=FIRST_COMPLETED)
                take(done)
                progress.update(len(in_flight))
        except KeyboardInterrupt as e:  # Ctrl-C, or SIGTERM (the command turns it into one)
            complete = False
            stopped_by = getattr(e, "signal", None) or "SIGINT"
            progress.say(f"stopping: halting {len(in_flight)} running mission(s) (Ctrl-C again: do not wait)")
            backend.stop()
            try:
                done, _ = wait(in_flight, timeout=STOP_GRACE_S)
                take(done)
            except KeyboardInterrupt:
                wait_on_close = False
    finally:
        try:
            backend.close(wait=wait_on_close)
        except KeyboardInterrupt:
            pass
        progress.close()
    run = {**backend.describe(), "started": started_at, "elapsed_s": round(time.monotonic() - t0, 3),
           "load_average": {"before": load_before, "after": _load()}, "cpu_count": os.cpu_count()}
    document = sweep_document(settings, records, len(jobs), complete, run)
    try:
        written = [str(out / SWEEP_JSON), str(out / SWEEP_CSV)]
        write_sweep(out, document)
    except OSError as e:
        raise UsageError(f"{out}: cannot write the sweep's results: {e.strerror or e}") from None
    return SweepOutcome(document, written, stopped_by)


def _collect(future: Future, job: MissionJob, out: Path) -> dict | None:
    """The record of a finished future (its report written to ``out/reports/NAME``); None if cancelled."""
    try:
        result = future.result()
    except CancelledError:
        return None
    except Exception as e:  # noqa: BLE001 - the worker, not the mission: a Ray node lost, a pool process killed
        if type(e).__name__ == "TaskCancelledError":
            return None
        return failed(job, "lost", f"the worker running it was lost: {type(e).__name__}: {one_line(str(e))}",
                      outcome="LOST")
    record = result["record"]
    if result["files"]:
        report = out / "reports" / job.name
        try:
            for name, data in result["files"].items():
                path = report / name
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_bytes(data)
            record["report"] = str(report)
        except OSError as e:
            record["report"] = None
            record["reason"] = (record["reason"] or "") + f" (its report could not be written: {e.strerror or e})"
    return record


def _load() -> list[float] | None:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return None
