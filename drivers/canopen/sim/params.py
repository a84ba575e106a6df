"""The ``simulation:`` parameters of the CANopen drivers' profiles: what the simulated devices are like.

For the mount (``drivers.canopen.mount``): ``eds`` (the simulated drive's
dictionary; default: the master's EDS), ``time_base`` (s: its internal
velocity unit), ``absolute_encoder``, ``transition_time`` / ``power_time``
(s: how long a CiA 402 transition takes), ``switches`` (rad: limit switches,
home cam, index period and phase: :class:`~.homing.AxisSwitches`). For the
lights: ``eds``.
"""

from __future__ import annotations

_RANGE = {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2}
_ANGLE_OR_NONE = {"type": ["number", "null"]}
DRIVE_SIMULATION_SCHEMA = {
    "type": "object",
    "additionalProperties": False,
    "properties": {
        "eds": {"type": "string", "minLength": 1},
        "time_base": {"type": "number", "exclusiveMinimum": 0, "maximum": 1},
        "absolute_encoder": {"type": "boolean"},
        "transition_time": {"type": "number", "minimum": 0, "maximum": 1},
        "power_time": {"type": "number", "minimum": 0, "maximum": 1},
        "switches": {
            "type": "object", "additionalProperties": False,
            "properties": {"negative_limit": _ANGLE_OR_NONE, "positive_limit": _ANGLE_OR_NONE,
                           "home_switch": {"oneOf": [_RANGE, {"type": "null"}]},
                           "index_period": {"oneOf": [{"type": "number", "exclusiveMinimum": 0}, {"type": "null"}]},
                           "index_phase": {"type": "number"}},
        },
    },
}
IO_SIMULATION_SCHEMA = {
    "type": "object",
    "additionalProperties": False,
    "properties": {"eds": {"type": "string", "minLength": 1}},
}
