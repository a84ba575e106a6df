"""The simulated world: one cloth, the mount's true mechanics, the lamps, Baxter and the fault schedule.

A :class:`World` advances only on the executive's :class:`~drivers.clock.SimClock`
(it subscribes to it): after every advance it integrates the arms' trajectory
and the cloth physics (:mod:`drivers.sim.physics`) in sub-steps of at most
10 ms while anything moves, in one step while everything rests (the rules
compose exactly then). The simulated drivers (:mod:`drivers.sim.drivers`) and
the CANopen engineer's simulated drives are views of it; tests and reports
read the ground truth through :meth:`World.truth` and the helpers below.

E-stop: when ``robot/estop`` fires, the running trajectory stops where the
arm is (FAILED), the robot is disabled and the iron's heater is cut, so a
frozen arm cannot scorch the cloth. Releasing the e-stop restores neither:
as on Baxter, the robot stays *stopped* (``robot_stopped``) and the heater
off until the operator's reset (:meth:`World.reset_robot`, which
:meth:`SimRobot.reset` calls), refused while the e-stop is still engaged.
"""

from __future__ import annotations

import threading

import numpy as np

from ..base import Intrinsics, TrajectoryState
from ..mount_model import MountModel
from ..rig import Rig
from .cloth import Cloth
from .faults import FaultSchedule
from .mount import Lamps, MountMechanics
from .physics import ClothPhysics, IronContact
from .robot import SIDES, ArmState, BaxterKinematics, iron_hand_change
from .scan import SceneRenderer, cloth_truth
from .scenario import Scenario

MAX_STEP = 0.01  # s: physics sub-step while the arms move


class World:
    def __init__(self, scenario: Scenario, clock, rig: Rig | None = None) -> None:
        self.scenario = scenario
        self.clock = clock
        self.rig = rig or Rig()
        self.cloth = Cloth.from_scenario(scenario)
        self.faults = FaultSchedule(scenario.faults, clock)
        self.mount = MountMechanics(clock, self.faults)
        self.lamps = Lamps(self.faults)
        self.mount_model = MountModel.from_params(scenario.mount)  # the TRUE mount geometry
        self.kinematics = BaxterKinematics()
        self.arms = ArmState()
        self.physics = ClothPhysics(self.cloth, scenario.physics, self.rig)
        self.renderer = SceneRenderer(self.cloth, scenario)
        self.rng = np.random.default_rng([scenario.seed, 2])
        self.iron_hot = True
        self.estop = False  # the e-stop is engaged now
        self.robot_stopped = False  # stopped by an e-stop and not reset since (engaged or released)
        self._lock = threading.RLock()
        self._t = clock.now()
        self._T_table_base = self.rig.T_table_base()
        self._T_hand_sole = self.rig.iron.T_hand_sole()
        self._frames = (self.rig.iron.hand_frame,) + tuple(f"{side}_gripper" for side in SIDES)
        self._grip_side = self.rig.pull_arm  # the free gripper the cloth physics follows
        self._update_poses()
        self._step_physics(self._t, self._t)
        self._unsubscribe = clock.subscribe(self._on_tick)

    # ------------------------------------------------------------ stepping
    def _update_poses(self) -> None:
        hand, *tips = self.kinematics.poses(self.arms.q, self._frames)
        self.hand_sole_pose = self._T_table_base @ hand @ self._T_hand_sole  # where the sole is when held
        rest = self.rig.iron_rest
        self.sole_pose = rest.T_table_sole() if self.arms.iron_on_rest and rest is not None else self.hand_sole_pose
        self.tip_poses = {side: self._T_table_base @ tip for side, tip in zip(SIDES, tips)}
        self.tip_pose = self.tip_poses[self._grip_side]

    def _free_side(self) -> str:
        """The gripper the cloth physics follows: a closed gripper not holding the iron (the current one first),
        else the pulling arm's."""
        free = [s for s in SIDES if s != self.rig.iron.arm or self.arms.iron_on_rest]
        closed = [s for s in free if self.arms.grippers[s]]
        if self._grip_side in closed:
            return self._grip_side
        return closed[0] if closed else self.rig.pull_arm

    def _step_physics(self, t0: float, t1: float) -> None:
        self.physics.step(t0, t1, self.sole_pose, self.tip_pose[:3, 3], self.arms.grippers[self._grip_side],
                          self.iron_hot)

    def _on_tick(self, t: float) -> None:
        with self._lock:
            t0 = self._t
            if t <= t0:
                return
            moving = self.arms.running()
            n = int(np.ceil((t - t0) / MAX_STEP)) if moving else 1
            edges = np.linspace(t0, t, n + 1)
            for a, b in zip(edges[:-1], edges[1:]):
                self._substep(float(a), float(b))
            self._t = t

    def _estop_since(self, t0: float, t1: float):
        """The e-stop fault engaged at some time in (t0, t1], however short (a press between two ticks counts)."""
        for f in self.faults.faults:
            if f.device == "robot" and f.kind == "estop" and f.at_s <= t1 and f.until > t0:
                return f
        return None

    def _substep(self, t0: float, t1: float) -> None:
        engaged = self._estop_since(t0, t1)
        if engaged is not None and not self.estop and not (self.robot_stopped and engaged.at_s <= t0):
            self.estop = self.robot_stopped = True
            self.iron_hot = False
            self.arms.halt(max(t0, engaged.at_s), TrajectoryState.FAILED, "e-stop engaged")
            self.arms.enabled = False
            self.physics.events.append({"t": max(t0, engaged.at_s), "event": "e-stop", "iron_hot": False})
        if self.estop and self.faults.active("robot", "estop", at=t1) is None:
            self.estop = False  # the robot stays stopped and the heater off until the reset
            self.physics.events.append({"t": t1, "event": "e-stop released"})
        moving = self.arms.running()
        if moving:
            self.arms.advance(t1)
            self._update_poses()
        events = len(self.physics.events)
        self._step_physics(t0, t1)
        for e in self.physics.events[events:]:  # which motion put the sole on the cloth (ground truth for tests)
            if e["event"] == "iron down":
                e["segment"] = self.arms.status.message if moving else ""

    def reset_robot(self) -> bool:
        """The operator's reset after an e-stop: the robot may be enabled again and the heater comes back.

        False (and nothing changes) while the e-stop is still engaged.
        """
        with self._lock:
            if self.estop:
                return False
            if self.robot_stopped:
                self.robot_stopped = False
                self.iron_hot = True
                self.physics.events.append({"t": self.clock.now(), "event": "robot reset", "iron_hot": True})
            return True

    def set_gripper(self, side: str, closed: bool) -> None:
        """Open/close a gripper now (the physics sees the change at once). The iron hand sets the iron on its
        rest by opening there and takes it back by closing there (:func:`drivers.sim.robot.iron_hand_change`);
        ValueError when opening it would drop the iron."""
        with self._lock:
            t = self.clock.now()
            if side == self.rig.iron.arm:
                on_rest, event = iron_hand_change(self.arms.iron_on_rest, bool(closed), self.hand_sole_pose,
                                                  self.rig.iron_rest)
                self.arms.iron_on_rest = on_rest
                if event:
                    self.physics.events.append({"t": t, "event": event})
            self.arms.grippers[side] = bool(closed)
            side_now = self._free_side()
            if side_now != self._grip_side:  # the physics follows another gripper: from where that one is
                self._step_physics(t, t)
                self._grip_side = side_now
                self._update_poses()
                self.physics.step(t, t, self.sole_pose, self.tip_pose[:3, 3], False, self.iron_hot)
            self._update_poses()
            self._step_physics(t, t)

    def set_joints(self, q: dict[str, float]) -> None:
        """Place the arms (tests and set-up only: no limit checks, no motion in between)."""
        from .robot import ARM_JOINTS

        with self._lock:
            for n, v in q.items():
                self.arms.q[ARM_JOINTS.index(n)] = float(v)
            self._update_poses()
            t = self.clock.now()
            self._step_physics(t, t)

    def close(self) -> None:
        """Stop following the clock."""
        self._unsubscribe()

    # ------------------------------------------------------------ sensors
    def true_depth_pose(self) -> np.ndarray:
        return self.mount_model.T_table_depth(*self.mount.angles())

    def true_color_pose(self) -> np.ndarray:
        return self.mount_model.T_table_color(*self.mount.angles())

    def render_depth(self, K: Intrinsics) -> np.ndarray:
        """A noisy depth image from the depth camera at the mount's TRUE angles now."""
        with self._lock:
            return self.renderer.depth(self.true_depth_pose(), K, self.rng)

    def lit_lamps(self) -> list[int]:
        return [k for k in (1, 2) if self.lamps.lit(k)]

    def render_color(self, K: Intrinsics) -> np.ndarray:
        """A float (0..1) gray image from the colour camera at the TRUE angles, under the lamps that give light."""
        with self._lock:
            return self.renderer.light(self.true_color_pose(), K, self.lit_lamps(), self.rng)

    def render_reference(self, light: int, K: Intrinsics) -> np.ndarray:
        """The bare table under lamp ``light`` alone, from the colour camera at the mount's home pose."""
        with self._lock:
            return self.renderer.light(self.mount_model.T_table_color(0.0, 0.0), K, light, self.rng, reference=True)

    # ------------------------------------------------------------ ground truth
    def iron_contact(self) -> IronContact:
        """Is the sole touching / pressing the cloth now, how deep (m below the flat cloth top), where."""
        return self.physics.contact

    def remaining_wrinkles(self, min_height: float = 0.001, min_length: float = 0.0) -> list[dict]:
        """Wrinkles (permanent, riding and creases) whose highest point is still at least ``min_height``,
        and of which at least ``min_length`` metres stand that high."""
        with self._lock:
            standing = [w.standing_length(self.cloth.bump_ratio(w), min_height) for w in self.cloth.wrinkles]
            return [t for t in cloth_truth(self.cloth, min_height)["wrinkles"] if standing[t["index"]] >= min_length]

    def remaining_bumps(self, min_height: float = 0.003) -> list[dict]:
        return cloth_truth(self.cloth, min_height)["bumps"]

    def scorch_marks(self) -> list[dict]:
        return list(self.physics.scorch_marks)

    def truth(self) -> dict:
        """JSON-able ground truth: cloth (its outline now), the rig's work area, wrinkles and bumps now, scorch marks,
        dwell, contacts, pulls, faults (docs/simulation.md, "Ground truth")."""
        with self._lock:
            ph = self.physics
            episodes = [e.as_dict() for e in ph.episodes]
            c = ph.contact
            return {
                "time": self.clock.now(),
                **cloth_truth(self.cloth),
                "work_area": {"min": list(self.rig.work_area_min), "max": list(self.rig.work_area_max)},
                "scorch_marks": list(ph.scorch_marks),
                "max_dwell": ph.max_dwell,
                "contacts_on_bumps": list(ph.contacts_on_bumps),
                "iron_contact": {
                    "now": {"touching": c.touching, "pressed": c.pressed, "depth": c.depth,
                            "position": list(c.position)},
                    "count": len(episodes),
                    "total_time": float(sum((e["end"] or e["start"]) - e["start"] for e in episodes)),
                    "max_depth": max((e["max_depth"] for e in episodes), default=0.0),
                    "episodes": episodes[-100:],
                },
                "pulls": [dict(p) for p in ph.pulls],
                "events": list(ph.events[-500:]),
                "faults": self.faults.fired(),
                "estop": self.estop,
                "robot_stopped": self.robot_stopped,
                "iron_hot": self.iron_hot,
                "iron_on_rest": self.arms.iron_on_rest,
            }
