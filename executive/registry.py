"""Behaviour types by name, after drivers/registry.py.

A tree names a behaviour by its type (``type: Wait``). The built-in types are
listed below as ``"module:Class"`` strings and imported only when a tree uses
them (or ``ironing nodes`` lists them); other packages add types through the
entry-point group ``ironing.behaviours`` (``Name = "package.module:Class"``).
A tree may also name a class directly as ``type: "package.module:Class"``.

Every type is a :class:`skills.base.Skill` subclass: its ``PORTS`` are the
parameters the loader checks, its docstring's first line is its doc.
A new skill is a new file and one line in ``BUILTIN``.
"""

from __future__ import annotations

import importlib
import re
from dataclasses import dataclass
from importlib.metadata import entry_points

from skills.base import Skill

ENTRY_POINT_GROUP = "ironing.behaviours"

BUILTIN: dict[str, str] = {
    # generic utilities (skills/common.py)
    "Wait": "skills.common:Wait",
    "SetValue": "skills.common:SetValue",
    "Increment": "skills.common:Increment",
    "Log": "skills.common:Log",
    "Fail": "skills.common:Fail",
    "Succeed": "skills.common:Succeed",
    "Running": "skills.common:Running",
    "FailTimes": "skills.common:FailTimes",
    # the ironing mission (issue 7)
    "MountSweep": "skills.scan:MountSweep",
    "CaptureDepth": "skills.scan:CaptureDepth",
    "CaptureLights": "skills.scan:CaptureLights",
    "RecordScan": "skills.record:RecordScan",
    "AnalyzeSurface": "skills.analyze:AnalyzeSurface",
    "IsClear": "skills.analyze:IsClear",
    "PlanActions": "skills.act:PlanActions",
    "ExecutePull": "skills.act:ExecutePull",
    "ExecuteIron": "skills.act:ExecuteIron",
    "ResetMount": "skills.recover:ResetMount",
    "LiftIron": "skills.safety:LiftIron",
    "SafeStop": "skills.safety:SafeStop",
    "BeginIteration": "skills.mission:BeginIteration",
    "EndIteration": "skills.mission:EndIteration",
    "MissionOutcome": "skills.mission:MissionOutcome",
}

_TARGET_RE = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$")


class UnknownBehaviour(LookupError):
    """No behaviour type of that name, or it cannot be imported, or it is not a Skill."""


@dataclass(frozen=True)
class Entry:
    name: str
    target: str  # "module:Class"


def _plugin_targets() -> dict[str, str]:
    return {ep.name: ep.value for ep in entry_points(group=ENTRY_POINT_GROUP)}


def entries() -> list[Entry]:
    """Every registered type (built-in first, then plugins), sorted by name."""
    targets = dict(_plugin_targets())
    targets.update(_registered)
    targets.update(BUILTIN)  # a plugin cannot shadow a built-in name
    return [Entry(name, targets[name]) for name in sorted(targets)]


def names() -> list[str]:
    return [e.name for e in entries()]


def is_target(name: str) -> bool:
    """True if ``name`` is a ``"module:Class"`` string rather than a registered name."""
    return bool(_TARGET_RE.match(name))


def _import(target: str, label: str) -> type:
    module_name, _, attr = target.partition(":")
    try:
        module = importlib.import_module(module_name)
    except Exception as e:  # an ImportError or an error inside the module: report, do not crash
        raise UnknownBehaviour(f"behaviour type {label!r} ({target}) cannot be loaded: {type(e).__name__}: {e}") \
            from None
    cls = getattr(module, attr, None)
    if cls is None:
        raise UnknownBehaviour(f"behaviour type {label!r}: {module_name} has no {attr}")
    if not (isinstance(cls, type) and issubclass(cls, Skill)):
        raise UnknownBehaviour(f"behaviour type {label!r} ({target}) is not a skills.base.Skill subclass")
    return cls


_cache: dict[str, type] = {}
_registered: dict[str, str] = {}  # register()ed at run time: name -> target


def register(name: str, cls: type | str) -> None:
    """Add a type at run time (tests, notebooks): a Skill subclass or a ``"module:Class"`` string."""
    if isinstance(cls, str):
        _registered[name] = cls
        _cache.pop(name, None)
        return
    if not (isinstance(cls, type) and issubclass(cls, Skill)):
        raise TypeError(f"{cls!r} is not a skills.base.Skill subclass")
    _registered[name] = f"{cls.__module__}:{cls.__qualname__}"
    _cache[name] = cls


def unregister(name: str) -> None:
    _registered.pop(name, None)
    _cache.pop(name, None)


def behaviour_class(name: str) -> type:
    """The Skill class registered under ``name`` (or named by a "module:Class" string); UnknownBehaviour if none."""
    cls = _cache.get(name)
    if cls is not None:
        return cls
    target = BUILTIN.get(name) or _registered.get(name) or _plugin_targets().get(name)
    if target is None and is_target(name):
        target = name
    if target is None:
        raise UnknownBehaviour(f"unknown node type {name!r}")
    cls = _import(target, name)
    _cache[name] = cls
    return cls
