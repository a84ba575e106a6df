"""Bad scans give one-line errors naming the file, through load_scan and through ``ironing analyze`` (exit 2)."""

import cv2
import numpy as np
import pytest
import yaml

from executive.cli import main
from perception.errors import ScanError
from perception.scan import load_scan


def _expect(scan_dir, fragment, capsys):
    with pytest.raises(ScanError) as e:
        load_scan(scan_dir)
    msg = str(e.value)
    assert "\n" not in msg and fragment in msg
    assert main(["analyze", str(scan_dir)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == msg
    return msg


def test_missing_light_image(scan_copy, capsys):
    (scan_copy / "light2.png").unlink()
    assert "light2.png" in _expect(scan_copy, "missing light image", capsys)


def test_missing_scan_yaml(scan_copy, capsys):
    (scan_copy / "scan.yaml").unlink()
    _expect(scan_copy, "scan.yaml: missing", capsys)


def test_wrong_image_size(scan_copy, capsys):
    img = cv2.imread(str(scan_copy / "ref1.png"), cv2.IMREAD_UNCHANGED)
    cv2.imwrite(str(scan_copy / "ref1.png"), img[:240, :320])
    assert "ref1.png" in _expect(scan_copy, "320x240", capsys)


def test_truncated_png(scan_copy, capsys):
    data = (scan_copy / "light1.png").read_bytes()
    (scan_copy / "light1.png").write_bytes(data[: len(data) // 3])
    assert "light1.png" in _expect(scan_copy, "truncated light image", capsys)


def test_all_zero_depth(scan_copy, capsys):
    cv2.imwrite(str(scan_copy / "depth/002.png"), np.zeros((480, 640), np.uint16))
    assert "depth/002.png" in _expect(scan_copy, "all zero", capsys)


def test_saturated_light_image(scan_copy, capsys):
    img = cv2.imread(str(scan_copy / "light1.png"), cv2.IMREAD_UNCHANGED)
    full = np.iinfo(img.dtype).max
    cv2.imwrite(str(scan_copy / "light1.png"), np.full_like(img, full))
    assert "light1.png" in _expect(scan_copy, "saturated", capsys)


def test_bad_pose_names_the_line(scan_copy, capsys):
    doc = yaml.safe_load((scan_copy / "scan.yaml").read_text())
    doc["depth_camera"]["frames"][1]["T_table_camera"][0][0] = 3.0
    (scan_copy / "scan.yaml").write_text(yaml.safe_dump(doc, sort_keys=False))
    msg = _expect(scan_copy, "depth_camera.frames[1].T_table_camera: not a rigid transform", capsys)
    assert msg.split(":")[1].isdigit()  # file:line:col


def test_unreadable_yaml(scan_copy, capsys):
    (scan_copy / "scan.yaml").write_text("format: [unclosed\n")
    _expect(scan_copy, "invalid YAML", capsys)


def test_a_good_scan_loads_16bit_bgr_or_gray(scan_master):
    s = load_scan(scan_master)
    assert len(s.depth_frames) == 6 and len(s.lights) == 2
    assert s.lights[0].image.dtype == np.float32 and s.lights[0].image.ndim == 2
    assert 0 < s.lights[0].image.max() <= 1
