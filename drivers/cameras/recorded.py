"""A recorded scan played back as the camera on the mount (driver type ``recorded``), and its lamps.

``RecordedCamera`` reads a scan directory (``../shared/spec/scan-format.md``,
through :func:`drivers.scanfile.read_scan`) at configure time and serves it:

- ``capture_depth(mount)``: with ``select: nearest`` (the default) the frame
  recorded at the mount angles nearest to the requested ones (Euclidean in
  (pan, tilt)); frames without recorded angles, or ``select: order``, are
  served in capture order, wrapping around. The frame keeps its recorded
  ``T_table_camera`` (what the recording rig measured) and its recorded mount
  angles. With ``tolerance`` (rad) a request farther than that from every
  recorded pose is refused (CommandRefused) instead of served.
- ``capture_color()``: the recorded image under the lamp that is on now
  (light 1 -> ``light1.png``, light 2 -> ``light2.png``); both on -> their sum
  (light adds up on a linear sensor), both off -> a black image (a dark
  room). Images are 16-bit gray.
- ``reference_color(light)``: the recorded bare-table reference of that lamp.
- Which lamp is on comes from the rig's lights driver
  (:data:`drivers.cameras.LAMP_STATE_KEY`); ``RecordedLights`` (driver type
  ``recorded_lights``) is a lights driver with no hardware behind it for
  rigs that play back a scan.

A missing or broken scan directory fails ``configure`` with DeviceUnavailable
naming the first problem as ``file:line:col``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..base import Camera, ColorFrame, DepthFrame, Intrinsics, Lights
from ..errors import CommandRefused, DeviceUnavailable
from ..yamlsource import ConfigError
from . import LAMP_STATE_KEY, lamp_state


class RecordedCamera(Camera):
    PARAMS = {
        "type": "object",
        "additionalProperties": False,
        "required": ["scan"],
        "properties": {
            "scan": {"type": "string", "minLength": 1},
            "select": {"enum": ["nearest", "order"]},
            "tolerance": {"type": "number", "exclusiveMinimum": 0},
        },
    }

    def __init__(self, name: str, scan_dir: Path, context, *, select: str = "nearest",
                 tolerance: float | None = None) -> None:
        super().__init__(name, context.clock)
        self.scan_dir = Path(scan_dir)
        self.context = context
        self.select = select
        self.tolerance = tolerance
        self.scan = None
        self._next = 0

    @classmethod
    def from_params(cls, name: str, params: dict, context) -> "RecordedCamera":
        p = dict(params)
        return cls(name, context.resolve(p.pop("scan")), context, **p)

    def on_configure(self) -> None:
        from ..scanfile import read_scan

        try:
            self.scan = read_scan(self.scan_dir)
        except ConfigError as e:
            first = str(e).strip().splitlines()[0] if str(e).strip() else f"{self.scan_dir}: unreadable scan"
            raise DeviceUnavailable(self.name, f"cannot play back the scan: {first}") from None
        self._next = 0

    def on_shutdown(self) -> None:
        self.scan = None

    @property
    def depth_intrinsics(self) -> Intrinsics:
        self._require_scan()
        return self.scan.depth_frames[0].intrinsics

    @property
    def color_intrinsics(self) -> Intrinsics:
        self._require_scan()
        return self.scan.color_intrinsics

    def _require_scan(self) -> None:
        if self.scan is None:
            raise CommandRefused(self.name, f"no scan loaded: device is {self.state.value}, configure it first")

    def frame_index(self, mount: tuple[float, float]) -> int:
        """Which recorded frame answers a capture at ``mount`` (see the module docstring)."""
        frames = self.scan.depth_frames
        recorded = [f.mount for f in frames]
        if self.select == "order" or any(m is None for m in recorded):
            i = self._next % len(frames)
            self._next += 1
            return i
        d = np.hypot(*(np.asarray(recorded, float) - np.asarray(mount, float)).T)
        i = int(np.argmin(d))
        if self.tolerance is not None and d[i] > self.tolerance:
            raise CommandRefused(self.name, f"no recorded frame within {self.tolerance:.3f} rad of mount "
                                            f"({mount[0]:.3f}, {mount[1]:.3f}); nearest is {d[i]:.3f} rad away")
        return i

    def capture_depth(self, mount: tuple[float, float]) -> DepthFrame:
        self.require_active("capture depth")
        f = self.scan.depth_frames[self.frame_index(mount)]
        return DepthFrame(f.depth.copy(), f.intrinsics, f.T_table_camera.copy(), self.clock.now(), f.mount)

    def capture_color(self, mount: tuple[float, float] = (0.0, 0.0)) -> ColorFrame:
        self.require_active("capture colour")
        on = lamp_state(self.context)
        K = self.scan.color_intrinsics
        image = np.zeros((K.height, K.width), np.float32)
        for light, lit in zip(self.scan.lights, on):
            if lit:
                image += light.image
        return ColorFrame(_u16(image), K, self.scan.T_table_color.copy(), self.clock.now(), on)

    def reference_color(self, light: int) -> ColorFrame:
        """The recorded bare table under ``light`` alone."""
        self.require_active("reference image")
        if light not in (1, 2):
            raise CommandRefused(self.name, f"no light {light}; lights are 1 and 2")
        lit = (light == 1, light == 2)
        return ColorFrame(_u16(self.scan.lights[light - 1].reference), self.scan.color_intrinsics,
                          self.scan.T_table_color.copy(), self.clock.now(), lit)


def _u16(image: np.ndarray) -> np.ndarray:
    return np.rint(np.clip(image, 0.0, 1.0) * 65535.0).astype(np.uint16)


class RecordedLights(Lights):
    """Two lamps with no hardware: they switch and read back, for rigs that play a recorded scan.

    Publishes its state as :data:`drivers.cameras.LAMP_STATE_KEY` so the
    recorded camera serves the image of the lamp that is on.
    """

    PARAMS = {"type": "object", "additionalProperties": False, "properties": {}}

    def __init__(self, name: str, context) -> None:
        super().__init__(name, context.clock)
        self._on = [False] * self.count
        context.shared[LAMP_STATE_KEY] = lambda: tuple(self._on)

    @classmethod
    def from_params(cls, name: str, params: dict, context) -> "RecordedLights":
        return cls(name, context)

    def on_activate(self) -> None:
        self._on = [False] * self.count

    def on_deactivate(self) -> None:
        self._on = [False] * self.count

    def set(self, light: int, on: bool) -> None:
        self.require_active("set light")
        if light not in range(1, self.count + 1):
            raise CommandRefused(self.name, f"no light {light}; lights are 1..{self.count}")
        self._on[light - 1] = bool(on)

    def states(self) -> tuple[bool, bool]:
        self.require_active("read lights")
        return tuple(self._on)
