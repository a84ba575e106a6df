"""``ironing train-classifier``: trains a loadable model from a labelled scan; bad labels are one-line errors."""

import json

import cv2
import numpy as np

from executive.cli import main
from perception import AnalysisConfig, analyze, load_scan
from perception.classifier import PixelClassifier


def test_train_from_a_labelled_scan(scan_master, tmp_path, capsys):
    out = tmp_path / "m.npz"
    assert main(["train-classifier", "--scans", str(scan_master), "--labels", str(scan_master / "label.png"),
                 "--out", str(out)]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["positives"] > 100
    model = PixelClassifier.load(out)
    # a model trained on this scan scores its wrinkles above threshold when used through the config
    a = analyze(load_scan(scan_master), AnalysisConfig(model=str(out)))
    assert sum(w.probability >= 0.5 for w in a.wrinkles) >= 2
    assert model.candidate_threshold > 0


def test_label_problems_are_one_line_errors(scan_master, tmp_path, capsys):
    assert main(["train-classifier", "--scans", str(scan_master), "--labels", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and str(tmp_path) in err and "no label" in err
    small = tmp_path / "small.png"
    cv2.imwrite(str(small), np.zeros((10, 10), np.uint8))
    assert main(["train-classifier", "--scans", str(scan_master), "--labels", str(small)]) == 2
    assert "10x10" in capsys.readouterr().err
    empty = tmp_path / "empty.png"
    cv2.imwrite(str(empty), np.zeros((480, 640), np.uint8))
    assert main(["train-classifier", "--scans", str(scan_master), "--labels", str(empty),
                 "--out", str(tmp_path / "x.npz")]) == 2
    assert "labelled wrinkle pixels" in capsys.readouterr().err
