"""Scan skills: the curvature scan (mount sweep + depth frames) and the discontinuity scan (two lights).

Each step of a scan is its own tick: a behaviour starts a mount move or a
lamp switch, returns RUNNING, and checks the result on the next tick, so a
debugger can step through a scan and a halt stops it between steps.
"""

from __future__ import annotations

import numpy as np
from py_trees.common import Status

from drivers.errors import DeviceFault, DeviceTimeout
from drivers.mount_model import sweep_path

from .base import Skill
from .ports import Port


class MountSweep(Skill):
    """Turn both mount axes together along a circle and take a depth frame at each pose.

    The paper turns both motors at once for two rotations: a circle in
    (pan, tilt) keeps both axes moving, which gives the parallax fusion needs
    (one axis alone does not). Here the mount stops at ``frames`` poses on that
    circle and a frame is taken at each (step and shoot: the pose of each frame
    is then the measured one, not an interpolation).

    - RUNNING while the mount moves or a frame is being taken;
    - SUCCESS when every frame is taken: ``depth_frames`` holds the list of
      :class:`drivers.base.DepthFrame` and the mount is sent back home;
    - FAILURE when the mount times out or faults, or a frame is dropped more
      than ``frame_retries`` times in a row (the device is named in the
      feedback message). The tree decides whether to retry the sweep.
    """

    PORTS = (
        Port("frames", "param", int, 12, "depth frames per sweep (>= 4: TSDF fusion needs a few)"),
        Port("amplitude", "param", float, 0.12, "radius of the (pan, tilt) circle, rad"),
        Port("turns", "param", float, 2.0, "turns of the circle over the sweep"),
        Port("move_timeout", "param", float, 5.0, "seconds a mount move may take"),
        Port("frame_retries", "param", int, 2, "a dropped frame is asked again this many times"),
        Port("depth_frames", "out", list, doc="the depth frames taken, in capture order"),
    )

    def setup(self, **kwargs):
        super().setup(**kwargs)
        self.mount = self.require("mount")
        self.camera = self.require("camera")

    def initialise(self) -> None:
        n = self.param("frames")
        if n < 1:
            raise ValueError(f"frames must be >= 1, got {n}")
        self._poses = sweep_path(n, self.param("amplitude"), self.param("turns"))
        self._frames: list = []
        self._moving = False
        self._drops = 0
        self._homing = False

    def update(self) -> Status:
        if self._homing:
            if self.mount.poll().moving:
                return Status.RUNNING
            self.write("depth_frames", self._frames)
            self.feedback_message = f"{len(self._frames)} frames"
            return Status.SUCCESS
        i = len(self._frames)
        if not self._moving:
            pan, tilt = self._poses[i]
            self.mount.start_move(pan, tilt, self.param("move_timeout"))
            self._moving = True
            self.feedback_message = f"frame {i + 1}/{len(self._poses)}: moving to ({pan:+.3f}, {tilt:+.3f})"
            return Status.RUNNING
        if self.mount.poll().moving:
            return Status.RUNNING
        try:
            frame = self.camera.capture_depth(self.mount.positions())
        except DeviceTimeout:
            self._drops += 1
            if self._drops > self.param("frame_retries"):
                raise
            self.feedback_message = f"frame {i + 1}: dropped, asking again ({self._drops})"
            return Status.RUNNING
        self._drops = 0
        self._frames.append(frame)
        self._moving = False
        if len(self._frames) == len(self._poses):
            self.mount.start_home(self.param("move_timeout"))
            self._homing = True
        return Status.RUNNING


class CaptureDepth(Skill):
    """Take one depth frame at the mount's current pose and append it to ``depth_frames``.

    SUCCESS with the frame appended; FAILURE if the camera drops it (DeviceTimeout naming the camera).
    """

    PORTS = (
        Port("depth_frames", "in", list, [], "frames so far (a missing key is an empty list)"),
        Port("frames_out", "out", list, doc="the same list with one more frame"),
    )

    def setup(self, **kwargs):
        super().setup(**kwargs)
        self.mount = self.require("mount")
        self.camera = self.require("camera")

    def update(self) -> Status:
        frames = list(self.read("depth_frames") or [])
        frames.append(self.camera.capture_depth(self.mount.positions()))
        self.write("frames_out", frames)
        return Status.SUCCESS


def mean_brightness(image: np.ndarray) -> float:
    """Mean intensity in [0, 1] of a gray or BGR image of any integer or float dtype."""
    img = np.asarray(image)
    scale = float(np.iinfo(img.dtype).max) if np.issubdtype(img.dtype, np.integer) else 1.0
    return float(img.mean()) / scale


class CaptureLights(Skill):
    """The discontinuity scan: one colour image with each lamp alone, checked against a dark image.

    Ticks: both lamps off and a dark image; lamp 1 alone and its image; lamp 2
    alone and its image; both off again. An image under a lamp that is not
    brighter than the dark one by ``min_gain`` (relative) means the lamp did
    not light: FAILURE with a DeviceFault naming it (``lights/light 2``).

    - RUNNING between the steps;
    - SUCCESS with ``light_images`` (two :class:`drivers.base.ColorFrame`) and
      ``references`` (the camera's bare-table references under each lamp);
    - FAILURE on a dead lamp, a lamp that does not switch, or a dropped image.
    The lamps are switched off when it ends or is halted.
    """

    PORTS = (
        Port("min_gain", "param", float, 0.05, "a lit image must be this much brighter than the dark one (relative)"),
        Port("frame_retries", "param", int, 2, "a dropped image is asked again this many times"),
        Port("light_images", "out", list, doc="[image under lamp 1, image under lamp 2]"),
        Port("references", "out", list, doc="[bare table under lamp 1, under lamp 2]"),
    )

    def setup(self, **kwargs):
        super().setup(**kwargs)
        self.lights = self.require("lights")
        self.camera = self.require("camera")
        self.mount = self.require("mount")

    def initialise(self) -> None:
        self._step = 0
        self._dark = None
        self._images: list = []
        self._drops = 0

    def _capture(self):
        try:
            frame = self.camera.capture_color(self.mount.positions())
        except DeviceTimeout:
            self._drops += 1
            if self._drops > self.param("frame_retries"):
                raise
            return None
        self._drops = 0
        return frame

    def update(self) -> Status:
        if self._step == 0:
            self.lights.only(None)
            self._step = 1
            self.feedback_message = "dark image"
            return Status.RUNNING
        frame = self._capture()
        if frame is None:
            self.feedback_message = "image dropped, asking again"
            return Status.RUNNING
        if self._step == 1:
            self._dark = mean_brightness(frame.image)
        else:
            light = self._step - 1
            lit = mean_brightness(frame.image)
            if lit <= self._dark * (1.0 + self.param("min_gain")) + 1e-3:
                raise DeviceFault(f"{self.lights.name}/light {light}",
                                  f"lamp is switched on but the image is no brighter than with both lamps off "
                                  f"(mean {lit:.3f} vs {self._dark:.3f}): dead lamp?")
            self._images.append(frame)
        if self._step == 3:
            self.lights.only(None)
            self.write("light_images", self._images)
            self.write("references", [self.camera.reference_color(1), self.camera.reference_color(2)])
            self.feedback_message = "both lamps done"
            return Status.SUCCESS
        self.lights.only(self._step)
        self._step += 1
        self.feedback_message = f"lamp {self._step - 1} on"
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        if new_status != Status.SUCCESS and getattr(self, "lights", None) is not None:
            try:
                self.lights.only(None)
            except Exception as e:  # a lamp that cannot be switched off is reported, halting goes on
                self.record_error(e, "terminate")
