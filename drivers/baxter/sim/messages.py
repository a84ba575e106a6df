"""The ROS message types the emulated robot's rosbridge server knows, and the check of a message against its type.

Field lists from the message definitions: std_msgs and sensor_msgs (ROS 1),
baxter_core_msgs from RethinkRobotics/baxter_common. A server that lacks a
type answers an advertise, subscribe or publish with an error status message
(ROSBRIDGE_PROTOCOL.md 3.3.1, 3.3.3): :data:`TYPES` is what this one has.
"""

from __future__ import annotations

TYPES: dict[str, dict[str, str]] = {
    "std_msgs/Bool": {"data": "bool"},
    "std_msgs/Empty": {},
    "std_msgs/Float64": {"data": "float64"},
    "std_msgs/Header": {"seq": "uint32", "stamp": "time", "frame_id": "string"},
    "sensor_msgs/JointState": {"header": "std_msgs/Header", "name": "string[]", "position": "float64[]",
                               "velocity": "float64[]", "effort": "float64[]"},
    "baxter_core_msgs/AssemblyState": {"ready": "bool", "enabled": "bool", "stopped": "bool", "error": "bool",
                                       "estop_button": "uint8", "estop_source": "uint8"},
    "baxter_core_msgs/JointCommand": {"mode": "int32", "command": "float64[]", "names": "string[]"},
    "baxter_core_msgs/EndEffectorCommand": {"id": "uint32", "command": "string", "args": "string",
                                            "sender": "string", "sequence": "uint32"},
    "baxter_core_msgs/EndEffectorState": {
        "timestamp": "time", "id": "uint32", "enabled": "uint8", "calibrated": "uint8", "ready": "uint8",
        "moving": "uint8", "gripping": "uint8", "missed": "uint8", "error": "uint8", "reverse": "uint8",
        "position": "float32", "force": "float32", "state": "string", "command": "string",
        "command_sender": "string", "command_sequence": "uint32"},
    "baxter_core_msgs/EndEffectorProperties": {
        "id": "uint32", "ui_type": "uint8", "manufacturer": "string", "product": "string", "serial_number": "string",
        "hardware_rev": "string", "firmware_rev": "string", "firmware_date": "string", "has_calibration": "bool",
        "controls_grip": "bool", "senses_grip": "bool", "reverses_grip": "bool", "controls_force": "bool",
        "senses_force": "bool", "controls_position": "bool", "senses_position": "bool", "properties": "string"},
}

_INTS = {"int8", "int16", "int32", "int64", "uint8", "uint16", "uint32", "uint64"}
_FLOATS = {"float32", "float64"}


def default(kind: str):
    if kind.endswith("[]"):
        return []
    if kind == "bool":
        return False
    if kind in _INTS:
        return 0
    if kind in _FLOATS:
        return 0.0
    if kind == "string":
        return ""
    if kind == "time":
        return {"secs": 0, "nsecs": 0}
    return {name: default(k) for name, k in TYPES[kind].items()}


def _value_ok(kind: str, value) -> bool:
    if kind.endswith("[]"):
        return isinstance(value, list) and all(_value_ok(kind[:-2], v) for v in value)
    if kind == "bool":
        return isinstance(value, bool)
    if kind in _INTS:
        return isinstance(value, int) and not isinstance(value, bool)
    if kind in _FLOATS:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if kind == "string":
        return isinstance(value, str)
    if kind == "time":
        return isinstance(value, dict) and set(value) <= {"secs", "nsecs"}
    return isinstance(value, dict) and not conform(kind, value)[0]


def conform(kind: str, msg) -> tuple[list[str], list[str], dict]:
    """(errors, warnings, the message with missing fields filled) for ``msg`` as a ``kind``."""
    fields = TYPES[kind]
    if not isinstance(msg, dict):
        return [f"a {kind} is an object, not {type(msg).__name__}"], [], {}
    errors = [f"{kind} has no field {name!r}" for name in msg if name not in fields]
    errors += [f"field {name!r} of {kind} is not a {k}" for name, k in fields.items()
               if name in msg and not _value_ok(k, msg[name])]
    missing = [name for name in fields if name not in msg]
    # a header may be left out (rosbridge fills it); other missing fields are a warning
    warnings = [f"{kind} field {name!r} missing: filled with its default" for name in missing if name != "header"]
    return errors, warnings, {**{name: default(fields[name]) for name in missing}, **msg}
