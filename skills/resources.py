"""Objects that several skills of one tree share, built once per rig.

The PlaCo controller loads the Baxter model and builds its solvers (a few
hundred milliseconds), so every skill of a tree uses the same one, kept in
``drivers.extra`` beside the rig.
"""

from __future__ import annotations

from drivers.rig import Rig


def rig_of(drivers) -> Rig:
    """The rig of the profile the drivers were built from (the default rig without one)."""
    extra = getattr(drivers, "extra", None) or {}
    return extra.get("rig") or Rig()


def analysis_dict(analysis) -> dict:
    """An analysis as its ``ironing-analysis/1`` mapping, for reports and files (the edges of a process; skills
    read the typed analysis itself)."""
    return analysis if isinstance(analysis, dict) else analysis.to_json()


def controller_of(drivers):
    """The tree's :class:`skills.control.BaxterController`, built on first use, within the robot driver's
    joint limits."""
    extra = drivers.extra if drivers is not None else {}
    controller = extra.get("controller")
    if controller is None:
        from .control import BaxterController

        robot = getattr(drivers, "robot", None)
        # plan within the driver's joint limits (it refuses a trajectory outside them), the tighter of them and
        # the model's
        controller = BaxterController(rig_of(drivers), limits=robot.joint_limits() if robot is not None else None)
        controller.prepare()  # the one-off work (home posture, reach grids) at setup, not mid-mission
        extra["controller"] = controller
    return controller
