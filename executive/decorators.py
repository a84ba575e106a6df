"""Decorators and the condition leaf the tree builder uses besides py_trees' own.

py_trees' ``Timeout`` reads the wall clock; :class:`ClockTimeout` reads the
executive's clock (``setup(clock=...)``), so timeouts hold in simulated
seconds. The condition-driven ones (:class:`Guard`, :class:`SkipIf`,
:class:`Loop`, :class:`ConditionNode`) evaluate structured conditions
(:mod:`executive.conditions`) through a read-only blackboard client.

Every decorator here writes its own ``tick`` so that the breakpoint markers
the debugger inserts pass through (``yield from`` the child).
"""

from __future__ import annotations

from typing import Any, Callable

import py_trees
from py_trees.behaviour import Behaviour
from py_trees.common import Access, Status
from py_trees.decorators import Decorator

from drivers.clock import WallClock

from . import conditions

RUNNING, SUCCESS, FAILURE, INVALID = Status.RUNNING, Status.SUCCESS, Status.FAILURE, Status.INVALID
_EPS = 1e-9  # simulated time accumulates float error: 10 x 0.1 s is 0.999...


class BlackboardCondition:
    """A compiled condition: each comparison bound to an absolute blackboard key, read through one client."""

    def __init__(self, owner: str, cond: conditions.Condition, resolve: Callable[[conditions.Compare], str]):
        self.cond = cond
        self.keys = {id(c): resolve(c) for c in conditions.keys(cond)}  # by identity: values may be lists
        self.client = py_trees.blackboard.Client(name=owner)
        for key in set(self.keys.values()):
            self.client.register_key(key, Access.READ)

    def __call__(self) -> tuple[bool, str]:
        return conditions.evaluate(self.cond, lambda c: self.client.get(self.keys[id(c)]))

    def text(self) -> str:
        return _cond_text(self.cond)


def _cond_text(cond: conditions.Condition) -> str:
    if isinstance(cond, conditions.Compare):
        return cond.text()
    if cond.kind == "not":
        return f"not ({_cond_text(cond.items[0])})"
    return f" {cond.kind} ".join(f"({_cond_text(c)})" for c in cond.items)


class ConditionNode(Behaviour):
    """SUCCESS when the condition holds, FAILURE otherwise (never RUNNING); the reason is the feedback."""

    def __init__(self, name: str, condition: BlackboardCondition):
        super().__init__(name)
        self.condition = condition

    def update(self) -> Status:
        result, self.feedback_message = self.condition()
        return SUCCESS if result else FAILURE


class _Wrapper(Decorator):
    """A decorator whose tick passes markers through and whose status logic is :meth:`decide`."""

    def tick(self):
        if self.status != RUNNING:
            self.initialise()
        early = self.before_child()
        if early is not None:
            self.stop(early)
            yield self
            return
        yield from self.decorated.tick()
        new_status = self.decide(self.decorated.status)
        if new_status != RUNNING:
            self.stop(new_status)
        self.status = new_status
        yield self

    def before_child(self) -> Status | None:
        """A status to end with before ticking the child (the child is then halted), or None to tick it."""
        return None

    def decide(self, child_status: Status) -> Status:
        return child_status

    def update(self) -> Status:  # unused: tick() decides
        return self.status


class ClockTimeout(_Wrapper):
    """FAILURE (halting the child) once the child has run ``seconds`` on the executive's clock.

    The clock comes from ``setup(clock=...)``; the time starts when the
    decorator starts (INVALID/terminated -> RUNNING). The child always gets its
    first tick; on each later tick the deadline is checked before the child is
    ticked, so a child never runs past it. Otherwise the child's status passes through.
    """

    def __init__(self, name: str, child: Behaviour, seconds: float):
        super().__init__(name, child)
        self.seconds = float(seconds)
        self.clock: Any = WallClock()
        self._deadline = 0.0

    def setup(self, **kwargs: Any) -> None:
        clock = kwargs.get("clock") or getattr(kwargs.get("drivers"), "clock", None)
        if clock is not None:
            self.clock = clock

    def initialise(self) -> None:
        self._deadline = self.clock.now() + self.seconds
        self._fresh = True

    def before_child(self) -> Status | None:
        if self._fresh:
            self._fresh = False
            return None
        if self.clock.now() >= self._deadline - _EPS:
            self.feedback_message = f"timed out after {self.seconds:g} s"
            return FAILURE
        return None

    def decide(self, child_status: Status) -> Status:
        self.feedback_message = ""
        return child_status


class Retry(_Wrapper):
    """``retry``: after a FAILURE the child runs again (from the next tick), up to ``attempts`` runs in all.

    RUNNING while attempts are left, FAILURE after the last one fails;
    SUCCESS / RUNNING of the child pass through. (py_trees' own Retry does the
    same; this one words its feedback for the status lines.)
    """

    def __init__(self, name: str, child: Behaviour, attempts: int):
        super().__init__(name, child)
        self.attempts = int(attempts)
        self.failures = 0

    def initialise(self) -> None:
        self.failures = 0

    def decide(self, child_status: Status) -> Status:
        if child_status == FAILURE:
            self.failures += 1
            if self.failures < self.attempts:
                self.feedback_message = f"attempt {self.failures} of {self.attempts} failed, trying again"
                return RUNNING
            self.feedback_message = f"all {self.attempts} attempt(s) failed"
            return FAILURE
        self.feedback_message = f"attempt {self.failures + 1} of {self.attempts}" if self.failures else ""
        return child_status


class Guard(_Wrapper):
    """``while``: the condition is checked on every tick; when it is false the child is halted and this FAILS."""

    def __init__(self, name: str, child: Behaviour, condition: BlackboardCondition):
        super().__init__(name, child)
        self.condition = condition

    def before_child(self) -> Status | None:
        ok, why = self.condition()
        if not ok:
            self.feedback_message = f"while {why}"
            return FAILURE
        self.feedback_message = ""
        return None


class SkipIf(_Wrapper):
    """``skip_if``: checked when the node starts; if true the child is not ticked and this SUCCEEDS at once."""

    def __init__(self, name: str, child: Behaviour, condition: BlackboardCondition):
        super().__init__(name, child)
        self.condition = condition

    def before_child(self) -> Status | None:
        if self.status == RUNNING:
            return None
        skip, why = self.condition()
        self.feedback_message = f"skipped: {why}" if skip else ""
        return SUCCESS if skip else None


class Loop(_Wrapper):
    """``repeat`` / ``until``: run the child again after each SUCCESS.

    - ``repeat: N`` alone: SUCCESS after N successes (-1: never ends by itself);
    - ``until: COND``: after each success, SUCCESS if COND holds; with ``repeat: N``
      as well, FAILURE when COND still does not hold after N successes;
    - a FAILURE of the child ends the loop with FAILURE.

    The child restarts on the next tick, so one iteration takes at least one tick
    (a do-until loop: the condition is first checked after the first iteration).
    """

    def __init__(self, name: str, child: Behaviour, count: int | None, until: BlackboardCondition | None):
        super().__init__(name, child)
        self.count = count
        self.until = until
        self.iterations = 0

    def initialise(self) -> None:
        self.iterations = 0

    def decide(self, child_status: Status) -> Status:
        if child_status == FAILURE:
            self.feedback_message = f"iteration {self.iterations + 1} failed"
            return FAILURE
        if child_status != SUCCESS:
            return child_status
        self.iterations += 1
        if self.until is not None:
            done, why = self.until()
            if done:
                self.feedback_message = f"until {why} after {self.iterations} iteration(s)"
                return SUCCESS
            if self.count is not None and self.count != -1 and self.iterations >= self.count:
                self.feedback_message = f"until not met after {self.iterations} iteration(s): {why}"
                return FAILURE
            self.feedback_message = f"iteration {self.iterations}: {why}"
            return RUNNING
        if self.count != -1 and self.iterations >= (self.count or 1):
            self.feedback_message = f"{self.iterations} iteration(s) done"
            return SUCCESS
        self.feedback_message = f"iteration {self.iterations} done"
        return RUNNING


class Hooks(_Wrapper):
    """``on_success`` / ``on_failure`` / ``on_halted``: act when the node ends that way; the status passes through.

    Each hook sets and unsets blackboard keys and may set this node's feedback
    (``log``). ``on_halted`` runs when the node is stopped (INVALID) while RUNNING.
    """

    def __init__(self, name: str, child: Behaviour, hooks: dict[str, dict], owner: str):
        super().__init__(name, child)
        self.hooks = hooks  # event -> {"set": {abs_key: value}, "unset": [abs_key], "log": str|None}
        self.client = py_trees.blackboard.Client(name=owner)
        for hook in hooks.values():
            for key in list(hook["set"]) + list(hook["unset"]):
                self.client.register_key(key, Access.WRITE)

    def terminate(self, new_status: Status) -> None:
        if new_status == SUCCESS:
            event = "on_success"
        elif new_status == FAILURE:
            event = "on_failure"
        elif new_status == INVALID and self.status == RUNNING:
            event = "on_halted"
        else:
            return
        hook = self.hooks.get(event)
        if hook is None:
            return
        for key, value in hook["set"].items():
            self.client.set(key, value)
        for key in hook["unset"]:
            self.client.unset(key)
        if hook["log"] is not None:
            self.feedback_message = f"{event}: {hook['log']}"


class ForceStatus(_Wrapper):
    """``ForceSuccess`` / ``ForceFailure`` (BehaviorTree.CPP): RUNNING passes; any other ending becomes ``status``."""

    def __init__(self, name: str, child: Behaviour, status: Status):
        super().__init__(name, child)
        self.forced = status

    def decide(self, child_status: Status) -> Status:
        return child_status if child_status == RUNNING else self.forced


class RunOnce(_Wrapper):
    """``RunOnce``: the child runs to its end once; afterwards this ends at once with the status it ended with
    (the child is not ticked again for the rest of the run)."""

    def __init__(self, name: str, child: Behaviour):
        super().__init__(name, child)
        self.result: Status | None = None

    def before_child(self) -> Status | None:
        if self.result is not None:
            self.feedback_message = f"ran once: {self.result.name}"
        return self.result

    def decide(self, child_status: Status) -> Status:
        if child_status != RUNNING:
            self.result = child_status
        return child_status


class Delay(_Wrapper):
    """``Delay``: RUNNING for ``seconds`` on the executive's clock from when it starts, then the child's status."""

    def __init__(self, name: str, child: Behaviour, seconds: float):
        super().__init__(name, child)
        self.seconds = float(seconds)
        self.clock: Any = WallClock()
        self._until = 0.0
        self._waiting = False

    setup = ClockTimeout.setup

    def initialise(self) -> None:
        self._until = self.clock.now() + self.seconds
        self._waiting = True

    def tick(self):
        if self.status != RUNNING:
            self.initialise()
        if self._waiting and self.clock.now() < self._until - _EPS:
            self.feedback_message = f"{self._until - self.clock.now():.2f} s before {self.decorated.name} starts"
            self.status = RUNNING
            yield self
            return
        self._waiting = False
        self.feedback_message = ""
        yield from super().tick()


class KeepRunningUntilFailure(_Wrapper):
    """``KeepRunningUntilFailure``: a SUCCESS of the child is RUNNING (it runs again next tick); FAILURE ends it."""

    def decide(self, child_status: Status) -> Status:
        return FAILURE if child_status == FAILURE else RUNNING


class Switch(py_trees.composites.Composite):
    """``Switch`` (BehaviorTree.CPP's Switch2..Switch6): each tick, the child whose case equals the variable's
    value (the last child when none does) is ticked and this takes its status; a child that was running
    and is no longer chosen is halted. An unset variable picks the default."""

    def __init__(self, name: str, children: list[Behaviour], cases: list, variable: str):
        super().__init__(name, children)
        self.cases = list(cases)
        self.variable = variable
        self.client = py_trees.blackboard.Client(name=f"{name}@switch")
        self.client.register_key(variable, Access.READ)

    def _chosen(self) -> int:
        try:
            value = self.client.get(self.variable)
        except KeyError:
            return len(self.cases)
        return next((i for i, case in enumerate(self.cases) if case == value), len(self.cases))

    def tick(self):
        if self.status != RUNNING:
            self.initialise()
        index = self._chosen()
        chosen = self.children[index]
        for child in self.children:
            if child is not chosen and child.status == RUNNING:
                child.stop(INVALID)
        self.current_child = chosen
        yield from chosen.tick()
        label = repr(self.cases[index]) if index < len(self.cases) else "default"
        self.feedback_message = f"case {label}"
        if chosen.status == RUNNING:
            self.status = RUNNING
        else:
            self.stop(chosen.status)
        yield self
