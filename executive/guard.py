"""The always-on safety guard: an e-stop or a sick device is seen within one tick, whatever the tree does.

The executive asks the guard before every tick (``ironing run`` and ``ironing
debug`` alike, through :meth:`executive.runner.Session.safe_to_tick`), also
while the tree is paused; no tree can leave it out and no substitution
replaces it. It sees the rig only through the driver interfaces:

E-stop
    ``robot.estopped()`` is true from the e-stop until the operator's reset
    (a robot stays stopped after the release: :meth:`drivers.base.Robot.reset`),
    so an e-stop shorter than a tick is seen too. The guard *trips*: the tree
    is halted (every running skill's ``terminate``; the robot is sent nothing,
    :func:`skills.safety.lift_iron` refuses under an e-stop), the mount and the
    lamps are deactivated (:meth:`drivers.base.DriverSet.stop_motion`: the axes
    stop, the lamps go off, every later command is refused) and the mission
    ends ``ESTOP`` (exit 3) with the e-stop as its cause. Releasing the e-stop
    restarts nothing: the iron comes off the cloth only by the operator's
    :func:`reset_and_lift` (``reset`` at the prompt ``ironing run`` offers on a
    terminal, or in the debugger).

Device health
    every device's :meth:`drivers.lifecycle.Device.health`. A device that falls
    sick while the iron is down (its sole within :data:`IRON_DOWN` of the cloth)
    pauses the tree: the running skills make the rig safe (the iron is lifted:
    ``Skill.pause``) and nothing is ticked until every device is healthy again,
    or :data:`HEALTH_WAIT` s have passed; then the tree carries on, and its own
    fault handling (a retried scan, ``ResetMount``, ``SafeStop``) deals with a
    device that did not come back. With the iron up, a sick device is left to
    the tree: the skill that uses it fails and the tree decides.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import IO, Any, Iterable

from drivers.errors import CommandRefused

IRON_DOWN = 0.02  # m: a sole lower than this above the cloth is down (descending, pressing, sliding, lifting off)
HEALTH_WAIT = 3.0  # s the tree stays paused for a device that fell sick while the iron was down
RELEASE_WAIT = 30.0  # s of simulated time the operator's reset waits for the scenario's e-stop release


@dataclass(frozen=True)
class Cause:
    """Why a run ended other than by its tree: ``kind`` is ``estop``, ``signal`` or ``error``."""

    kind: str
    message: str
    time: float
    device: str | None = None

    def as_dict(self) -> dict:
        out = {"kind": self.kind, "message": self.message, "time": round(self.time, 6)}
        if self.device is not None:
            out["device"] = self.device
        return out


@dataclass(frozen=True)
class Verdict:
    """What the guard found before a tick: ``estop`` (a Cause), the devices that are sick, the iron's state."""

    estop: Cause | None
    sick: dict  # device name -> what is wrong
    iron_down: bool


class SafetyGuard:
    """Watches the e-stop and every device's health (see the module doc); decides nothing about the tree itself."""

    def __init__(self, drivers, clock) -> None:
        self.drivers = drivers
        self.clock = clock
        self.handled: set[str] = set()  # devices a pause was already made for, sick since then

    def look(self) -> Verdict:
        robot = self.drivers.robot if self.drivers is not None else None
        sick: dict[str, str] = {}
        estop = None
        if robot is not None:
            try:
                if robot.estopped():
                    estop = Cause("estop", f"{robot.name}: e-stop (the robot stays stopped until the operator's "
                                  "reset)", self.clock.now(), robot.name)
            except Exception as e:  # an e-stop state nobody can read is a sick robot, not a free one
                sick[robot.name] = f"{robot.name}: e-stop state unreadable: {type(e).__name__}: {e}"
        for d in self.drivers.devices() if self.drivers is not None else ():
            try:
                problem = d.health()
            except Exception as e:
                problem = f"{d.name}: health unreadable: {type(e).__name__}: {e}"
            if problem and d.name not in sick:
                sick[d.name] = problem
        return Verdict(estop, sick, self.iron_down() if sick else False)

    def iron_down(self) -> bool:
        """Whether the sole is within IRON_DOWN of the cloth; True when that cannot be read (assume the worst)."""
        height = iron_height(self.drivers)
        return height is None or height < IRON_DOWN

    def new_problems(self, verdict: Verdict) -> dict:
        """The sick devices of ``verdict`` not yet paused for (a device is forgotten once it is well again)."""
        self.handled &= set(verdict.sick)
        return {d: p for d, p in verdict.sick.items() if d not in self.handled}

    def mark_handled(self, problems: dict) -> None:
        self.handled |= set(problems)


def iron_height(drivers) -> float | None:
    """Height of the sole above the cloth (m) from the robot's measured joints; None if it cannot be known.

    Needs the tree's controller (``drivers.extra["controller"]``, built by the
    skills that move the iron); a tree without one has no iron to watch: +inf.
    """
    robot = getattr(drivers, "robot", None)
    controller = (getattr(drivers, "extra", None) or {}).get("controller")
    if robot is None or controller is None:
        return float("inf")
    try:
        from skills.safety import sole_height

        return sole_height(controller, robot)
    except Exception:
        return None


def iron_position(drivers) -> tuple[float, float] | None:
    robot = getattr(drivers, "robot", None)
    controller = (getattr(drivers, "extra", None) or {}).get("controller")
    try:
        xy = controller.soleplate_pose(robot.joint_state())[:2, 3]
        return float(xy[0]), float(xy[1])
    except Exception:
        return None


def iron_state_lines(drivers) -> list[str]:
    """What the operator must know about the iron after an e-stop: on the cloth or not, and what to do."""
    height = iron_height(drivers)
    if height == float("inf"):
        return []
    if height is None:
        return ["the iron's position cannot be read: check the rig before you release the e-stop"]
    if height >= IRON_DOWN:
        return [f"the iron is off the cloth (sole {100 * height:.1f} cm above it)"]
    xy = iron_position(drivers)
    where = f" at ({xy[0]:+.3f}, {xy[1]:+.3f}) m" if xy else ""
    return [f"THE IRON IS ON THE CLOTH{where} (sole {1000 * height:+.1f} mm from the cloth top); the e-stop has cut "
            "its heat and it stays off until the robot is reset",
            "to lift it: release the e-stop, then reset the robot and lift the iron: `reset` at the e-stop prompt "
            "(`ironing run` on a terminal) or in `ironing debug` (docs/mission.md, \"After an e-stop\")"]


def reset_and_lift(session: Any, out: IO[str], lift_height: float | None = None) -> bool:
    """The operator's step after an e-stop: reset the robot (once the e-stop is released), then lift the iron.

    Under a simulated clock the e-stop's release is the scenario's, so the
    reset waits for it (up to RELEASE_WAIT s of simulated time); on a wall
    clock a reset refused because the e-stop is still engaged is said and
    nothing else happens. True when the iron ends off the cloth. ``lift_height``: default
    :data:`skills.planning.surface.LIFT_MAX`, as every halt's lift.
    """
    from skills.safety import lift_iron

    drivers, clock = session.drivers, session.clock
    robot = drivers.robot if drivers is not None else None
    controller = (drivers.extra or {}).get("controller") if drivers is not None else None
    if robot is None:
        out.write("reset: there is no robot\n")
        return False
    waited = 0.0
    while True:
        try:
            robot.reset()
            break
        except CommandRefused as e:
            if not getattr(clock, "simulated", False) or waited >= RELEASE_WAIT:
                out.write(f"reset refused: {e}\n")
                return False
            if waited == 0.0:
                out.write(f"reset: {e}; waiting for the e-stop's release (simulated time)\n")
            clock.advance(0.1)
            waited += 0.1
        except Exception as e:
            out.write(f"reset failed: {type(e).__name__}: {e}\n")
            return False
    out.write(f"reset t={clock.now():.2f}: {robot.name} reset (the e-stop had been released)\n")
    if controller is None:
        return True
    outcome = lift_iron(robot, controller) if lift_height is None else lift_iron(robot, controller, lift_height)
    if outcome.startswith("failed"):
        out.write(f"lift: {outcome}\n")
        return False
    session.let_motion_finish()
    height = iron_height(drivers)
    if height is None or height < IRON_DOWN:
        out.write("lift: the iron is still on the cloth\n")
        return False
    out.write(f"lift t={clock.now():.2f}: the iron is off the cloth (sole {100 * height:.1f} cm above it)\n")
    return True


def operator_prompt(session: Any, lines: Iterable[str], out: IO[str]) -> bool:
    """After an e-stop with the iron on the cloth: read ``reset`` / ``quit`` lines until the iron is lifted.

    True if the operator's reset lifted the iron. The end of input is ``quit``;
    so is Ctrl-C (KeyboardInterrupt), which leaves the iron where it is.
    """
    out.write("commands: reset (reset the robot once the e-stop is released, then lift the iron), "
              "quit (leave the iron where it is)\n")
    out.flush()
    try:
        for line in lines:
            word = line.strip()
            if word == "reset":
                if reset_and_lift(session, out):
                    return True
            elif word in ("quit", "exit", "q"):
                break
            elif word:
                out.write(f"unknown command {word!r}: reset or quit\n")
            out.flush()
    except KeyboardInterrupt:
        out.write("\n")
    return False
