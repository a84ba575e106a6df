"""The base class of every skill: a py_trees behaviour with declared ports.

A skill subclasses :class:`Skill`, lists its ports in ``PORTS`` and writes
``initialise`` / ``update`` / ``terminate`` as any py_trees behaviour::

    class MoveMount(Skill):
        \"\"\"Move the camera mount to (pan, tilt) and wait until it is there.\"\"\"

        PORTS = (
            Port("pan", "param", float, 0.0, "pan angle, rad"),
            Port("tilt", "in", float, 0.0, "tilt angle, rad (blackboard)"),
            Port("reached", "out", bool, doc="True once the mount has settled"),
        )

        def setup(self, **kwargs):
            super().setup(**kwargs)          # sets self.drivers and self.clock
            self.mount = self.require("mount")

        def update(self):
            ...
            self.write("reached", True)
            return py_trees.common.Status.SUCCESS

The first line of the docstring is the one-line doc ``ironing nodes`` shows.

What the base class does for every skill:

- ``__init__(name, **values)`` takes one value per port (the tree loader passes
  validated values: plain values for ``param`` ports, :class:`~skills.ports.Binding`
  objects for ``in``/``out`` ports; by hand, a string key such as ``"frames"``
  or ``"/scan/frames"`` also works). A missing required ``param`` or an unknown
  port is a ``TypeError``.
- ``self.param(name)`` returns a param value, ``self.read(port)`` an input
  (the port's default while its key is unset; :class:`PortError` if there is
  none), ``self.write(port, value)`` sets an output. Reads and writes go
  through a py_trees blackboard client named after the node's path, so the
  blackboard activity stream shows who did what.
- ``setup(**kwargs)`` keeps ``drivers`` (a :class:`drivers.base.DriverSet`),
  ``clock`` (the executive's clock) and ``realtime`` (True when the run is
  paced in real time: work longer than a tick then goes off the ticking
  thread, :mod:`skills.background`); unknown keywords are ignored.
- An exception raised by ``initialise`` or ``update`` (a ``DeviceTimeout``,
  a ``PortError``, a bug) makes the skill FAILURE with the error as its
  feedback message, and is recorded with the node's path for the tick log;
  an exception in ``terminate`` is recorded and does not stop the halting of
  the rest of the tree. ``KeyboardInterrupt`` is never caught.
"""

from __future__ import annotations

from typing import Any, ClassVar

import py_trees
from py_trees.common import Access, Status

from .ports import REQUIRED, Binding, Port


class PortError(Exception):
    """A port was read before its key was set, or used against its direction."""


class SetupError(Exception):
    """A skill cannot run with the drivers it was given (e.g. no camera in the profile)."""


_STATUSES = frozenset(Status)


class Skill(py_trees.behaviour.Behaviour):
    """Base class of skills: a behaviour with declared ports."""

    PORTS: ClassVar[tuple[Port, ...]] = ()

    def __init__(self, name: str, **values: Any) -> None:
        super().__init__(name)
        self.path: str = name  # the node's unique path; the tree builder sets it
        self.drivers: Any = None
        self.clock: Any = None
        self.realtime = False  # the run keeps real time: long work goes off the ticking thread (skills.background)
        self.errors: list | None = None  # where errors are recorded; the tree builder shares one list
        ports = {p.name: p for p in self.PORTS}
        unknown = sorted(set(values) - set(ports))
        if unknown:
            raise TypeError(f"{type(self).__name__} has no port(s) {', '.join(unknown)}; "
                            f"ports: {', '.join(ports) or 'none'}")
        self._ports = ports
        self._params: dict[str, Any] = {}
        self._bindings: dict[str, Binding] = {}
        self.blackboard = self.attach_blackboard_client(name=name)
        for port in self.PORTS:
            given = values.get(port.name, None)
            if port.direction == "param":
                if port.name in values:
                    if isinstance(given, Binding):
                        raise TypeError(f"{type(self).__name__}: param {port.name!r} is a static value, not a key")
                    self._params[port.name] = given
                elif port.required:
                    raise TypeError(f"{type(self).__name__}: missing required param {port.name!r}")
                else:
                    self._params[port.name] = port.default
                continue
            if given is None:
                binding = Binding.to_key(port.name)
            elif isinstance(given, Binding):
                binding = given
            elif isinstance(given, str):
                binding = Binding.to_key(given)
            else:
                raise TypeError(f"{type(self).__name__}: port {port.name!r} takes a blackboard key or a Binding")
            if port.direction == "out" and binding.is_constant:
                raise TypeError(f"{type(self).__name__}: output {port.name!r} needs a blackboard key")
            self._bindings[port.name] = binding
            if binding.key is not None:
                self.blackboard.register_key(binding.key, Access.READ if port.direction == "in" else Access.WRITE)

    # ------------------------------------------------------------ ports
    @classmethod
    def doc(cls) -> str:
        """The one-line doc: the first line of the class docstring."""
        text = (cls.__doc__ or "").strip()
        return text.splitlines()[0].strip() if text else ""

    def param(self, name: str) -> Any:
        try:
            return self._params[name]
        except KeyError:
            raise PortError(f"{self.path}: no param {name!r}") from None

    def key_of(self, port: str) -> str | None:
        """The absolute blackboard key an ``in``/``out`` port is bound to (None for a constant)."""
        return self._binding(port).key

    def read(self, port: str) -> Any:
        """The value of input ``port``: its constant, its key's value, or its default while the key is unset."""
        binding = self._binding(port)
        if binding.key is None:
            return binding.constant
        try:
            return self.blackboard.get(binding.key)
        except KeyError:
            default = self._ports[port].default
            if default is REQUIRED:
                raise PortError(f"{self.path}: input {port!r} reads {binding.key}, which is not set") from None
            return default

    def has(self, port: str) -> bool:
        """True if input ``port`` has a value (a constant, or its key is set)."""
        binding = self._binding(port)
        return binding.key is None or py_trees.blackboard.Blackboard.exists(binding.key)

    def write(self, port: str, value: Any) -> None:
        binding = self._binding(port)
        if self._ports[port].direction != "out":
            raise PortError(f"{self.path}: {port!r} is an input; only outputs are written")
        self.blackboard.set(binding.key, value)

    def _binding(self, port: str) -> Binding:
        try:
            return self._bindings[port]
        except KeyError:
            kind = "a param" if port in self._params else "not a port"
            raise PortError(f"{self.path}: {port!r} is {kind} of {type(self).__name__}") from None

    # ------------------------------------------------------------ drivers
    def setup(self, **kwargs: Any) -> None:
        """Keep ``drivers``, ``clock`` and ``realtime`` from the executive; subclasses call ``super().setup(**kwargs)`` first."""
        self.drivers = kwargs.get("drivers", self.drivers)
        self.realtime = bool(kwargs.get("realtime", self.realtime))
        clock = kwargs.get("clock") or getattr(self.drivers, "clock", None)
        if clock is not None:
            self.clock = clock

    def require(self, role: str) -> Any:
        """The driver for ``role`` (``mount``, ``lights``, ``camera``, ``robot``); SetupError if there is none."""
        driver = getattr(self.drivers, role, None) if self.drivers is not None else None
        if driver is None:
            raise SetupError(f"{self.path} ({type(self).__name__}) needs a {role} driver; "
                             f"the hardware profile has none")
        return driver

    # ------------------------------------------------------------ pausing
    def pause(self) -> None:
        """The executive pauses (debugger prompt on a real-time clock, SIGUSR1) while this skill is RUNNING.

        Make the rig safe (lift the iron); the next ``update`` after the pause
        must carry on from there. The default does nothing.
        """

    # ------------------------------------------------------------ errors
    def record_error(self, error: BaseException, phase: str) -> None:
        """Make ``error`` this node's feedback and record it (with the path) for the tick log."""
        self.feedback_message = f"{type(error).__name__}: {error}"
        if self.errors is not None:
            self.errors.append({"path": self.path, "phase": phase, "error": f"{type(error).__name__}: {error}"})

    def tick(self):
        """Behaviour.tick, except that an exception in initialise/update makes the skill FAILURE (see module doc).

        Interrupted (KeyboardInterrupt, SystemExit) after ``initialise`` ran or
        while RUNNING, the skill is stopped (``terminate(INVALID)``) before the
        interrupt goes on, so whatever it started is undone even though the
        tick never finished.
        """
        started = False
        try:
            if self.status != Status.RUNNING:
                self.initialise()
                started = True
            new_status = self.update()
            if new_status not in _STATUSES:
                raise TypeError(f"update() returned {new_status!r}, not a py_trees Status")
        except Exception as e:  # a skill's failure must not take the tree down
            self.record_error(e, "update")
            new_status = Status.FAILURE
        except BaseException:
            if started or self.status == Status.RUNNING:
                self.stop(Status.INVALID)
            raise
        if new_status != Status.RUNNING:
            self.stop(new_status)
        self.status = new_status
        yield self

    def stop(self, new_status: Status) -> None:
        """Behaviour.stop, except that an exception in terminate is recorded and the status still changes."""
        try:
            self.terminate(new_status)
        except Exception as e:
            self.record_error(e, "terminate")
        self.status = new_status
        self.iterator = self.tick()
