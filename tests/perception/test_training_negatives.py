"""Known negatives in training: cells along what the iron left of a wrinkle are sampled as not-wrinkle."""

import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from perception.fusion import HeightMap
from perception.scan import load_scan
from perception.training import label_from_image, label_from_segments, load_label_png, prepare, samples_from_scan

ROOT = Path(__file__).resolve().parents[2]


def test_negatives_are_drawn_along_the_lines_after_the_usual_draws(scan_master):
    scan = load_scan(scan_master)
    hm, disc, cloth, fm = prepare(scan)
    label = label_from_image(load_label_png(scan_master / "label.png", scan.image_shape), hm, scan)
    line = label_from_segments([((0.0, -0.15), (0.15, -0.15), 0.002)], hm)  # flat cloth, away from the wrinkles
    assert line.sum() > 100 and not (line & label).any()
    plain = samples_from_scan(scan, label, hm, disc, cloth, fm, np.random.default_rng(3))
    more = samples_from_scan(scan, label, hm, disc, cloth, fm, np.random.default_rng(3), negative_cells=line,
                             n_negative=80)
    n = len(plain.y)
    # the draws of a scan without negatives are unchanged; then n_negative cells on the line, all negative
    assert np.array_equal(more.rows[:n], plain.rows) and np.array_equal(more.cols[:n], plain.cols)
    assert np.array_equal(more.X[:n], plain.X)
    extra_r, extra_c = more.rows[n:], more.cols[n:]
    assert len(extra_r) == 80 and not more.y[n:].any()
    assert line[extra_r, extra_c].all()
    assert len(set(zip(extra_r.tolist(), extra_c.tolist()))) == 80  # without replacement


def test_a_segment_may_carry_its_own_halfwidth():
    hm = HeightMap(np.zeros((200, 200)), np.ones((200, 200), bool), (-0.15, -0.15), 0.0015)
    narrow = label_from_segments([((-0.1, 0.0), (0.1, 0.0))], hm)  # the default 2 mm
    wide = label_from_segments([((-0.1, 0.0), (0.1, 0.0), 0.005)], hm)
    assert narrow.sum() > 0 and (narrow & ~wide).sum() == 0
    assert 2.0 < wide.sum() / narrow.sum() <= 3.0  # +-5 mm against +-2 mm: 6 rows of 1.5 mm cells against 2


def _bench(name, monkeypatch):
    spec = importlib.util.spec_from_file_location("_project", ROOT / "bench/_project.py")
    project = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(project)
    monkeypatch.setitem(sys.modules, "_project", project)
    return project.sibling(name)


def test_the_negatives_of_a_scene_are_its_wrinkles_below_the_labels_limit(tmp_path, monkeypatch):
    tc = _bench("train_classifier", monkeypatch)
    wrinkles = [
        {"p0": [0, 0], "p1": [0.1, 0], "polyline": [[0, 0], [0.05, 0.01], [0.1, 0]], "width": 0.009,
         "max_height": 0.0003, "on_bump": False},  # what the iron left: two segments, half-width 3 mm
        {"p0": [0, 0.1], "p1": [0.1, 0.1], "width": 0.004, "max_height": 0.0004, "on_bump": False},  # 2 mm
        {"p0": [0, 0.2], "p1": [0.1, 0.2], "width": 0.006, "max_height": 0.002, "on_bump": False},  # a wrinkle
        {"p0": [0, 0.3], "p1": [0.1, 0.3], "width": 0.006, "max_height": 0.0003, "on_bump": True},  # a fold
    ]
    (tmp_path / "truth.json").write_text(json.dumps({"wrinkles": wrinkles}))
    neg = tc.negatives_of(tmp_path)
    assert [(a, b) for a, b, _ in neg] == [((0, 0), (0.05, 0.01)), ((0.05, 0.01), (0.1, 0)), ((0, 0.1), (0.1, 0.1))]
    assert [hw for _, _, hw in neg] == pytest.approx([0.003, 0.003, 0.002])
    (tmp_path / "truth.json").write_text(json.dumps({"wrinkles": wrinkles[2:]}))
    assert tc.negatives_of(tmp_path) == []


def test_faint_positives_are_more_labelled_cells_drawn_after_the_usual_draws(scan_master):
    scan = load_scan(scan_master)
    hm, disc, cloth, fm = prepare(scan)
    label = label_from_image(load_label_png(scan_master / "label.png", scan.image_shape), hm, scan)
    everywhere = np.ones(hm.shape, bool)  # every labelled cell is "faint": the draws stay on the label
    plain = samples_from_scan(scan, label, hm, disc, cloth, fm, np.random.default_rng(3))
    more = samples_from_scan(scan, label, hm, disc, cloth, fm, np.random.default_rng(3), positive_cells=everywhere,
                             n_positive=50)
    n = len(plain.y)
    assert np.array_equal(more.rows[:n], plain.rows) and np.array_equal(more.y[:n], plain.y)
    assert np.array_equal(more.ridge_pos, plain.ridge_pos)  # the candidate threshold is the usual positives'
    assert len(more.y) == n + 50 and more.y[n:].all()
    assert (label & cloth)[more.rows[n:], more.cols[n:]].all()
    off = samples_from_scan(scan, label, hm, disc, cloth, fm, np.random.default_rng(3), positive_cells=~label,
                            n_positive=50)
    assert len(off.y) == n  # nothing drawn off the label


def test_the_faint_wrinkles_of_a_scene(tmp_path, monkeypatch):
    tc = _bench("train_classifier", monkeypatch)
    wrinkles = [
        {"p0": [0, 0], "p1": [0.1, 0], "width": 0.009, "max_height": 0.0012, "on_bump": False},  # faint
        {"p0": [0, 0.1], "p1": [0.1, 0.1], "width": 0.004, "height": 0.0014, "on_bump": False},  # faint (alt)
        {"p0": [0, 0.2], "p1": [0.1, 0.2], "width": 0.006, "max_height": 0.003, "on_bump": False},  # high
        {"p0": [0, 0.3], "p1": [0.1, 0.3], "width": 0.006, "max_height": 0.0012, "on_bump": True},  # a fold
        {"p0": [0, 0.4], "p1": [0.1, 0.4], "width": 0.006, "max_height": 0.0003, "on_bump": False},  # a residual
    ]
    (tmp_path / "truth.json").write_text(json.dumps({"wrinkles": wrinkles}))
    faint = tc.faint_of(tmp_path, 0.0016)
    assert [(a, b) for a, b, _ in faint] == [((0, 0), (0.1, 0)), ((0, 0.1), (0.1, 0.1))]
    assert [hw for _, _, hw in faint] == pytest.approx([0.003, 0.002])
