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


def test_training_scene_list_with_more(monkeypatch):
    """bench/train_classifier.py --more SOURCE/CLASS=N adds the next N training seeds of that class only."""
    import importlib.util
    import sys
    from pathlib import Path

    spec = importlib.util.spec_from_file_location("_project", Path(__file__).resolve().parents[2] / "bench/_project.py")
    project = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(project)  # puts the project root first on sys.path, as the bench scripts do
    monkeypatch.setitem(sys.modules, "_project", project)  # what the bench scripts import first
    tc, sc = project.sibling("train_classifier"), project.sibling("scenes")
    asked = []
    monkeypatch.setattr(sc, "train_scenes", lambda data, source, name, n: asked.append((source, name, n)) or [
        Path(f"{source}_{name}_{i}") for i in range(n)])
    more = tc.parse_more(["sim/striped=3", "alt/plaid=1", "sim/striped=1"])
    assert more == {("sim", "striped"): 4, ("alt", "plaid"): 1}
    dirs = tc.training_scenes(Path("/nonexistent"), 2, 1, more)
    counts = {(s, n): k for s, n, k in asked}
    assert counts[("sim", "striped")] == 5 and counts[("alt", "plaid")] == 2 and counts[("sim", "mixed")] == 2
    assert counts[("alt", "striped")] == 1 and counts[("sim", "plaid")] == 1
    assert len(dirs) == sum(counts.values()) == 2 * (2 + 8) + 4 + 1
    for bad in (["sim/stripes=2"], ["real/dark=1"], ["sim/dark"], ["sim/dark=x"]):
        with pytest.raises(SystemExit):
            tc.parse_more(bad)


def test_evaluation_scenes_until_enough_wrinkles(monkeypatch, tmp_path):
    """bench/scenes.py eval_scenes(..., min_wrinkles=W): the first n scenes, then the next seeds of the class
    until they hold W true permanent wrinkles (as bench/scoring.py counts them), never past the class's seeds."""
    import importlib.util
    import json
    import sys
    from pathlib import Path

    spec = importlib.util.spec_from_file_location("_project", Path(__file__).resolve().parents[2] / "bench/_project.py")
    project = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(project)
    monkeypatch.setitem(sys.modules, "_project", project)
    sc = project.sibling("scenes")
    per_seed = {i: i % 3 for i in range(1000)}  # true wrinkles of seed i: 0, 1, 2, 0, 1, 2, ...

    def fake_scene(source, seed, out, **kw):
        out.mkdir(parents=True, exist_ok=True)
        ws = [{"p0": [0, 0], "p1": [0.1, 0], "height": 0.002}] * per_seed[seed]
        ws += [{"p0": [0, 0], "p1": [0.1, 0], "height": 0.0003},  # too low to count
               {"p0": [0, 0], "p1": [0.1, 0], "height": 0.003, "on_bump": True}]  # a fold on a bump
        (out / "truth.json").write_text(json.dumps({"wrinkles": ws, "bumps": []}))
        return out

    monkeypatch.setattr(sc, "scene", fake_scene)
    plain = sc.eval_scenes(tmp_path, "sim", "dark", 2)
    assert [d.name for d in plain] == ["sim_dark_100", "sim_dark_101"]
    # dark seeds 100, 101, ...: 1, 2, 0, 1, 2 wrinkles -> 6 after five scenes
    assert len(sc.eval_scenes(tmp_path, "sim", "dark", 2, min_wrinkles=6)) == 5
    assert len(sc.eval_scenes(tmp_path, "sim", "dark", 7, min_wrinkles=6)) == 7  # n scenes at least
    assert len(sc.eval_scenes(tmp_path, "sim", "dark", 0, min_wrinkles=10 ** 6)) == sc.EVAL_SEEDS
    assert len(sc.eval_scenes(tmp_path, "alt", "mixed", 1, min_wrinkles=10 ** 6)) == 2 * sc.EVAL_SEEDS
