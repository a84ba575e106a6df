"""Running a tree: the executive owns the clock, the drivers and the tick loop.

:func:`run_tree` is what ``ironing run`` and the mission tests call::

    result = run_tree("trees/demo.yaml", hardware="none", fast=True)
    assert result.exit_code == 0

Clock: under ``fast`` a :class:`~drivers.clock.SimClock` advances ``1/rate``
per tick with no sleeping (faster than real time); otherwise ticks are paced
at ``rate`` Hz in real time (a hardware profile's WallClock, or a simulated
world's SimClock advanced in step with the wall). ``fast`` with a
``clock: wall`` profile is refused: real hardware runs in real time.

A run: load and validate the tree (ConfigError), load the profile, build the
world (for ``clock: sim`` profiles with a driver that needs one, or when a
scenario is given: :func:`needs_world`) and the drivers, clear the blackboard, build the tree, bring the drivers up, call
``setup(drivers=..., clock=...)`` on every node, write the subtrees' constant
ports, then tick until the root is not RUNNING, ``max_ticks`` is reached,
SIGINT/SIGTERM arrives or the safety guard ends the mission. Before every
tick the guard (:mod:`executive.guard`) looks at the e-stop and every
device's health: an e-stop halts the tree, stops the mount and the lamps and
ends the run ``ESTOP``; a device that falls sick while the iron is down
pauses the tree (the iron is lifted) until it is well again. Signals
(:mod:`executive.signals`): during setup one interrupts at once; while
ticking the first halts the tree after the current tick and a second
interrupts the tick itself; once stopping, signals never interrupt. Halting
stops every RUNNING behaviour with ``terminate(INVALID)``, then lets the
robot finish the motion ``terminate`` sent (the iron's lift, at most
``HALT_MOTION_LIMIT`` s of clock time) before the drivers are shut down,
which they always are; every error of a halt, lift or shutdown is reported
with its device.

Exit codes: 0 the root succeeded; 1 it failed, an error escaped a behaviour,
or ``max_ticks`` ran out; 3 an e-stop ended the mission; 130 SIGINT, 143
SIGTERM; the CLI gives 2 for invalid input (a ConfigError, UsageError or
DeviceError raised here). A run that did not succeed names its ``cause`` in
the console, the summary and the tick log's end record.

Observers: objects passed as ``observers`` (a live view, a recorder) are
told ``started(session)`` once the drivers are up and the tree is set up,
``record(TickRecord)`` for every tick and halt, and ``closed(RunResult)`` at
the end (``closed(None)`` when an error ended the run); each method is optional. They run in the tick loop, so they must be
quick (queue the work); one that raises is dropped with a warning and never
changes the run's outcome.

Reports: every callable in :data:`REPORT_CONTRIBUTORS` (and in the
``report_contributors`` argument) is called as ``f(result, dir)`` at the end
and the dict it returns is merged into ``result.summary`` (``dir`` is None
without a report: the summary is the same, without figures). With
``report_dir`` the runner writes ``summary.json`` and the tick log
``ticks.jsonl`` there.
"""

from __future__ import annotations

import json
import math
import shutil
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, IO, Iterable

import py_trees
from py_trees.common import Access, Status

from drivers.base import DriverSet, TrajectoryState
from drivers.errors import DeviceError, ShutdownError
from drivers.lifecycle import State
from drivers.yamlsource import ConfigError
from drivers.clock import SimClock, WallClock
from drivers.profile import build_drivers, load_profile, make_clock
from skills.safety import robot_stopped

from .builder import BuiltTree, build_tree
from .errors import UsageError
from .loader import load_document
from .substitution import load_substitutions
from .mission_report import FORMAT as REPORT_FORMAT, mission_summary
from .console import Reporter, console_stream
from .guard import HEALTH_WAIT, Cause, SafetyGuard, iron_state_lines, operator_prompt
from .signals import Interrupted, RunSignals, exit_code_of
from .ticker import Ticker, TickRecord, node_of_exception
from .ticklog import TickLog, jsonable

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_SCENARIO = ROOT / "trees" / "scenarios" / "default.yaml"
HALT_MOTION_LIMIT = 5.0  # s after a halt the robot may take to finish what terminate sent (the lift)
HALT_MOTION_STEP = 0.02  # s between two looks at the robot while it finishes
EXIT_CODES = {"SUCCESS": 0, "FAILURE": 1, "MAX_TICKS": 1, "ERROR": 1, "QUIT": 1, "ESTOP": 3, "INTERRUPTED": 130}

ReportContributor = Callable[["RunResult", Path], dict]
REPORT_CONTRIBUTORS: list[ReportContributor] = [mission_summary]  # the ironing mission's figures and ground truth


def needs_world(profile) -> bool:
    """True if a driver of the profile is a view of the simulated world (its class says ``NEEDS_WORLD``).

    A sim-clock profile of drivers that need no world (a recorded scan played
    back, simulated CAN nodes on their own mechanics) runs without one, so no
    scenario's ground truth is reported for a cloth that is not there.
    """
    return any(getattr(spec.cls, "NEEDS_WORLD", False) for spec in profile.devices.values())


class TickCrash(Exception):
    """An exception escaped a behaviour during a tick (it is recorded with the node's path)."""


@dataclass
class RunResult:
    status: Status  # the root's last status
    outcome: str  # SUCCESS | FAILURE | MAX_TICKS | ERROR | INTERRUPTED
    exit_code: int
    ticks: int
    sim_time: float  # the executive clock's time at the end (simulated seconds under a SimClock)
    wall_time: float  # seconds of real time the tick loop took
    drivers: DriverSet | None
    world: Any
    blackboard: dict  # a snapshot of the blackboard at the end
    errors: list[dict] = field(default_factory=list)
    log_path: Path | None = None
    report_dir: Path | None = None
    tree: BuiltTree | None = None
    summary: dict = field(default_factory=dict)
    cause: dict | None = None  # why the run ended other than by its tree (an e-stop, a signal, an error)


class Session:
    """A tree ready to tick with its clock, drivers and outputs; shared by ``run`` and ``debug``."""

    def __init__(self, tree_path: str | Path, *, scenario: str | Path | None = None,
                 hardware: str | Path | None = None,
                 rate: float = 10.0, fast: bool = True, log_path: str | Path | None = None,
                 report_dir: str | Path | None = None, out: IO[str] | None = None,
                 drivers: DriverSet | None = None, activity: bool = False,
                 report_contributors: list[ReportContributor] | None = None, substitutions: Any = None,
                 observers: list[Any] | None = None, quiet: bool = False):
        if not (rate > 0 and math.isfinite(rate)):
            raise UsageError(f"--rate must be a finite number > 0 Hz, not {rate}")
        self.out = console_stream(out if out is not None else sys.stdout)  # a closed pipe stops the output only
        self.rate = float(rate)
        self.period = 1.0 / self.rate
        self.fast = fast
        self.tree_path = Path(tree_path)
        self.report_dir = Path(report_dir) if report_dir is not None else None
        if self.report_dir is not None and self.report_dir.exists() and not self.report_dir.is_dir():
            raise UsageError(f"{self.report_dir}: --report names a directory, but this is a file")
        self.log_path = Path(log_path) if log_path is not None else (
            self.report_dir / "ticks.jsonl" if self.report_dir is not None else None)
        self.contributors = list(REPORT_CONTRIBUTORS) + list(report_contributors or [])
        self.observers: list[Any] = list(observers or [])  # RunObserver objects (see the module doc)
        self.document = load_document(self.tree_path)
        self.substitutions = load_substitutions(substitutions)
        py_trees.blackboard.Blackboard.clear()  # nothing of a previous run leaks into this one
        self.built = build_tree(self.document, self.substitutions)  # before any driver or world exists
        self.world = None
        self.profile = None
        self.drivers: DriverSet | None = None
        try:
            self._build(drivers, hardware, scenario, fast)
        except BaseException:  # a bad driver param, a signal during setup: nothing built is left behind
            self._discard()
            raise
        self.scenario = scenario if scenario is not None or drivers is not None or self.world is None \
            else DEFAULT_SCENARIO  # the world's scenario, named even when it is the default
        self.ticker = Ticker(self.built, self.clock, activity=activity or self.log_path is not None)
        self.reporter = Reporter(self.out, quiet=quiet, period=None if fast else self.period)
        self.log: TickLog | None = None
        self.errors: list[dict] = []
        self.up = False
        self.guard: SafetyGuard | None = None
        self.ended: str | None = None  # an outcome the guard decided (ESTOP), else None
        self.cause: Cause | None = None
        self.signals: RunSignals | None = None  # run_tree's, to say signals that did not interrupt
        self._pauses: set[str] = set()  # why the tree is not ticked (operator, signal, guard)
        self.operator: str | None = None  # what the operator did after an e-stop
        self.wall_start = time.perf_counter()
        self._next_deadline = 0.0

    def _build(self, drivers, hardware, scenario, fast) -> None:
        if drivers is not None:
            self.drivers = drivers
            self.clock = drivers.clock or (SimClock() if fast else WallClock())
            if fast and not getattr(self.clock, "simulated", False):
                raise UsageError("fast=True needs a simulated clock, but the drivers given run on a wall clock")
            drivers.clock = self.clock
            self.world = drivers.world
        else:
            self.profile = load_profile(hardware or self.document.hardware or "sim")
            if fast and self.profile.clock != "sim":
                raise UsageError(f"{self.profile.path}: --fast needs a simulated clock, but this profile has "
                                 "clock: wall (real hardware runs in real time; use --rate)")
            self.clock = make_clock(self.profile)
            if self.profile.clock == "sim" and (needs_world(self.profile) or scenario is not None):
                self.world = self._make_world(scenario)
            try:
                self.drivers = build_drivers(self.profile, self.clock, self.world)
            except (ConfigError, DeviceError, UsageError):
                raise
            except Exception as e:  # a driver that rejects its params in its constructor
                raise UsageError(f"{self.profile.path}: cannot build the drivers: {type(e).__name__}: {e}") from None

    def _discard(self) -> None:
        """Shut down drivers built (not brought up) by a constructor that failed, and stop the world."""
        for part in (getattr(self.drivers, "shutdown", None), getattr(self.world, "close", None)):
            if part is not None:
                try:
                    part()
                except Exception as e:
                    self.out.write(f"warning: cleaning up after a failed setup: {type(e).__name__}: {e}\n")

    def _make_world(self, scenario: str | Path | None) -> Any:
        path = Path(scenario) if scenario is not None else DEFAULT_SCENARIO
        try:
            from drivers.sim import make_world
        except ImportError as e:
            raise UsageError(f"the simulated world is not available (drivers.sim.make_world): {e}") from None
        try:
            return make_world(path, self.clock, self.profile.rig)
        except (ConfigError, DeviceError, UsageError):
            raise
        except Exception as e:  # a scenario the world cannot be built from
            raise UsageError(f"{path}: cannot build the simulated world: {type(e).__name__}: {e}") from None

    # ------------------------------------------------------------ lifecycle
    def start(self) -> None:
        """Bring the drivers up, set the tree up, write the subtrees' constant ports, open the log."""
        self.up = True  # from the first device up, halting and shutting down apply
        self.drivers.bring_up()
        self.guard = SafetyGuard(self.drivers, self.clock)
        for skill in self.built.skills():
            skill.drivers, skill.clock, skill.realtime = self.drivers, self.clock, not self.fast
        try:
            py_trees.trees.setup(self.built.root, drivers=self.drivers, clock=self.clock, realtime=not self.fast)
        except Exception as e:  # a skill that cannot work with these drivers: a user error
            path = node_of_exception(self.built, e)
            raise UsageError(f"{path}: setup failed: {type(e).__name__}: {e}") from None
        if self.built.initial_values:
            client = py_trees.blackboard.Client(name="executive")
            for key, value in self.built.initial_values:
                client.register_key(key, Access.WRITE)
                client.set(key, value)
        if self.log_path is not None:
            try:
                self.log = TickLog(self.log_path, self.built, meta={
                    "rate": self.rate, "fast": self.fast, "clock": self.clock_kind,
                    "hardware": str(self.profile.path) if self.profile else None,
                    "scenario": str(self.scenario) if self.scenario else None})
            except OSError as e:
                raise UsageError(f"{self.log_path}: cannot write the tick log: {e.strerror or e}") from None
        self.wall_start = time.perf_counter()
        self._next_deadline = self.wall_start
        self._notify("started", self)

    @property
    def clock_kind(self) -> str:
        return "sim" if getattr(self.clock, "simulated", False) else "wall"

    def emit(self, record: TickRecord) -> None:
        """Print and log one tick's record (and the progress of long-running skills), then tell the observers."""
        self.errors.extend(record.errors)
        self.reporter.record(record)
        if record.event == "tick":
            self.reporter.progress(record, self.built, self.ticker.message)
        if self.log is not None:
            self.log.write(record)
        self._notify("record", record)

    def _notify(self, event: str, arg: Any) -> None:
        """Call ``observer.<event>(arg)`` on every observer; one that raises is dropped with a warning.

        An observer (a live view, a recorder) must never stop a robot mid-motion
        or change the run's outcome, so its errors end its own part only.
        """
        for observer in list(self.observers):
            method = getattr(observer, event, None)
            if method is None:
                continue
            try:
                method(arg)
            except Exception as e:
                self.observers.remove(observer)
                name = getattr(observer, "name", type(observer).__name__)
                self.errors.append({"path": self.built.path_of(self.built.root), "phase": f"observer {name}",
                                    "error": f"{type(e).__name__}: {e}"})
                try:
                    sys.stderr.write(f"warning: {name} stopped: {type(e).__name__}: {e}\n")
                except Exception:
                    pass

    def tick(self) -> TickRecord:
        """One tick, printed and logged; TickCrash if an exception escaped a behaviour (recorded with its path)."""
        try:
            record = self.ticker.tick()
        except Exception as e:
            self.record_crash(e)
            raise TickCrash(str(e)) from e
        self.emit(record)
        return record

    def record_crash(self, e: BaseException) -> None:
        """Log and print an exception that escaped a tick, as an error of the node that raised it."""
        self.ticker.count += 1
        error = {"path": node_of_exception(self.built, e), "phase": "tick", "error": f"{type(e).__name__}: {e}"}
        self.built.errors.clear()
        self.emit(TickRecord(self.ticker.count, self.clock.now(), [], [], [], [error], self.built.root.status))

    def halt_if_running(self) -> TickRecord | None:
        """Halt the tree if any behaviour is RUNNING (or a tick is suspended); a finished tree keeps its statuses."""
        if self.ticker.mid_tick or any(b.status is Status.RUNNING for b in self.built.behaviours):
            return self.halt()
        return None

    def report_error(self, where: str, phase: str, error: BaseException | str) -> None:
        """Record and print a failure of the stopping path (a halt, a lift, a shutdown), naming its device."""
        text = error if isinstance(error, str) else f"{type(error).__name__}: {error}"
        self.errors.append({"path": where, "phase": phase, "error": text})
        self.out.write(f"warning: {phase}: {where}: {text}\n")
        self.out.flush()

    def abort(self, error: BaseException | None = None) -> None:
        """After an error: halt what runs, let the lift finish, shut the drivers down, write the log and report.

        Raises nothing; every step is tried whatever the one before did, and
        each failure is reported with its device (the error itself goes on
        to the caller).
        """
        if self.up:
            try:
                self.halt_if_running()  # lift the iron before the drivers go
            except Exception as e:
                self.report_error(self.built.path_of(self.built.root), "halt", e)
            try:
                self.let_motion_finish()
            except Exception as e:
                self.report_error("robot", "halt", e)
        if error is not None and self.cause is None:
            self.cause = Cause("error", f"{type(error).__name__}: {error}", self.clock.now())
        self._shutdown()
        try:
            result = self._result("ERROR", time.perf_counter() - self.wall_start)
            self._finish_outputs(result)
        except Exception as e:
            self.report_error(str(self.report_dir or self.log_path), "report", e)
            if self.log is not None:
                self.log.close()
        self._notify("closed", None)

    def _shutdown(self) -> None:
        """Shut every device down; each device's error is reported with its name, none stops the others."""
        if self.drivers is None:
            return
        try:
            self.drivers.shutdown()
        except ShutdownError as e:
            for name, error in e.errors:
                self.report_error(f"drivers/{name}", "shutdown", error)
        except Exception as e:
            self.report_error("drivers", "shutdown", e)

    def pace(self) -> None:
        """Let time pass until the next tick: advance a SimClock by 1/rate; in real time, also wait for the wall."""
        if isinstance(self.clock, SimClock):
            self.clock.advance(self.period)
        if not self.fast:
            self._next_deadline += self.period
            delay = self._next_deadline - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            else:
                self.reporter.late(-delay, self.ticker.count, self.clock.now())
                self._next_deadline = time.perf_counter()  # overran: do not try to catch up

    @property
    def paused(self) -> bool:
        return bool(self._pauses)

    def pause(self, reason: str = "operator") -> None:
        """Stop ticking: every RUNNING skill that can (``pause()``) makes the rig safe; the iron is lifted.

        The paused skills carry on where they left off when ticking resumes
        (an interrupted ironing action starts again from its approach). Several
        reasons (the operator's prompt, SIGUSR1, the safety guard) can hold a
        pause at once; ticking resumes when the last is lifted.
        """
        if self._pauses:
            self._pauses.add(reason)
            return
        self._pauses.add(reason)
        for b in self.built.behaviours:
            if b.status is Status.RUNNING and callable(getattr(b, "pause", None)):
                try:
                    b.pause()
                except Exception as e:  # pausing one skill must not stop the others from pausing
                    self.errors.append({"path": self.built.path_of(b), "phase": "pause",
                                        "error": f"{type(e).__name__}: {e}"})
        self.out.write(f"paused at t={self.clock.now():.2f} (running skills made safe)\n")

    def resume(self, reason: str = "operator") -> None:
        if reason in self._pauses:
            self._pauses.discard(reason)
            if not self._pauses:
                self.out.write(f"resumed at t={self.clock.now():.2f}\n")

    # ------------------------------------------------------------ the safety guard
    def safe_to_tick(self, interrupted: Callable[[], bool] = lambda: False) -> bool:
        """Ask the safety guard (:mod:`executive.guard`) before a tick; True to tick.

        False when the guard ended the mission (``self.ended`` says how: an
        e-stop), or when ``interrupted()`` came true while the guard held the
        tree paused. While a device that fell sick with the iron down is not
        well again (at most ``HEALTH_WAIT`` s), time passes here without ticks.
        """
        if self.ended is not None:
            return False
        if self.guard is None:
            return True
        since = None
        while True:
            verdict = self.guard.look()
            if verdict.estop is not None:
                self._stop_for_estop(verdict.estop)
                return False
            new = self.guard.new_problems(verdict)
            if new and verdict.iron_down and since is None:
                self.guard.mark_handled(new)
                since = self.clock.now()
                for name, problem in new.items():
                    self.report_error(f"drivers/{name}", "guard", f"{problem} (the iron was down: it is lifted)")
                self.pause("guard")
            if since is None:
                return True
            if not verdict.sick or self.clock.now() - since >= HEALTH_WAIT:
                state = "well again" if not verdict.sick else f"still sick after {HEALTH_WAIT:.0f} s (the tree decides)"
                self.out.write(f"guard t={self.clock.now():.2f}: {', '.join(verdict.sick) or 'every device'} "
                               f"{state}\n")
                self.resume("guard")
                return True
            if interrupted():
                self.resume("guard")
                return False
            self.pace()

    def _stop_for_estop(self, cause: Cause) -> None:
        """The guard tripped: halt the tree (the robot gets nothing), stop the mount and the lamps, end ESTOP."""
        self.ended, self.cause = "ESTOP", cause
        self.out.write(f"E-STOP t={cause.time:.2f}: {cause.message}: the mission is stopped; the mount and the "
                       "lamps are stopped, the robot gets no command\n")
        self.built.errors.append({"path": self.built.path_of(self.built.root), "phase": "guard",
                                  "error": cause.message})
        self.halt()  # every running skill's terminate; lift_iron sends nothing under an e-stop
        for name, error in self.drivers.stop_motion():
            self.report_error(f"drivers/{name}", "e-stop", error)
        for line in iron_state_lines(self.drivers):
            self.out.write(line + "\n")
        self.out.flush()

    def halt(self) -> TickRecord:
        """Halt the tree (``terminate(INVALID)`` on every running behaviour), then let the robot's motion end.

        ``terminate`` only *sends* the iron's lift; it takes time to happen. The
        drivers must not be shut down under it (a simulated world would keep a hot
        iron on the cloth, a real arm would stop where it is), so the clock goes
        on, without ticking the tree, until :meth:`let_motion_finish` says so.
        """
        self._pauses.clear()
        record = self.ticker.halt()
        self.emit(record)
        self.let_motion_finish()
        return record

    def let_motion_finish(self, limit: float = HALT_MOTION_LIMIT) -> float:
        """Let time pass until the robot's trajectory is no longer RUNNING, at most ``limit`` s; the time waited.

        A robot stopped by an e-stop has nothing to wait for (said), nor one
        that is not active (one in ERROR is reported: nobody can say whether
        the iron is off the cloth). An active robot whose state cannot be read
        is asked again until ``limit``, then reported the same way. A motion
        still running after ``limit`` is cancelled. A SimClock is advanced (no
        wall time passes under ``fast``); a real-time run sleeps.
        """
        robot = self.drivers.robot if self.drivers is not None else None
        if robot is None or robot.state in (State.UNCONFIGURED, State.INACTIVE, State.FINALIZED):
            return 0.0  # never brought up, or already down: it was sent nothing to finish
        if robot.state is State.ERROR:  # reads are refused: waiting cannot tell more
            self.report_error(robot.name, "halt", f"in error ({robot.last_error}): whether the iron is off the "
                                                  "cloth is unknown")
            return 0.0
        start = self.clock.now()
        step = min(self.period, HALT_MOTION_STEP)
        unreadable = None
        while True:
            waited = self.clock.now() - start
            try:
                state, unreadable = robot.poll_trajectory().state, None
            except Exception as e:
                state, unreadable = None, e
                if robot_stopped(robot):
                    self.out.write(f"halt t={self.clock.now():.2f}: {robot.name} is stopped by the e-stop: "
                                   "nothing moves\n")
                    return waited
            if state is not None and state is not TrajectoryState.RUNNING:
                if waited > 0:
                    self.out.write(f"halt t={self.clock.now():.2f}: the robot's motion ended {waited:.2f} s "
                                   "after the halt\n")
                return waited
            if waited >= limit:
                if unreadable is not None:
                    self.report_error(robot.name, "halt", f"its state could not be read for {limit:.1f} s "
                                      f"({type(unreadable).__name__}: {unreadable}): whether the iron is off the "
                                      "cloth is unknown")
                    return waited
                try:
                    robot.cancel()
                except Exception as e:
                    self.report_error(robot.name, "halt", f"cancel failed: {type(e).__name__}: {e}")
                self.out.write(f"warning: halt t={self.clock.now():.2f}: the robot was still moving {limit:.1f} s "
                               "after the halt; its motion was cancelled\n")
                return waited
            if isinstance(self.clock, SimClock):
                self.clock.advance(step)
            if not self.fast:
                time.sleep(step)

    def operator_after_estop(self, lines: Iterable[str] | None) -> None:
        """After an e-stop that left the iron on the cloth: offer the operator's reset then lift (``lines``:
        the commands, e.g. a terminal's), or say what to do once this process has ended."""
        if self.ended != "ESTOP" or not any("ON THE CLOTH" in line for line in iron_state_lines(self.drivers)):
            return
        if lines is None:
            self.out.write("this run cannot wait for the operator (no terminal): the drivers are shut down with the "
                           "iron where it is; release the e-stop, reset the robot and lift the iron by hand or "
                           "with `ironing debug` (docs/mission.md)\n")
            return
        if operator_prompt(self, lines, self.out):
            self.operator = "reset, iron lifted"
        else:
            self.operator = "left the iron on the cloth"

    def close(self, outcome: str, show_summary: bool = True) -> RunResult:
        """Shut the drivers down, finish the log and the report; the run's result."""
        wall = time.perf_counter() - self.wall_start
        if self.up and self.ended != "ESTOP":
            # a tree that ended by itself may have sent a lift in terminate(FAILURE): let it finish first
            try:
                self.let_motion_finish()
            except Exception as e:
                self.report_error("robot", "halt", e)
        self._shutdown()
        result = self._result(outcome, wall)
        self._finish_outputs(result)
        if show_summary:
            self.reporter.summary(result, self.built.path_of(self.built.root))
        self._notify("closed", result)
        return result

    def _result(self, outcome: str, wall: float) -> RunResult:
        if outcome == "INTERRUPTED" and self.cause is None and self.signals is not None and self.signals.requested:
            self.cause = Cause("signal", f"{self.signals.requested}: the tree was halted", self.clock.now())
        exit_code = exit_code_of(self.signals.requested if self.signals else None) if outcome == "INTERRUPTED" \
            else EXIT_CODES[outcome]
        storage = dict(py_trees.blackboard.Blackboard.storage)
        result = RunResult(self.built.root.status, outcome, exit_code, self.ticker.count, self.clock.now(), wall,
                           self.drivers, self.world, storage, list(self.errors), self.log_path, self.report_dir,
                           self.built, cause=self.cause.as_dict() if self.cause else None)
        result.summary = {"format": REPORT_FORMAT, "tree": str(self.tree_path), "outcome": outcome,
                          "exit_code": exit_code, "ticks": result.ticks, "sim_time": round(result.sim_time, 6),
                          "wall_time": round(wall, 3),
                          "clock": self.clock_kind, "rate": self.rate, "fast": self.fast,
                          "hardware": str(self.profile.path) if self.profile else None,
                          "scenario": str(self.scenario) if self.scenario else None,
                          "errors": jsonable(self.errors)}
        if result.cause:
            result.summary["cause"] = result.cause
        if self.reporter.behind > 0:
            result.summary["behind_s"] = round(self.reporter.behind, 3)
            result.summary["late_ticks"] = self.reporter.late_ticks
        if getattr(self, "operator", None):
            result.summary["operator"] = self.operator
        if self.signals is not None and self.signals.ignored:
            result.summary["signals_ignored"] = self.signals.ignored
            self.out.write(f"{self.signals.ignored} more signal(s) came while the rig was being made safe: "
                           "the halt, the lift, the shutdown and the report went on\n")
        shutdown = [e for e in self.errors if e["phase"] == "shutdown"]
        if shutdown:
            result.summary["shutdown_errors"] = jsonable(shutdown)
        return result

    def _finish_outputs(self, result: RunResult) -> None:
        if self.log is not None:
            end = {"outcome": result.outcome, "exit_code": result.exit_code, "ticks": result.ticks,
                   "time": result.sim_time}
            if result.cause:
                end["cause"] = result.cause
            self.log.close(end)
        d = self.report_dir
        if d is not None:
            try:
                d.mkdir(parents=True, exist_ok=True)
            except OSError as e:  # the run happened; say why its report is missing
                self.out.write(f"warning: cannot write the report to {d}: {e.strerror or e}\n")
                d = None
        self._contribute(result, d)
        if d is not None:
            try:
                if self.log_path is not None and self.log_path.resolve() != (d / "ticks.jsonl").resolve():
                    shutil.copyfile(self.log_path, d / "ticks.jsonl")
                (d / "summary.json").write_text(json.dumps(result.summary, indent=2) + "\n", encoding="utf-8")
            except OSError as e:
                self.out.write(f"warning: cannot write the report to {d}: {e.strerror or e}\n")

    def _contribute(self, result: RunResult, d: Path | None) -> None:
        problems = []
        for contributor in self.contributors:
            try:
                extra = contributor(result, d) or {}
                result.summary.update(jsonable(extra))
            except Exception as e:  # one broken contributor must not lose the report
                problems.append(f"{getattr(contributor, '__name__', contributor)}: {type(e).__name__}: {e}")
        if problems:
            result.summary["report_errors"] = problems


def run_tree(tree_path: str | Path, *, scenario: str | Path | None = None, hardware: str | Path | None = None,
             max_ticks: int | None = None, rate: float = 10.0, fast: bool = True,
             report_dir: str | Path | None = None, log_path: str | Path | None = None,
             out: IO[str] | None = None, drivers: DriverSet | None = None,
             report_contributors: list[ReportContributor] | None = None, substitutions: Any = None,
             observers: list[Any] | None = None, operator: Iterable[str] | None = None,
             quiet: bool = False) -> RunResult:
    """Run a tree to its end (see the module doc); ConfigError / UsageError / DeviceError for bad input.

    ``substitutions`` replaces nodes by path (a file, a ``{pattern: type or
    node}`` mapping or ``PATTERN=TYPE`` strings: :mod:`executive.substitution`).
    ``hardware`` is a profile name or file; None (the default) takes the
    tree file's ``hardware:``, else ``sim``. ``drivers`` replaces the profile (tests inject
    a DriverSet; its ``clock`` is used, or a new SimClock under ``fast``).
    ``operator``: the operator's commands after an e-stop that left the iron
    on the cloth (``reset``, ``quit``; a terminal's lines), read before the
    drivers shut down; None: say what to do and end.
    """
    if max_ticks is not None and max_ticks < 1:
        raise UsageError(f"--max-ticks must be >= 1, not {max_ticks}")
    signals = RunSignals()
    with signals.installed():
        try:
            session = Session(tree_path, scenario=scenario, hardware=hardware, rate=rate, fast=fast,
                              log_path=log_path, report_dir=report_dir, out=out, drivers=drivers,
                              report_contributors=report_contributors, substitutions=substitutions,
                              observers=observers, quiet=quiet)
        except Interrupted as e:
            return _interrupted_in_setup(tree_path, e.signal, report_dir, out)
        session.signals = signals
        try:
            try:
                session.start()
                signals.phase = "running"
                outcome = _loop(session, signals, max_ticks)
            except Interrupted:
                outcome = "INTERRUPTED"
            except KeyboardInterrupt:  # raised by a skill or a library, not by our handler
                signals.requested = signals.requested or "SIGINT"
                outcome = "INTERRUPTED"
            except TickCrash:
                outcome = "ERROR"  # recorded and printed with the node's path
            signals.phase = "stopping"
            if session.up:
                session.halt_if_running()
            if session.ended == "ESTOP":
                signals.phase = "interactive"
                try:
                    session.operator_after_estop(operator)
                finally:
                    signals.phase = "stopping"
        except BaseException as e:
            signals.phase = "stopping"
            session.abort(e)  # never leave drivers up; the error itself goes on to the caller
            raise
        return session.close(outcome)


def _interrupted_in_setup(tree_path, signal_name: str, report_dir, out) -> RunResult:
    """A signal while the session was being built: nothing was brought up; say so and write the summary."""
    out = out if out is not None else sys.stdout
    exit_code = exit_code_of(signal_name)
    cause = {"kind": "signal", "message": f"{signal_name} during setup: nothing was started", "time": 0.0}
    summary = {"format": REPORT_FORMAT, "tree": str(tree_path), "outcome": "INTERRUPTED", "exit_code": exit_code,
               "ticks": 0,
               "sim_time": 0.0, "wall_time": 0.0, "errors": [], "cause": cause}
    if report_dir is not None:
        try:
            Path(report_dir).mkdir(parents=True, exist_ok=True)
            (Path(report_dir) / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
        except OSError as e:
            out.write(f"warning: cannot write the report to {report_dir}: {e.strerror or e}\n")
    out.write(f"{tree_path}: INTERRUPTED during setup by {signal_name} (exit {exit_code})\n")
    result = RunResult(Status.INVALID, "INTERRUPTED", exit_code, 0, 0.0, 0.0, None, None, {}, [], None,
                       Path(report_dir) if report_dir is not None else None, None, summary, cause)
    return result


def _loop(session: Session, signals: RunSignals, max_ticks: int | None) -> str:
    while True:
        if signals.requested:
            return "INTERRUPTED"
        if not session.safe_to_tick(lambda: bool(signals.requested)):
            if session.ended:
                return session.ended
            continue  # interrupted while the guard held the tree paused: the top of the loop says so
        if signals.paused:
            session.pause("signal")
            session.pace()  # time goes on (the lift runs) while the tree is not ticked
            if session.fast:
                time.sleep(0.02)  # do not spin while waiting for the resume signal
            continue
        session.resume("signal")
        if max_ticks is not None and session.ticker.count >= max_ticks:
            return "MAX_TICKS"
        signals.in_tick = True
        try:
            record = session.tick()
        finally:
            signals.in_tick = False
        if record.status is not Status.RUNNING:
            return record.status.name if record.status in (Status.SUCCESS, Status.FAILURE) else "ERROR"
        session.pace()
