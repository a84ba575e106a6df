"""``ironing sim render`` writes label.png: the wrinkle pixels of the light images, where the scan's own
camera model projects the true wrinkles."""

import json

import cv2
import numpy as np
import yaml

from executive.cli import main


def _project(K, T_table_camera, pts):
    T = np.linalg.inv(np.asarray(T_table_camera))
    p = np.c_[pts, np.full(len(pts), 0.0015), np.ones(len(pts))] @ T.T  # on the cloth (1 mm) plus the ridge
    return np.c_[K["fx"] * p[:, 0] / p[:, 2] + K["cx"], K["fy"] * p[:, 1] / p[:, 2] + K["cy"]]


def test_sim_render_writes_the_label_the_trainer_reads(tmp_path, capsys):
    sc = tmp_path / "s.yaml"
    sc.write_text(yaml.safe_dump({
        "format": "ironing-scenario/1", "seed": 3,
        "cloth": {"size": [0.5, 0.4], "albedo": {"base": 0.6, "texture": "stripes", "contrast": 0.2}},
        "wrinkles": [{"p0": [-0.15, -0.10], "p1": [0.10, 0.05], "height": 0.003, "width": 0.006},
                     {"p0": [0.05, 0.12], "p1": [0.18, 0.10], "height": 0.0003, "width": 0.006}]}))
    out = tmp_path / "scan"
    assert main(["sim", "render", str(sc), "--out", str(out), "--frames", "1"]) == 0
    capsys.readouterr()
    label = cv2.imread(str(out / "label.png"), cv2.IMREAD_UNCHANGED)
    doc = yaml.safe_load((out / "scan.yaml").read_text())["color_camera"]
    assert label.dtype == np.uint8 and label.shape == (doc["intrinsics"]["height"], doc["intrinsics"]["width"])
    assert set(np.unique(label)) == {0, 255}
    truth = json.loads((out / "truth.json").read_text())["wrinkles"]
    line = _project(doc["intrinsics"], doc["T_table_camera"], np.array([truth[0]["p0"], truth[0]["p1"]]))
    v, u = np.nonzero(label)
    d = line[1] - line[0]
    rel = np.c_[u, v] - line[0]
    across = np.abs(rel[:, 0] * d[1] - rel[:, 1] * d[0]) / np.linalg.norm(d)
    along = rel @ d / (d @ d)
    # every labelled pixel lies on the first wrinkle's core (2 mm is about 1.5 px here): the 0.3 mm one stands
    # below the label's 0.5 mm and is flat cloth; the core is a band, not a line, and spans the whole wrinkle
    assert across.max() < 3.0 and len(u) > 1.6 * np.linalg.norm(d)
    assert along.min() > 0.0 and along.max() < 1.0 and np.ptp(along) > 0.9  # ends trimmed
