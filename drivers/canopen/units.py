"""A CiA 402 drive's units: its factor group, read from the drive or set from the profile.

The profile gives ``counts_per_rad``, the encoder increments per radian of
the axis, and ``time_base``, the time unit of the drive's internal velocity
(increments per ``time_base`` seconds; accelerations per its square): 1 s
for most drives, the control loop period for some (Technosoft's internal
units are increments per slow-loop sample). The factor group scales the
objects the master writes (CiA 402, IEC 61800-7-201: internal = user x
numerator / divisor):

- positions (0x607A, 0x6064, 0x607D, 0x607C): the position factor 0x6093
  (DSP 402 v2) or 0x608F encoder resolution x 0x6091 gear ratio / 0x6092
  feed constant (later editions); none: 1;
- velocities (0x6081, 0x6099): 0x6094 velocity encoder factor (v2) or 0x6096
  velocity factor; none: as positions (position units per second);
- accelerations (0x6083, 0x6084, 0x609A): 0x6097; none: as velocities.

The factors the profile lists (``factors``) are written first; then every
factor the drive has is read back, so the units the driver converts with are
the drive's own, whatever its factory or a previous tool left there.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

#: profile name -> candidate objects (the first the drive has is written)
FACTOR_OBJECTS = {
    "position": (0x6093,), "encoder_resolution": (0x608F,), "gear_ratio": (0x6091,), "feed_constant": (0x6092,),
    "velocity": (0x6094, 0x6096), "acceleration": (0x6097,),
}
FACTOR_SCHEMA = {
    "type": "object", "additionalProperties": False,
    "properties": {name: {"type": "array", "items": {"type": "integer", "minimum": 1, "maximum": 0xFFFFFFFF},
                          "minItems": 2, "maxItems": 2} for name in FACTOR_OBJECTS},
}


@dataclass(frozen=True)
class AxisUnits:
    """Drive units per SI unit of the axis."""

    position: float  # position units per rad (its sign: the axis' direction)
    velocity: float  # velocity units per rad/s
    acceleration: float  # acceleration units per rad/s^2
    factors: dict  # object -> (numerator, divisor) as read from the drive

    def describe(self) -> str:
        if not self.factors:
            return "no factor group"
        return ", ".join(f"0x{i:04X} = {n}/{d}" for i, (n, d) in sorted(self.factors.items()))


def write_factors(sdo_download, present, profile_factors: dict) -> None:
    """Write the profile's factors into the objects the drive has; ValueError naming a factor it lacks."""
    for name, (numerator, divisor) in profile_factors.items():
        index = next((i for i in FACTOR_OBJECTS[name] if present(i)), None)
        if index is None:
            objects = " or ".join(f"0x{i:04X}" for i in FACTOR_OBJECTS[name])
            raise ValueError(f"the drive has no {name} factor ({objects}) to write")
        sdo_download(index, 1, struct.pack("<I", numerator))
        sdo_download(index, 2, struct.pack("<I", divisor))


def read_units(sdo_upload, present, counts_per_rad: float, time_base: float) -> AxisUnits:
    """The axis' units from the factors the drive has (``present(index)``); ValueError for a factor of 0."""
    factors = {}
    for index in (0x608F, 0x6091, 0x6092, 0x6093, 0x6094, 0x6096, 0x6097):
        if present(index):
            numerator = int.from_bytes(sdo_upload(index, 1)[:4], "little")
            divisor = int.from_bytes(sdo_upload(index, 2)[:4], "little")
            if numerator == 0 or divisor == 0:
                raise ValueError(f"factor 0x{index:04X} is {numerator}/{divisor}: set it (factors: in the profile)")
            factors[index] = (numerator, divisor)

    def ratio(index: int) -> float:
        n, d = factors[index]
        return n / d

    if 0x6093 in factors:
        f_position = ratio(0x6093)
    else:
        f_position = 1.0
        for index, power in ((0x608F, 1), (0x6091, 1), (0x6092, -1)):
            if index in factors:
                f_position *= ratio(index) ** power
    f_velocity = next((ratio(i) for i in (0x6094, 0x6096) if i in factors), f_position)
    f_acceleration = ratio(0x6097) if 0x6097 in factors else f_velocity
    cpr = abs(counts_per_rad)
    units = AxisUnits(counts_per_rad / f_position, cpr * time_base / f_velocity, cpr * time_base ** 2 / f_acceleration,
                      factors)
    if not all(math.isfinite(v) and v > 0 for v in (abs(units.position), units.velocity, units.acceleration)):
        raise ValueError(f"the factor group gives no usable units ({units.describe()})")
    return units
