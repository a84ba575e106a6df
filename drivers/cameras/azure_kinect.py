"""A Kinect-family RGB-D camera on the mount through Open3D's ``AzureKinectSensor`` (driver type ``azure_kinect``).

Open3D loads the Azure Kinect SDK (``libk4a.so``) only when the sensor is
first used, and without it the C++ side terminates the whole process, which
Python cannot catch (../shared/environment.md). So ``configure`` first loads
the library itself with ``ctypes`` (an OSError there is catchable) and fails
with a one-line DeviceUnavailable saying what to install; only then does it
touch ``open3d.io.AzureKinectSensor`` and connect to device ``device``.

Frames: depth is aligned to the colour camera by the SDK
(``enable_align_depth_to_color``), so one set of intrinsics (the colour
camera's calibration, given in ``intrinsics``: Open3D does not expose the
SDK's) serves both, and the depth pose is the colour camera's pose from the
mount model (``mount_model``, see :class:`drivers.mount_model.MountModel`)
at the angles the caller measured. A frame that does not come within
``frame_timeout`` seconds (wall clock: the camera streams in real time) is a
DeviceTimeout. Colour images are returned as 8-bit BGR with the lamp state
of the rig's lights driver (:data:`drivers.cameras.LAMP_STATE_KEY`).
``references`` (two image files, light 1 then light 2, recorded of the bare
table at calibration) answer :meth:`reference_color`.
"""

from __future__ import annotations

import ctypes
import time

import numpy as np

from ..base import Camera, ColorFrame, DepthFrame, Intrinsics
from ..errors import CommandRefused, DeviceTimeout, DeviceUnavailable
from ..mount_model import MountModel
from . import lamp_state

SDK_LIBRARY = "libk4a.so"
INSTALL_HINT = ("install the Azure Kinect Sensor SDK (Debian/Ubuntu: packages libk4a1.4 and k4a-tools from "
                "packages.microsoft.com) so that libk4a.so is on the library path, or set sdk_library")

_NUMBER = {"type": "number"}
_INTRINSICS = {
    "type": "object", "additionalProperties": False,
    "required": ["width", "height", "fx", "fy", "cx", "cy"],
    "properties": {"width": {"type": "integer", "minimum": 1}, "height": {"type": "integer", "minimum": 1},
                   "fx": {"type": "number", "exclusiveMinimum": 0}, "fy": {"type": "number", "exclusiveMinimum": 0},
                   "cx": _NUMBER, "cy": _NUMBER},
}
_VEC3 = {"type": "array", "items": _NUMBER, "minItems": 3, "maxItems": 3}


def load_sdk(library: str = SDK_LIBRARY) -> None:
    """Load the SDK with ctypes; DeviceUnavailable-ready message (ValueError) if it cannot be loaded."""
    try:
        ctypes.CDLL(library)
    except OSError as e:
        raise ValueError(f"{library} cannot be loaded ({str(e).splitlines()[0]})") from None


class AzureKinectCamera(Camera):
    PARAMS = {
        "type": "object",
        "additionalProperties": False,
        "required": ["intrinsics"],
        "properties": {
            "device": {"type": "integer", "minimum": 0},
            "intrinsics": _INTRINSICS,
            "sdk_library": {"type": "string", "minLength": 1},
            "frame_timeout": {"type": "number", "exclusiveMinimum": 0, "maximum": 5},
            "sensor_config": {"type": "object", "additionalProperties": {"type": "string"}},
            "references": {"type": "array", "items": {"type": "string", "minLength": 1}, "minItems": 2,
                           "maxItems": 2},
            "mount_model": {
                "type": "object", "additionalProperties": False,
                "properties": {"pivot": _VEC3, "pivot_to_camera": _NUMBER, "camera_rpy": _VEC3,
                               "depth_to_color": _VEC3},
            },
        },
    }

    #: Open3D AzureKinectSensorConfig keys used unless ``sensor_config`` overrides them
    DEFAULT_SENSOR_CONFIG = {
        "color_format": "K4A_IMAGE_FORMAT_COLOR_MJPG",
        "color_resolution": "K4A_COLOR_RESOLUTION_720P",
        "depth_mode": "K4A_DEPTH_MODE_NFOV_UNBINNED",
        "camera_fps": "K4A_FRAMES_PER_SECOND_30",
        "synchronized_images_only": "true",
    }

    def __init__(self, name: str, intrinsics: Intrinsics, context, *, device: int = 0,
                 sdk_library: str = SDK_LIBRARY, frame_timeout: float = 1.0, sensor_config: dict | None = None,
                 mount_model: MountModel | None = None, references: list | None = None) -> None:
        super().__init__(name, context.clock)
        self.context = context
        self.intrinsics = intrinsics
        self.device_index = device
        self.sdk_library = sdk_library
        self.frame_timeout = frame_timeout
        self.sensor_config = {**self.DEFAULT_SENSOR_CONFIG, **(sensor_config or {})}
        self.mount_model = mount_model or MountModel()
        self.references = [context.resolve(r) for r in references] if references else None
        self._reference_images: list[np.ndarray] | None = None
        self.sensor = None

    @classmethod
    def from_params(cls, name: str, params: dict, context) -> "AzureKinectCamera":
        p = dict(params)
        K = Intrinsics(**p.pop("intrinsics"))
        model = MountModel.from_params(p.pop("mount_model", None))
        return cls(name, K, context, mount_model=model, **p)

    def on_configure(self) -> None:
        if self.references:
            self._reference_images = [self._load_reference(p) for p in self.references]
        try:
            load_sdk(self.sdk_library)
        except ValueError as e:
            raise DeviceUnavailable(self.name, f"Azure Kinect SDK missing: {e}; {INSTALL_HINT}") from None
        import open3d as o3d  # only now: the sensor class needs the SDK loaded

        sensor = o3d.io.AzureKinectSensor(o3d.io.AzureKinectSensorConfig(self.sensor_config))
        if not sensor.connect(self.device_index):
            raise DeviceUnavailable(self.name, f"no Azure Kinect at device index {self.device_index}: "
                                               "check the USB 3 cable and power, and `k4aviewer`")
        self.sensor = sensor

    def _load_reference(self, path) -> np.ndarray:
        import cv2

        image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if image is None:
            raise DeviceUnavailable(self.name, f"{path}: reference image missing or unreadable")
        return self._check_size(image, f"reference {path.name}")

    def reference_color(self, light: int) -> ColorFrame:
        """The bare-table image under ``light`` from ``references`` (recorded at calibration)."""
        self.require_active("reference image")
        if not self._reference_images:
            return super().reference_color(light)
        if light not in (1, 2):
            raise CommandRefused(self.name, f"no light {light}; lights are 1 and 2")
        return ColorFrame(self._reference_images[light - 1], self.intrinsics, self.mount_model.T_table_color(),
                          self.clock.now(), (light == 1, light == 2))

    def on_shutdown(self) -> None:
        if self.sensor is not None:
            self.sensor.disconnect()
            self.sensor = None

    def on_error(self) -> bool:
        self.on_shutdown()
        return True

    @property
    def depth_intrinsics(self) -> Intrinsics:
        return self.intrinsics

    @property
    def color_intrinsics(self) -> Intrinsics:
        return self.intrinsics

    def _frame(self):
        deadline = time.monotonic() + self.frame_timeout
        while time.monotonic() < deadline:
            rgbd = self.sensor.capture_frame(True)
            if rgbd is not None:
                return rgbd
        raise DeviceTimeout(self.name, f"no frame within {self.frame_timeout:.1f} s")

    def _check_size(self, image: np.ndarray, what: str) -> np.ndarray:
        K = self.intrinsics
        if image.shape[:2] != (K.height, K.width):
            raise CommandRefused(self.name, f"{what} frame is {image.shape[1]}x{image.shape[0]}, the intrinsics "
                                            f"say {K.width}x{K.height}: fix intrinsics or color_resolution")
        return image

    def capture_depth(self, mount: tuple[float, float]) -> DepthFrame:
        self.require_active("capture depth")
        rgbd = self._frame()
        depth_mm = self._check_size(np.asarray(rgbd.depth), "depth")
        depth = depth_mm.astype(np.float32) / np.float32(1000.0)  # the SDK's depth is in millimetres
        T = self.mount_model.T_table_color(*mount)  # aligned to colour: the colour camera's pose
        return DepthFrame(depth, self.intrinsics, T, self.clock.now(), (float(mount[0]), float(mount[1])))

    def capture_color(self, mount: tuple[float, float] = (0.0, 0.0)) -> ColorFrame:
        self.require_active("capture colour")
        rgbd = self._frame()
        rgb = self._check_size(np.asarray(rgbd.color), "colour")
        bgr = np.ascontiguousarray(rgb[..., ::-1]) if rgb.ndim == 3 else rgb
        return ColorFrame(bgr, self.intrinsics, self.mount_model.T_table_color(*mount), self.clock.now(),
                          lamp_state(self.context))
