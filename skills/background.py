"""Work longer than a tick (the analysis, the planning), off the ticking thread when the run keeps real time.

A tick that computes for seconds stops the whole executive for as long: the
safety guard is asked before every tick, so an e-stop or a sick device would
be seen only after it; the live view, the debugger's pause and the run's
signals wait as well. On the fast clock nothing is lost by computing in the
tick (simulated time stands still meanwhile, and the run stays deterministic),
so :class:`Job` runs its function at once there; in a real-time run it runs it
on a thread of its own and the skill stays RUNNING, tick after tick, until it
is done (BehaviorTree.CPP's ``ThreadedAction`` works the same way).

A skill holds one :class:`Background` and, in ``update``, starts its job once
(reading its inputs in the tick), answers RUNNING while it computes and takes
its result when it is done. A job whose skill is halted cannot be stopped (a
Python thread cannot be killed): it is *abandoned*, runs to its end and its
result is dropped; a job started after it waits for it first, so two jobs of
one skill never share the planner's robot model.
"""

from __future__ import annotations

import threading
import time
from typing import Any, Callable


class Job:
    """One call of ``fn()``: at once (``threaded`` False) or on a daemon thread named ``name``."""

    def __init__(self, fn: Callable[[], Any], *, threaded: bool, name: str = "job"):
        self.name = name
        self._value: Any = None
        self._error: BaseException | None = None
        self._done = threading.Event()
        self._started = time.perf_counter()
        self._ended: float | None = None
        if threaded:
            self._thread: threading.Thread | None = threading.Thread(target=self._run, args=(fn,), name=name,
                                                                     daemon=True)
            self._thread.start()
        else:
            self._thread = None
            self._run(fn)

    def _run(self, fn: Callable[[], Any]) -> None:
        try:
            self._value = fn()
        except BaseException as e:  # handed to the ticking thread by result()
            self._error = e
        finally:
            self._ended = time.perf_counter()
            self._done.set()

    def done(self) -> bool:
        return self._done.is_set()

    @property
    def elapsed(self) -> float:
        """Wall seconds since the job started (to its end once done)."""
        return (self._ended if self._ended is not None else time.perf_counter()) - self._started

    def result(self) -> Any:
        """The function's return value; re-raises what it raised. Only once :meth:`done`."""
        if not self.done():
            raise RuntimeError(f"{self.name}: result() before the job is done")
        if self._error is not None:
            raise self._error
        return self._value

    def wait(self, timeout: float | None = None) -> bool:
        """Block until done (tests, and a run's end); True if it is."""
        return self._done.wait(timeout)


class Background:
    """A skill's job of the moment: threaded when the skill's run keeps real time (``skill.realtime``)."""

    def __init__(self, skill: Any, name: str):
        self.skill = skill
        self.name = name
        self._job: Job | None = None
        self._abandoned: Job | None = None

    @property
    def idle(self) -> bool:
        """No job started since the last :meth:`take` or :meth:`abandon`."""
        return self._job is None

    @property
    def running(self) -> bool:
        return self._job is not None and not self._job.done()

    @property
    def elapsed(self) -> float:
        return self._job.elapsed if self._job is not None else 0.0

    def start(self, fn: Callable[[], Any]) -> None:
        """Run ``fn()`` (after the abandoned job, if one is still computing)."""
        before, self._abandoned = self._abandoned, None
        if before is not None and not before.done():
            def fn(fn=fn, before=before):
                before.wait()
                return fn()
        self._job = Job(fn, threaded=bool(getattr(self.skill, "realtime", False)),
                        name=f"{getattr(self.skill, 'path', self.skill)}: {self.name}")

    def take(self) -> Any:
        """The finished job's result (re-raising its error); the skill is idle again."""
        job, self._job = self._job, None
        if job is None:
            raise RuntimeError(f"{self.name}: no job to take")
        return job.result()

    def abandon(self) -> None:
        """Drop the job (the skill was halted); one still computing ends on its own, unheard."""
        if self._job is not None and not self._job.done():
            self._abandoned = self._job
        self._job = None
