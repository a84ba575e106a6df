"""The classifier model: the shipped one loads, files round-trip, a bad file is a one-line ModelError."""

import numpy as np
import pytest

from perception.classifier import PixelClassifier, fit_platt
from perception.errors import ModelError


def test_shipped_model_loads_and_scores_in_unit_interval():
    m = PixelClassifier.load()
    X = np.random.default_rng(0).standard_normal((50, m.mean.shape[0])).astype(np.float32) * m.scale + m.mean
    p = m.probability(X)
    assert p.shape == (50,) and np.all((p > 0) & (p < 1))


def test_model_round_trip(tmp_path):
    m = PixelClassifier.load()
    m.save(tmp_path / "m.npz")
    m2 = PixelClassifier.load(tmp_path / "m.npz")
    X = np.random.default_rng(1).standard_normal((20, m.mean.shape[0])).astype(np.float32) * m.scale + m.mean
    assert np.allclose(m.probability(X), m2.probability(X))


def test_bad_model_file(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a model")
    with pytest.raises(ModelError) as e:
        PixelClassifier.load(bad)
    assert str(e.value).startswith(str(bad)) and "\n" not in str(e.value)
    with pytest.raises(ModelError, match="missing"):
        PixelClassifier.load(tmp_path / "none.npz")


def test_platt_sigmoid_is_increasing_in_the_decision_value():
    rng = np.random.default_rng(0)
    f = np.concatenate([rng.normal(-1, 0.5, 200), rng.normal(1, 0.5, 200)])
    y = np.r_[np.zeros(200), np.ones(200)]
    a, b = fit_platt(f, y)
    s = 1 / (1 + np.exp(a * np.array([-2.0, 0.0, 2.0]) + b))
    assert s[0] < 0.1 < s[1] < 0.9 < s[2]


def test_the_models_info_is_saved_as_json_and_kept_on_load(tmp_path):
    import json

    import numpy as np

    from perception.classifier import PixelClassifier

    model = PixelClassifier.load()
    model.info.update({"scans": 4, "f1": np.float32(0.5), "labels": ["a", "b"]})
    path = tmp_path / "m.npz"
    model.save(path)
    assert json.loads(str(np.load(path)["info"]))["labels"] == ["a", "b"]  # JSON, not a repr
    info = PixelClassifier.load(path).info
    assert info["scans"] == 4 and info["f1"] == 0.5 and info["source"] == str(path)


def _ridge_map():
    from perception.fusion import HeightMap

    cell = 0.0015
    X, Y = np.meshgrid((np.arange(200) + 0.5) * cell, (np.arange(160) + 0.5) * cell)
    ridge = 0.0015 * np.exp(-0.5 * ((X - 0.15) / 0.002) ** 2)  # a 1.5 mm wrinkle along y at x = 15 cm
    return HeightMap(ridge.astype(np.float32), np.ones(X.shape, bool), (0.0, 0.0), cell), X


def test_height_ridges_stand_up_on_a_wrinkle_and_not_on_flat_cloth():
    from perception.classifier import N_HEIGHT, height_ridges

    hm, X = _ridge_map()
    f = height_ridges(hm)
    assert f.shape == (N_HEIGHT,) + hm.height.shape
    on, off = f[:, 80, 100], f[:, 80, 40]  # the crest (x = 15 cm), flat cloth 9 cm away
    assert np.all(on[:-1] > 0.2) and np.all(np.abs(off[:-1]) < 0.01)
    assert on[-1] > 1.0 and abs(off[-1]) < 0.05  # relief (mm) above the 1.2 cm blur


def test_a_height_model_round_trips_and_needs_the_height_map(tmp_path):
    from perception.classifier import N_HEIGHT, N_SHADING, feature_maps
    from perception.discontinuity import Discontinuity
    from perception.fusion import HeightMap

    m = PixelClassifier.load()
    n_sift = m.mean.shape[0] - N_SHADING
    rng = np.random.default_rng(2)
    d = n_sift + N_HEIGHT + N_SHADING
    m.mean, m.scale = np.zeros(d, np.float32), np.ones(d, np.float32)
    m.landmarks = rng.standard_normal((m.landmarks.shape[0], d)).astype(np.float32)
    m.use_height = True
    m.save(tmp_path / "h.npz")
    m2 = PixelClassifier.load(tmp_path / "h.npz")
    assert m2.use_height and not PixelClassifier.load().use_height
    hm, X = _ridge_map()
    side = np.tanh((X - 0.15) / 0.002) * np.exp(-0.5 * ((X - 0.15) / 0.004) ** 2)  # one flank lit, one dark
    n1 = (1 + 0.6 * side + 0.01 * rng.standard_normal(X.shape)).astype(np.float32)
    n2 = (1 - 0.6 * side + 0.01 * rng.standard_normal(X.shape)).astype(np.float32)
    disc = Discontinuity(n1, n2, np.sqrt(n1 * n1 + n2 * n2), np.ones(X.shape, bool))
    assert feature_maps(disc).height is None
    with pytest.raises(ValueError, match="height map"):
        m2.score_map(disc)
    S = m2.score_map(disc, hm=hm)
    assert S.shape == hm.height.shape and np.all((S >= 0) & (S <= 1)) and (S > 0).sum() > 50


def test_a_model_with_extra_descriptors_round_trips_and_reads_them(tmp_path):
    """``extra_sift``: dense SIFT of more (source, size) pairs, read after the main descriptor; saved in the
    file (a model written without it reads as none)."""
    from perception.classifier import N_SHADING, feature_maps, features_at
    from perception.discontinuity import Discontinuity

    m = PixelClassifier.load()
    assert m.extra_sift == (("ratio", 6.0),)  # the shipped model reads one (docs/perception.md)
    m.extra_sift = ()
    m.save(tmp_path / "none.npz")
    assert PixelClassifier.load(tmp_path / "none.npz").extra_sift == ()  # no array in the file: none
    assert "extra_sift" not in np.load(tmp_path / "none.npz").files
    n_main = m.mean.shape[0] - N_SHADING - 128
    rng = np.random.default_rng(3)
    d = n_main + 128 + N_SHADING
    m.mean, m.scale = np.zeros(d, np.float32), np.ones(d, np.float32)
    m.landmarks = rng.standard_normal((m.landmarks.shape[0], d)).astype(np.float32)
    m.extra_sift = (("ratio", 6.0),)
    m.save(tmp_path / "x.npz")
    m2 = PixelClassifier.load(tmp_path / "x.npz")
    assert m2.extra_sift == (("ratio", 6.0),)
    _, X = _ridge_map()
    side = np.tanh((X - 0.15) / 0.002) * np.exp(-0.5 * ((X - 0.15) / 0.004) ** 2)
    n1 = (1 + 0.6 * side + 0.01 * rng.standard_normal(X.shape)).astype(np.float32)
    n2 = (1 - 0.6 * side + 0.01 * rng.standard_normal(X.shape)).astype(np.float32)
    disc = Discontinuity(n1, n2, np.sqrt(n1 * n1 + n2 * n2), np.ones(X.shape, bool))
    fm = feature_maps(disc, dense=(("combined", "ratio"), 12.0), extra=(("ratio", 6.0),))
    rows, cols = np.array([80, 80]), np.array([100, 40])
    F = features_at(fm, rows, cols, 12.0, sift_source="both", extra_sift=(("ratio", 6.0),))
    assert F.shape == (2, d)
    # the extra block is the ratio's descriptor at size 6, not the size-12 one
    assert np.allclose(F[:, n_main:n_main + 128], fm.dense_sift("ratio", 6.0).at(rows, cols))
    assert not np.allclose(F[:, n_main:n_main + 128], fm.dense_sift("ratio", 12.0).at(rows, cols))
    S = m2.score_map(disc)
    assert S.shape == X.shape and np.all((S >= 0) & (S <= 1)) and (S > 0).sum() > 50
