"""``--faults random``: one fault of a random kind at a random time, drawn from a seed.

Every ``(device, kind)`` the scenario format knows (``drivers.sim.scenario.FAULT_KINDS``) is equally
likely; the fault starts at a time drawn uniformly from :data:`FAULT_WINDOW_S` (a mission's scans and
first ironing actions fall in it); the fields a kind needs are drawn by :data:`PARAMETERS`. The draw
uses its own random stream (:data:`FAULT_STREAM` and the seed), so a seed's cloth is the same with or
without its fault.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..errors import UsageError

FAULT_WINDOW_S = (0.0, 30.0)  # s of sim time; the first scan ends near 7 s, ironing follows
FAULT_STREAM = 0xFA017  # mixed with the seed: a stream apart from the scenario generator's

Draw = Callable[[np.random.Generator], dict]


def _maybe_for(lo: float, hi: float) -> Draw:
    """Half of the faults last ``for_s`` (drawn in ``[lo, hi]``), the others for good (or until reset)."""
    return lambda rng: {} if rng.uniform() < 0.5 else {"for_s": round(float(rng.uniform(lo, hi)), 2)}


PARAMETERS: dict[tuple[str, str], Draw] = {
    ("mount", "timeout"): lambda rng: {"for_s": round(float(rng.uniform(0.5, 3.0)), 2)},
    ("mount", "fault"): _maybe_for(0.5, 5.0),
    ("lights", "dead"): lambda rng: {"light": int(rng.integers(1, 3))},
    ("camera", "drop_frames"): lambda rng: {"count": int(rng.integers(1, 6))},
    ("robot", "estop"): _maybe_for(1.0, 5.0),
}


def fault_kinds() -> list[tuple[str, str]]:
    from drivers.sim.scenario import FAULT_KINDS

    return [(device, kind) for device, kinds in FAULT_KINDS.items() for kind in kinds]


def draw_fault(seed: int) -> dict:
    """The fault of ``seed``: ``{"device", "kind", "at_s", ...}`` as a scenario's ``faults:`` item."""
    rng = np.random.default_rng([FAULT_STREAM, int(seed)])
    kinds = fault_kinds()
    device, kind = kinds[int(rng.integers(len(kinds)))]
    at_s = round(float(rng.uniform(*FAULT_WINDOW_S)), 2)
    draw = PARAMETERS.get((device, kind))
    if draw is None:  # the scenario format learnt a kind this table does not know yet
        raise UsageError(f"--faults random: no parameters for a {device} {kind} fault "
                         "(add them to executive/sweep/faults.py PARAMETERS)")
    return {"device": device, "kind": kind, "at_s": at_s, **draw(rng)}


def describe(fault: dict) -> str:
    """``robot estop at 12.3 s (for 2.0 s)``: the fault in a few words."""
    extra = [f"{k} {v}" for k, v in fault.items() if k not in ("device", "kind", "at_s", "for_s")]
    text = f"{fault['device']} {fault['kind']} at {fault['at_s']:g} s"
    if "for_s" in fault:
        text += f" for {fault['for_s']:g} s"
    return text + (f" ({', '.join(extra)})" if extra else "")


def with_fault(data: dict, fault: dict) -> dict:
    """Scenario data with ``fault`` added to its ``faults:`` (the data itself is not changed)."""
    return {**data, "faults": list(data.get("faults") or []) + [dict(fault)]}
