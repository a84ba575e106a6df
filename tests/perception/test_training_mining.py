"""Hard-example mining: the cells a fitted model gets wrong on its own training scan are added to the samples."""

import numpy as np

from perception.classifier import PixelClassifier, features_at
from perception.scan import load_scan
from perception.training import label_from_image, load_label_png, mined_from_scan, prepare


def _setup(scan_master):
    scan = load_scan(scan_master)
    hm, disc, cloth, fm = prepare(scan)
    label = label_from_image(load_label_png(scan_master / "label.png", scan.image_shape), hm, scan)
    return hm, disc, cloth, fm, label


def _S(model, fm, r, c):
    return model.probability(features_at(fm, r, c, model.sift_size, model.use_sift, model.use_shading,
                                         model.sift_octave, model.sift_source, model.use_height, model.extra_sift))


def test_mined_cells_are_the_models_mistakes(scan_master):
    hm, disc, cloth, fm, label = _setup(scan_master)
    model = PixelClassifier.load()
    cand = fm.ridge >= model.candidate_threshold
    # a strict level: some wrinkle cells are "missed"; every mined positive is a labelled candidate on the cloth
    # scoring below it, the cap holds, the features are those of the cells
    pr, pc = np.nonzero(label & cloth & disc.valid & cand)
    missed = int((_S(model, fm, pr, pc) < 0.99).sum())
    assert missed > 20
    m = mined_from_scan(model, label, hm, disc, cloth, fm, np.random.default_rng(1), n_mine=20, level=0.99,
                        n_mine_false=0)
    assert m is not None and len(m.y) == 20 and m.y.all() and len(m.ridge_pos) == 0
    assert (label & cloth & disc.valid & cand)[m.rows, m.cols].all()
    assert (_S(model, fm, m.rows, m.cols) < 0.99).all()
    assert np.allclose(m.X, features_at(fm, m.rows, m.cols, model.sift_size, sift_source=model.sift_source,
                                        extra_sift=model.extra_sift))
    # a lax level: most candidates away from the wrinkles are "false"; none of them is near a label
    m = mined_from_scan(model, label, hm, disc, cloth, fm, np.random.default_rng(1), n_mine=0, level=0.01,
                        n_mine_false=30)
    assert m is not None and len(m.y) == 30 and not m.y.any()
    assert (_S(model, fm, m.rows, m.cols) >= 0.01).all() and cand[m.rows, m.cols].all()
    rr, cc = np.nonzero(label)
    d = np.min(np.hypot(rr[None, :] - m.rows[:, None], cc[None, :] - m.cols[:, None]), axis=1) * hm.cell
    assert d.min() > 0.005


def test_no_mining_leaves_the_training_as_it_was(scan_master, monkeypatch):
    import perception.training as T

    calls = []
    monkeypatch.setattr(T, "mined_from_scan", lambda *a, **k: calls.append(1))
    model, summary = T.train_on_scans([scan_master], [None], n_components=50)
    assert calls == [] and summary["mined"] == []
