"""``ironing train-classifier``: trains a loadable model from a labelled scan; bad labels are one-line errors."""

import json

import cv2
import numpy as np
import pytest

from executive.cli import main
from perception import AnalysisConfig, analyze, load_scan
from perception.classifier import PixelClassifier


def test_train_from_a_labelled_scan(scan_master, tmp_path, capsys):
    out = tmp_path / "m.model"  # any name: written as given, no ".npz" appended
    assert main(["train-classifier", "--scans", str(scan_master), "--out", str(out)]) == 0  # the scan's label.png
    cap = capsys.readouterr()
    info = json.loads(cap.out)
    assert info["positives"] > 100 and info["model"] == str(out)
    assert f"[1/1] {scan_master}:" in cap.err and "on wrinkles" in cap.err  # progress on stderr
    model = PixelClassifier.load(out)
    # a model trained on this scan scores its wrinkles above threshold when used through the config
    a = analyze(load_scan(scan_master), AnalysisConfig(model=str(out)))
    assert sum(w.probability >= 0.5 for w in a.wrinkles) >= 2
    assert model.candidate_threshold > 0


def test_label_problems_are_one_line_errors(scan_master, scan_copy, tmp_path, capsys):
    out = str(tmp_path / "x.npz")
    assert main(["train-classifier", "--scans", str(scan_master), "--labels", str(tmp_path), "--out", out]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and str(tmp_path) in err and "no label" in err
    small = tmp_path / "small.png"
    cv2.imwrite(str(small), np.zeros((10, 10), np.uint8))
    assert main(["train-classifier", "--scans", str(scan_master), "--labels", str(small), "--out", out]) == 2
    assert "10x10" in capsys.readouterr().err
    empty = tmp_path / "empty.png"
    cv2.imwrite(str(empty), np.zeros((480, 640), np.uint8))
    assert main(["train-classifier", "--scans", str(scan_master), "--labels", str(empty), "--out", out]) == 2
    assert "labelled wrinkle pixels" in capsys.readouterr().err
    (scan_copy / "label.png").unlink()
    assert main(["train-classifier", "--scans", str(scan_copy), "--out", out]) == 2  # no label.png there
    err = capsys.readouterr().err
    assert str(scan_copy) in err and "label.png" in err


@pytest.mark.parametrize("where", ["dir", "missing_parent"])
def test_an_output_that_cannot_be_written_is_refused_before_training(scan_master, tmp_path, capsys, where):
    out = tmp_path if where == "dir" else tmp_path / "no" / "m.npz"
    assert main(["train-classifier", "--scans", str(scan_master), "--out", str(out)]) == 2
    cap = capsys.readouterr()
    assert str(out) in cap.err and "[1/1]" not in cap.err  # refused before the first scan


def test_out_is_required(capsys):
    with pytest.raises(SystemExit):
        main(["train-classifier", "--scans", "x"])
    assert "--out" in capsys.readouterr().err
