"""The shape-index sign convention on synthetic surfaces: dome +1, ridge +1/2, saddle 0, rut -1/2, cup -1."""

import numpy as np
import pytest

from perception.bumps import shape_index

CELL = 0.002


def _grid(n=101):
    c = (np.arange(n) - n // 2) * CELL
    return np.meshgrid(c, c)


@pytest.mark.parametrize("name,expected", [("dome", 1.0), ("ridge", 0.5), ("saddle", 0.0), ("rut", -0.5),
                                           ("cup", -1.0)])
def test_shape_index_at_centre(name, expected):
    X, Y = _grid()
    surfaces = {
        "dome": 0.02 * np.exp(-(X ** 2 + Y ** 2) / (2 * 0.03 ** 2)),
        "ridge": 0.02 * np.exp(-X ** 2 / (2 * 0.03 ** 2)),
        "saddle": 5.0 * (X ** 2 - Y ** 2),
        "rut": -0.02 * np.exp(-X ** 2 / (2 * 0.03 ** 2)),
        "cup": -0.02 * np.exp(-(X ** 2 + Y ** 2) / (2 * 0.03 ** 2)),
    }
    c = shape_index(surfaces[name].astype(np.float32), CELL, scale=0.004)
    mid = X.shape[0] // 2
    assert c.shape_index[mid, mid] == pytest.approx(expected, abs=0.02)
    assert c.curvedness[mid, mid] > 1.0


def test_ridge_is_found_along_its_whole_crest():
    X, Y = _grid()
    c = shape_index((0.02 * np.exp(-X ** 2 / (2 * 0.03 ** 2))).astype(np.float32), CELL, scale=0.004)
    mid = X.shape[0] // 2
    crest = c.shape_index[10:-10, mid]
    assert np.all(np.abs(crest - 0.5) < 0.02)
