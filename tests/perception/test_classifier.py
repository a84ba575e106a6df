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
