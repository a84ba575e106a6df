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


def test_a_low_lamp_overexposing_the_table_beside_the_work_area_leaves_the_far_side_seen():
    """Usable is relative to the brightness over the work area: a lamp low beside the image's edge lights the
    bare table outside the work area 50 times brighter than the far side, which is still good data."""
    from perception.discontinuity import discontinuity_scan
    from perception.fusion import HeightMap
    from perception.scan import LightView

    cell, (x0, y0), (x1, y1) = 0.005, (-0.3, -0.25), (0.3, 0.25)
    shape = (int(round((y1 - y0) / cell)), int(round((x1 - x0) / cell)))
    hm = HeightMap(np.zeros(shape, np.float32), np.ones(shape, bool), (x0, y0), cell)
    K = np.array([[575.8, 0, 319.5], [0, 575.8, 239.5], [0, 0, 1.0]])
    T = np.array([[1.0, 0, 0, 0], [0, -1, 0, 0], [0, 0, -1, 0.8], [0, 0, 0, 1]])  # 0.8 m above, looking down
    u = np.arange(640, dtype=np.float32)[None, :].repeat(480, 0)
    x = (u - 319.5) * 0.8 / 575.8  # table x seen at each column
    lamp = np.array([-0.63, 0.0, 0.08])
    r2 = (x - lamp[0]) ** 2 + lamp[2] ** 2
    reference = (0.3 * 0.335 * lamp[2] / r2 ** 1.5).astype(np.float32)  # cos / r^2 on the bare table
    outside = reference[:, u[0] < 319.5 - 0.3 * 575.8 / 0.8]
    inside_far = reference[:, int(319.5 + 0.29 * 575.8 / 0.8)]
    assert outside.max() > 50 * inside_far.max()  # the scene this test is about
    light = LightView(reference * 1.1, reference)
    d = discontinuity_scan([light, light], hm, K, T)
    assert d.valid.all()
    # the old rule, 3% of the whole image's 99th percentile, lost the far side
    n, ok = normalise(light.image, light.reference, float(np.percentile(reference, 99)))
    assert not ok[:, int(319.5 + 0.29 * 575.8 / 0.8)].any()
