"""Height evidence (perception.standing): what stands up is scored, the cloth's edge and noise are not, and a
ridge the classifier missed becomes a wrinkle."""

import numpy as np

from perception.analysis import wrinkles_from_scores
from perception.config import AnalysisConfig
from perception.fusion import HeightMap
from perception.standing import height_score, noise_floor, relief

CELL = 0.0015
H, W = 200, 240  # 0.30 x 0.36 m


def _grid():
    x, y = np.meshgrid((np.arange(W) + 0.5) * CELL, (np.arange(H) + 0.5) * CELL)
    return x, y


def _cloth_with_ridge(height: float, noise: float = 0.0002, seed: int = 7):
    """Cloth (1 mm) for y < 0.20 m on the table, a ridge 3 cm inside along x, fused-map noise ``noise`` (m)."""
    x, y = _grid()
    cloth = y < 0.20
    rng = np.random.default_rng(seed)
    z = np.where(cloth, 0.001, 0.0) + rng.normal(0.0, noise, (H, W))
    ridge = height * np.exp(-0.5 * ((y - 0.17) / 0.003) ** 2) * ((x > 0.06) & (x < 0.30))
    return HeightMap((z + ridge).astype(np.float32), np.ones((H, W), bool), (0.0, 0.0), CELL), cloth, y


def test_a_ridge_stands_up_and_the_cloths_edge_does_not():
    hm, cloth, y = _cloth_with_ridge(0.003, noise=0.0)
    st = relief(hm)
    assert st[np.abs(y - 0.17) < 0.001].max() > 0.0015  # the 3 mm ridge, smoothed: about 1.9 mm
    assert st[np.abs(y - 0.20) < 0.004].max() < 0.0002  # the 1 mm step down to the table


def test_the_noise_floor_follows_the_scans_own_noise():
    quiet, cloth, _ = _cloth_with_ridge(0.0, noise=0.0001)
    loud, _, _ = _cloth_with_ridge(0.0, noise=0.001)
    lo_q = noise_floor(relief(quiet), cloth)
    lo_l = noise_floor(relief(loud), cloth)
    assert lo_q == 0.0005 < lo_l  # a quiet scan keeps the floor's minimum; a loud one raises it
    assert (height_score(loud, cloth)[cloth] > 0.5).mean() < 0.002  # noise alone hardly scores


def test_a_ridge_the_classifier_missed_is_a_wrinkle_and_nothing_else_is():
    hm, cloth, _ = _cloth_with_ridge(0.004)
    S = np.zeros((H, W), np.float32)  # the classifier saw nothing (dark plaid, the lamp far away)
    cfg = AnalysisConfig()
    assert wrinkles_from_scores(S, cloth, hm, cfg, []) == []
    found = wrinkles_from_scores(S, cloth, hm, cfg, [], H=height_score(hm, cloth) * cloth)
    assert len(found) == 1
    w = found[0]
    assert abs(w.p0[1] - 0.17) < 0.004 and abs(w.p1[1] - 0.17) < 0.004 and w.length > 0.2
    assert w.probability > 0.9
    flat, cloth, _ = _cloth_with_ridge(0.0)
    assert wrinkles_from_scores(S, cloth, flat, cfg, [], H=height_score(flat, cloth) * cloth) == []


def test_a_weak_ridge_among_many_wrinkles_stands_above_the_floor():
    # random layout 2063: with its bumps pulled, eight wrinkles widened the relief's spread over the cloth and
    # median + 6 robust sigmas came out 0.85 mm, above a 2.8 mm arc's relief (0.7-1.0 mm) though the flat
    # cloth's noise topped at 0.59 mm (4.3 sigma). Here: a 1.5 mm ridge (relief 0.84 mm) beside 7 strong ones.
    hm, cloth, y = _cloth_with_ridge(0.0015, noise=0.0006, seed=8)
    x, _ = _grid()
    z = hm.height.copy()
    for x0 in np.linspace(0.03, 0.33, 7):
        z += 0.004 * np.exp(-0.5 * ((x - x0) / 0.003) ** 2) * (y > 0.02) * (y < 0.14)
    hm = HeightMap(z.astype(np.float32), hm.valid, hm.origin, hm.cell)
    S = np.zeros((H, W), np.float32)

    def weak(k):
        found = wrinkles_from_scores(S, cloth, hm, AnalysisConfig(), [], H=height_score(hm, cloth, k=k) * cloth)
        return sum(w.length for w in found if abs(w.p0[1] - 0.17) < 0.005 and abs(w.p1[1] - 0.17) < 0.005)

    assert weak(AnalysisConfig().standing_sigmas) > 0.2  # the default: 4.5 sigmas
    assert weak(6.0) < 0.1  # the old 6 sigmas missed it
    # and flat cloth as noisy as that gives no wrinkle at the default
    flat, cloth, _ = _cloth_with_ridge(0.0, noise=0.0006, seed=8)
    assert wrinkles_from_scores(S, cloth, flat, AnalysisConfig(), [], H=height_score(flat, cloth) * cloth) == []
