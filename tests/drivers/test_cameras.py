"""Recorded-scan playback and the Kinect driver's missing-SDK path."""

from __future__ import annotations

import subprocess
import sys
import time

import cv2
import numpy as np
import pytest
import yaml

from drivers.base import DepthFrame, Intrinsics
from drivers.cameras import LAMP_STATE_KEY
from drivers.cameras.azure_kinect import AzureKinectCamera
from drivers.cameras.recorded import RecordedCamera, RecordedLights
from drivers.errors import CommandRefused, DeviceUnavailable
from drivers.mount_model import MountModel
from drivers.scanfile import write_scan

K_DEPTH = Intrinsics(32, 24, 30.0, 30.0, 15.5, 11.5)
K_COLOR = Intrinsics(40, 30, 35.0, 35.0, 19.5, 14.5)
ANGLES = [(0.0, 0.1), (0.1, 0.0), (0.0, -0.1), (-0.1, 0.0)]


@pytest.fixture
def scan_dir(tmp_path, rng):
    model = MountModel()
    frames = [DepthFrame(np.full((24, 32), 0.80 + 0.01 * i, np.float32), K_DEPTH, model.T_table_depth(*a), i, a)
              for i, a in enumerate(ANGLES)]
    lights = [(np.full((30, 40), 0.6, np.float32), np.full((30, 40), 0.5, np.float32), (1.0, 0.0, 0.8)),
              (np.full((30, 40), 0.3, np.float32), np.full((30, 40), 0.2, np.float32), None)]
    write_scan(tmp_path / "scan", depth_frames=frames, color_intrinsics=K_COLOR, T_table_color=model.T_table_color(),
               lights=lights, work_area=((-0.3, -0.25), (0.3, 0.25)))
    return tmp_path / "scan"


def _camera(context, scan, **params):
    cam = RecordedCamera.from_params("camera", {"scan": str(scan), **params}, context)
    cam.bring_up()
    return cam


def test_depth_comes_from_the_nearest_recorded_mount_pose(context, scan_dir):
    cam = _camera(context, scan_dir)
    frame = cam.capture_depth((0.09, 0.02))
    assert frame.mount == pytest.approx((0.1, 0.0))
    assert float(frame.depth[0, 0]) == pytest.approx(0.81, abs=1e-3)
    assert np.allclose(frame.T_table_camera, MountModel().T_table_depth(0.1, 0.0))
    assert cam.depth_intrinsics == K_DEPTH and cam.color_intrinsics == K_COLOR


def test_order_selection_cycles_through_the_frames(context, scan_dir):
    cam = _camera(context, scan_dir, select="order")
    got = [cam.capture_depth((0.0, 0.0)).mount for _ in range(5)]
    assert got == [*ANGLES, ANGLES[0]]


def test_a_pose_far_from_every_recording_is_refused_with_a_tolerance(context, scan_dir):
    cam = _camera(context, scan_dir, tolerance=0.02)
    with pytest.raises(CommandRefused, match=r"camera: no recorded frame within 0.020 rad of mount \(0.300, 0.300\)"):
        cam.capture_depth((0.3, 0.3))


def test_colour_follows_the_lamps_of_the_rig(context, scan_dir):
    lights = RecordedLights.from_params("lights", {}, context)
    lights.bring_up()
    cam = _camera(context, scan_dir)
    assert cam.capture_color().image.max() == 0  # both off: dark
    lights.only(1)
    frame = cam.capture_color()
    assert frame.lights == (True, False)
    assert frame.image.dtype == np.uint16 and abs(int(frame.image[0, 0]) - 0.6 * 65535) <= 2
    lights.only(2)
    assert abs(int(cam.capture_color().image[0, 0]) - 0.3 * 65535) <= 2
    lights.set(1, True)
    assert abs(int(cam.capture_color().image[0, 0]) - 0.9 * 65535) <= 2
    reference = cam.reference_color(2)
    assert reference.lights == (False, True) and abs(int(reference.image[0, 0]) - 0.2 * 65535) <= 2
    with pytest.raises(CommandRefused, match="no light 3"):
        cam.reference_color(3)


def test_a_scan_from_another_writer_plays_back(context, tmp_path):
    """8-bit BGR light images, no mount angles: frames come in order, colour is converted to gray."""
    root = tmp_path / "other"
    (root / "d").mkdir(parents=True)
    cv2.imwrite(str(root / "d" / "a.png"), np.full((24, 32), 900, np.uint16))
    for name, value in (("l1.png", 200), ("r1.png", 100), ("l2.png", 50), ("r2.png", 25)):
        cv2.imwrite(str(root / name), np.full((30, 40, 3), value, np.uint8))
    doc = {"format": "ironing-scan/1",  # two lists, not one twice: YAML would write an alias (refused)
           "depth_camera": {"intrinsics": K_DEPTH.as_dict(), "depth_scale": 1000.0,
                            "frames": [{"image": "d/a.png", "T_table_camera": np.eye(4).tolist()}]},
           "color_camera": {"intrinsics": K_COLOR.as_dict(), "T_table_camera": np.eye(4).tolist(),
                            "lights": [{"image": "l1.png", "reference": "r1.png"},
                                       {"image": "l2.png", "reference": "r2.png"}]},
           "work_area": {"min": [-0.2, -0.2], "max": [0.2, 0.2]}}
    (root / "scan.yaml").write_text(yaml.safe_dump(doc))
    context.shared[LAMP_STATE_KEY] = lambda: (True, False)
    cam = _camera(context, root)
    assert float(cam.capture_depth((0.5, 0.5)).depth[3, 3]) == pytest.approx(0.9)
    assert cam.capture_color().image[0, 0] == round(200 / 255 * 65535)


def test_a_broken_scan_fails_configure_naming_file_and_line(context, scan_dir):
    text = (scan_dir / "scan.yaml").read_text().replace("depth_scale: 1000.0", "depth_scale: -1")
    (scan_dir / "scan.yaml").write_text(text)
    cam = RecordedCamera.from_params("camera", {"scan": str(scan_dir)}, context)
    with pytest.raises(DeviceUnavailable, match=r"camera: cannot play back the scan: .*scan.yaml:\d+:\d+: "
                                                r"depth_camera.depth_scale"):
        cam.bring_up()
    missing = RecordedCamera.from_params("camera", {"scan": str(scan_dir / "nope")}, context)
    with pytest.raises(DeviceUnavailable, match="no such file"):
        missing.bring_up()


def test_kinect_without_its_sdk_fails_at_configure_with_what_to_install(context):
    params = {"intrinsics": K_COLOR.as_dict(), "sdk_library": "/nonexistent/libk4a.so"}
    cam = AzureKinectCamera.from_params("camera", params, context)
    t0 = time.monotonic()
    with pytest.raises(DeviceUnavailable, match=r"^camera: Azure Kinect SDK missing: /nonexistent/libk4a.so cannot "
                                                r"be loaded .*install the Azure Kinect Sensor SDK"):
        cam.bring_up()
    assert time.monotonic() - t0 < 5.0
    assert "\n" not in str(cam.last_error)


def test_kinect_default_library_check_does_not_abort_the_process():
    """Where libk4a is absent (here), configure must raise, not let Open3D terminate the interpreter."""
    code = ("from drivers.cameras.azure_kinect import AzureKinectCamera\n"
            "from drivers.registry import DriverContext\nfrom drivers.clock import SimClock\n"
            "from drivers.errors import DeviceUnavailable\n"
            "c = AzureKinectCamera.from_params('camera', {'intrinsics': {'width': 4, 'height': 3, 'fx': 1.0,"
            " 'fy': 1.0, 'cx': 1.5, 'cy': 1.0}}, DriverContext(clock=SimClock()))\n"
            "try:\n    c.bring_up()\nexcept DeviceUnavailable as e:\n    print('UNAVAILABLE', e)\n")
    import ctypes.util

    if ctypes.util.find_library("k4a"):
        pytest.skip("the Azure Kinect SDK is installed on this machine")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("UNAVAILABLE camera: Azure Kinect SDK missing: libk4a.so cannot be loaded")
