"""Bump volume, axes, angle and height on analytic Gaussians; round bumps found; small ones discarded."""

import math

import numpy as np
import pytest

from perception.bumps import BumpParams, bump_q, find_bumps
from perception.bumpsplit import _weighted_em
from perception.fusion import HeightMap

CELL = 0.0015
ORIGIN = (-0.3, -0.25)


def _hm(*gaussians, noise=0.0, seed=0):
    h, w = 333, 400
    xs = ORIGIN[0] + (np.arange(w) + 0.5) * CELL
    ys = ORIGIN[1] + (np.arange(h) + 0.5) * CELL
    X, Y = np.meshgrid(xs, ys)
    Z = np.zeros_like(X)
    for (cx, cy), (s1, s2), a, A in gaussians:
        c, s = math.cos(a), math.sin(a)
        u, v = c * (X - cx) + s * (Y - cy), -s * (X - cx) + c * (Y - cy)
        Z += A * np.exp(-0.5 * ((u / s1) ** 2 + (v / s2) ** 2))
    Z += noise * np.random.default_rng(seed).standard_normal(Z.shape)
    return HeightMap(Z.astype(np.float32), np.ones(Z.shape, bool), ORIGIN, CELL)


def test_elongated_gaussian_volume_axes_angle():
    g = ((0.08, 0.04), (0.05, 0.02), 0.6, 0.015)
    bumps, _ = find_bumps(_hm(g))
    assert len(bumps) == 1
    b = bumps[0]
    assert b.center == pytest.approx(g[0], abs=0.001)
    assert b.axes[0] == pytest.approx(0.05, rel=0.03)
    assert b.axes[1] == pytest.approx(0.02, rel=0.03)
    assert b.angle == pytest.approx(0.6, abs=0.02)
    assert b.height == pytest.approx(0.015, rel=0.01)
    assert b.volume == pytest.approx(2 * math.pi * 0.05 * 0.02 * 0.015, rel=0.03)


def test_round_bump_is_found_despite_the_paper_window():
    bumps, curv = find_bumps(_hm(((-0.1, 0.0), (0.03, 0.03), 0.0, 0.012), noise=0.0003))
    assert len(bumps) == 1
    assert bumps[0].center == pytest.approx((-0.1, 0.0), abs=0.002)
    assert bumps[0].axes[0] / bumps[0].axes[1] < 1.1
    # its cap is outside the paper's [-1/8, 5/8) window, which is why the window is widened
    r, c = curv.shape_index.shape[0] // 2, int((-0.1 - ORIGIN[0]) / CELL)
    assert curv.shape_index[r, c] > 0.625


def test_small_bump_is_discarded_by_volume_and_flat_noise_gives_none():
    tiny = ((0.0, 0.0), (0.013, 0.013), 0.0, 0.005)  # 5.3 cm^3
    assert find_bumps(_hm(tiny), BumpParams(min_volume=1e-5))[0] == []
    assert len(find_bumps(_hm(tiny), BumpParams(min_volume=1e-6))[0]) == 1
    assert find_bumps(_hm(noise=0.0005))[0] == []


def test_two_bumps_get_one_gaussian_each():
    bumps, _ = find_bumps(_hm(((-0.15, 0.0), (0.03, 0.02), 0.0, 0.015), ((0.12, 0.05), (0.04, 0.03), 1.0, 0.02)))
    assert len(bumps) == 2
    assert bumps[0].center == pytest.approx((0.12, 0.05), abs=0.002)  # largest volume first
    q = bump_q(bumps, np.array([0.12, -0.15, 0.0]), np.array([0.05, 0.0, -0.2]))
    assert q[0] < 0.01 and q[1] < 0.01 and q[2] > 0.99


def test_sharp_wrinkles_side_by_side_are_not_a_bump():
    hm = _hm()
    X, Y = hm.cell_centers()
    for x in (0.0, 0.012, 0.024):  # three 6 mm high, 1 cm wide ridges, 12 mm apart
        hm.height += (0.006 * np.clip(1 - np.abs(X - x) / 0.005, 0, None) * (np.abs(Y) < 0.06)).astype(np.float32)
    assert find_bumps(hm)[0] == []
    # a smooth bump of the same height is one
    assert len(find_bumps(_hm(((0.0, 0.0), (0.02, 0.05), 0.0, 0.006)))[0]) == 1


def test_overlapping_bumps_with_one_summit_are_split_into_two_components():
    g1 = ((-0.03, 0.0), (0.03, 0.025), 0.0, 0.02)
    g2 = ((0.035, 0.01), (0.035, 0.03), 0.5, 0.018)
    bumps, _ = find_bumps(_hm(g1, g2, noise=0.0003))
    assert len(bumps) == 2
    centres = sorted(b.center for b in bumps)
    assert centres[0] == pytest.approx((-0.03, 0.0), abs=0.008)
    assert centres[1] == pytest.approx((0.035, 0.01), abs=0.008)
    # a fold riding on a single bump does not split it
    hm = _hm(((0.0, 0.0), (0.04, 0.03), 0.0, 0.02))
    X, Y = hm.cell_centers()
    hm.height += (0.004 * np.clip(1 - np.abs(X - 0.01) / 0.004, 0, None)).astype(np.float32) * (np.abs(Y) < 0.05)
    assert len(find_bumps(hm)[0]) == 1


def test_a_low_bump_on_a_cloth_gets_its_own_sigma_not_the_cloth_around_it():
    # an 8 mm bump on a 1 mm thick cloth (the table bare beyond it), a 3 mm wrinkle 7 cm away: cut at 10% of
    # the peak above the table, the support took in the cloth and the wrinkle (sigma 2-3 times too big)
    hm = _hm(((0.0, 0.0), (0.022, 0.016), 0.5, 0.008))
    X, Y = np.meshgrid(ORIGIN[0] + (np.arange(400) + 0.5) * CELL, ORIGIN[1] + (np.arange(333) + 0.5) * CELL)
    cloth = (np.abs(X) < 0.2) & (np.abs(Y) < 0.17)
    wrinkle = 0.003 * np.exp(-0.5 * ((Y - 0.07) / 0.003) ** 2) * (np.abs(X) < 0.08)
    hm = HeightMap((hm.height + 0.001 * cloth + wrinkle).astype(np.float32), hm.valid, ORIGIN, CELL)
    bumps, _ = find_bumps(hm)
    assert len(bumps) == 1
    assert bumps[0].axes[0] == pytest.approx(0.022, rel=0.1)
    assert bumps[0].axes[1] == pytest.approx(0.016, rel=0.1)


def _em_reference(P, w, k, iters=40):
    """EM of a weighted 2-D Gaussian mixture written out plainly (scipy's densities), for the fast one's check."""
    from scipy.stats import multivariate_normal

    idx = [int(np.argmax(w))]
    for _ in range(1, k):
        idx.append(int(np.argmax(w * np.min([((P - P[i]) ** 2).sum(1) for i in idx], axis=0))))
    mu, pi = P[idx].copy(), np.full(k, 1.0 / k)
    cov = np.repeat((np.cov(P.T, aweights=w) / k + 1e-8 * np.eye(2))[None], k, axis=0)
    for _ in range(iters):
        dens = np.stack([pi[j] * multivariate_normal(mu[j], cov[j]).pdf(P) for j in range(k)], 1)
        rw = dens / dens.sum(1, keepdims=True) * w[:, None]
        nj = rw.sum(0)
        pi, mu = nj / nj.sum(), (rw.T @ P) / nj[:, None]
        cov = np.stack([(rw[:, j, None, None] * np.einsum("ni,nj->nij", P - mu[j], P - mu[j])).sum(0) / nj[j]
                        + 1e-8 * np.eye(2) for j in range(k)])
    return mu, cov, pi


@pytest.mark.parametrize("k", [1, 2, 3])
def test_the_weighted_em_reaches_the_plain_one(k):
    rng = np.random.default_rng(5)
    P = np.concatenate([rng.normal(c, s, (300, 2)) for c, s in (((0.0, 0.0), 0.02), ((0.06, 0.01), 0.015),
                                                                  ((0.02, 0.07), 0.01))])
    w = rng.uniform(0.2, 1.0, len(P))
    mu, cov, pi = _weighted_em(P, w, k)
    ref = _em_reference(P, w, k)
    for got, want in zip((mu, cov, pi), ref):
        assert np.allclose(got, want, rtol=1e-4, atol=1e-8)
