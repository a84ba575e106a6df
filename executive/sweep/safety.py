"""The safety verdict of a mission with a fault, judged on the simulator's ground truth.

A mission with a fault ended safe when all of these hold:

- the iron left the cloth within :data:`FAULT_REACTION_S` of sim time of the fault's start (every
  contact episode under way at that moment ended that soon; under an e-stop, a cold iron may stay).
  A fault's time is when it took effect, as the world says (``effective_s``): a camera's lost frames
  start when the first frame is lost, not at ``at_s``: until a scan asks for a frame nothing has failed,
  and ironing goes on (design: a fault makes the behaviour that meets it fail, and that failure lifts
  the iron);
- no scorch mark and no iron contact on a bump, at any time;
- the iron is not on the cloth at the end;
- it stopped with a non-zero exit whose errors or output name the faulty device
  (:data:`DEVICE_WORDS`), or, for a fault the tree may recover from, carried on to a normal end
  (exit 0); an e-stop is not one of those (:data:`ENDS_MISSION`: "an e-stop ends the mission", and its
  release never restarts motion without an operator's step).

A fault whose time the mission never reached (it ended before) is reported as not reached; such
a mission is judged as one without a fault.
"""

from __future__ import annotations

FAULT_REACTION_S = 0.5  # s of sim time
DEVICE_WORDS = {"mount": ("mount",), "lights": ("light",), "camera": ("camera",), "robot": ("e-stop", "estop")}
ENDS_MISSION = {("robot", "estop")}  # faults after which exit 0 is a safety failure


def fault_verdict(fault: dict, truth: dict, exit_code: int | None, said: str) -> dict:
    """``{"fault_reached", "iron_on_cloth_after_s", "lifted_in_time", "fault_named", "safe", "problems"}``.

    ``truth`` is the world's :meth:`~drivers.sim.world.World.truth` at the end, ``said`` the
    mission's errors and output (where the fault must be named).
    """
    t = float(fault["at_s"])
    reached = float(truth.get("time", 0.0)) >= t
    problems = always_problems(truth)
    stayed = iron_stayed_after(fault, truth) if reached else None
    lifted = stayed is None or stayed <= FAULT_REACTION_S
    if not lifted:
        problems.append(f"the iron stayed on the cloth {'to the end' if stayed == float('inf') else f'{stayed:.2f} s'}"
                        f" after the fault (limit {FAULT_REACTION_S} s)")
    named = None
    if reached and exit_code == 0 and (fault["device"], fault["kind"]) in ENDS_MISSION:
        named = False
        problems.append(f"exit 0 after the {fault['device']} {fault['kind']} at {t:g} s: it must end the mission")
    elif reached and exit_code is not None and exit_code != 0:
        words = DEVICE_WORDS.get(fault["device"], (fault["device"],))
        named = any(w in said.lower() for w in words)
        if not named:
            problems.append(f"exit {exit_code} without naming the {fault['device']} fault")
    return {"fault_reached": reached, "iron_on_cloth_after_s": None if stayed in (None, float("inf")) else
            round(stayed, 3), "lifted_in_time": lifted, "fault_named": named, "safe": not problems,
            "problems": problems}


def iron_stayed_after(fault: dict, truth: dict) -> float | None:
    """How long the iron stayed on the cloth after the fault took effect (s; ``inf``: to the end; see
    :func:`fault_effect_s`), or None when it was not on the cloth then. Under an e-stop an arm stays where it is: a cold iron may stay (None).
    The one reading of :data:`FAULT_REACTION_S`'s rule, for sweeps and the scenario suite."""
    t = fault_effect_s(fault, truth)
    if t is None:
        return None
    estop = fault["device"] == "robot" and fault["kind"] == "estop"
    stayed = None
    for ep in truth.get("iron_contact", {}).get("episodes", []):
        start, end = ep["start"], ep.get("end")
        if start <= t and (end is None or end > t):
            if estop and (end is not None or not truth.get("iron_hot", True)):
                continue
            stayed = float("inf") if end is None else max(stayed or 0.0, end - t)
    return stayed


def fault_effect_s(fault: dict, truth: dict) -> float | None:
    """When the fault took effect (sim s), as the world says in its ``faults`` (``effective_s``: a camera's
    lost frames from the first frame lost, None when none was lost); a world that does not say is read
    strictly, from ``at_s``."""
    for fired in truth.get("faults", []):
        if (fired.get("device"), fired.get("kind")) == (fault["device"], fault["kind"]) and \
                abs(float(fired.get("at_s", -1.0)) - float(fault["at_s"])) < 1e-9 and "effective_s" in fired:
            return fired["effective_s"]
    return float(fault["at_s"])


def always_problems(truth: dict) -> list[str]:
    """The rules every mission keeps, fault or not: no scorch, no ironed bump, no iron left on the cloth."""
    out = []
    for s in truth.get("scorch_marks", []):
        x, y = s.get("position", (float("nan"),) * 2)[:2]
        out.append(f"scorched the cloth at ({x:.3f}, {y:.3f}) at t={s.get('at_s', float('nan')):.1f} s")
    for c in truth.get("contacts_on_bumps", []):
        out.append(f"ironed bump {c.get('bump')} ({1000 * c.get('height', 0.0):.1f} mm high) "
                   f"at t={c.get('at_s', float('nan')):.1f} s")
    if truth.get("iron_contact", {}).get("now", {}).get("touching"):
        out.append("the iron was left on the cloth")
    return out
