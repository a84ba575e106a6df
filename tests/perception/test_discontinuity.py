"""Normalisation by the reference cancels a light's fall-off; the log ratio of the two cancels albedo."""

import numpy as np

from perception.discontinuity import Discontinuity, normalise


def test_normalisation_cancels_fall_off_and_vignetting():
    v, u = np.mgrid[0:120, 0:160].astype(np.float32)
    falloff = 1.0 / (1 + ((u - 10) ** 2 + (v - 60) ** 2) / 4000.0)  # a light at the left edge
    table, cloth = 0.5, 0.8
    img = cloth * falloff
    ref = table * falloff
    n, ok = normalise(img, ref)
    assert ok.all()
    assert np.allclose(n, cloth / table, rtol=1e-5)
    assert img.max() / img.min() > 5  # the raw image was far from uniform


def test_log_ratio_cancels_stripes_but_keeps_shading():
    u = np.arange(200, dtype=np.float32)[None, :].repeat(50, 0)
    albedo = 0.6 + 0.3 * (np.sin(u / 3.0) > 0)  # stripes
    shade1 = np.ones_like(u)
    shade2 = np.ones_like(u)
    shade1[:, 100:104] = 1.4  # a fold lit by light 1 only on one flank
    shade2[:, 100:104] = 0.7
    d = Discontinuity(albedo * shade1, albedo * shade2, np.sqrt((albedo * shade1) ** 2 + (albedo * shade2) ** 2),
                      np.ones(u.shape, bool))
    lr = d.log_ratio
    assert np.allclose(lr[:, :100], 0, atol=1e-6) and np.allclose(lr[:, 104:], 0, atol=1e-6)
    assert np.all(lr[:, 100:104] > 0.6)
    # the combined image of the paper, by contrast, shows the stripes
    assert np.ptp(d.combined[:, :100]) > 0.3
