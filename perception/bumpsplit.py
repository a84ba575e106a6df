"""Splitting one hump into the overlapping Gaussian bumps that make it (the GMM's "one component per bump").

Two bumps closer than about two sigmas fuse into one hump with one summit, so region growing alone reports
one bump where the cloth has two. The height over a hump's support is read as an (unnormalised) density
and fitted with k = 1, 2, 3 Gaussian components by EM weighted by the heights; the component amplitudes
are then fitted to the heights by least squares. A split into k components is kept only when

- it lowers the RMS residual of the height model to below ``improvement`` (0.6) of the k - 1 fit, from a
  k - 1 residual above ``min_residual`` (5% of the peak: a single Gaussian bump stays whole);
- every component is a bump in its own right: amplitude above ``min_height``, minor sigma above
  ``min_sigma`` (a fold riding on the bump is thinner than that and is no bump), centres further apart than
  the larger of the two components' major sigmas.

Covariances from EM on a support truncated at 10% of the peak are inflated by the same truncation factor
as the single-bump moments (:mod:`perception.bumps`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Component:
    center: np.ndarray  # (2,)
    cov: np.ndarray  # (2, 2)
    amplitude: float
    members: np.ndarray  # bool over the support's points: this component explains them best


def _inverse_and_det(cov: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverses and determinants of 2x2 covariances (..., 2, 2), in closed form."""
    a, b, c, d = cov[..., 0, 0], cov[..., 0, 1], cov[..., 1, 0], cov[..., 1, 1]
    det = a * d - b * c
    inv = np.stack([np.stack([d, -b], -1), np.stack([-c, a], -1)], -2) / det[..., None, None]
    return inv, det


def _mahalanobis2(P: np.ndarray, mu: np.ndarray, inv: np.ndarray) -> np.ndarray:
    """m^2 of points P (n, 2) from each of k Gaussians (mu (k, 2), inverse covariances (k, 2, 2)): (n, k)."""
    dx = P[:, None, 0] - mu[None, :, 0]
    dy = P[:, None, 1] - mu[None, :, 1]
    return inv[:, 0, 0] * dx * dx + (inv[:, 0, 1] + inv[:, 1, 0]) * dx * dy + inv[:, 1, 1] * dy * dy


def _gauss(P: np.ndarray, mu: np.ndarray, cov: np.ndarray) -> np.ndarray:
    """exp(-m^2/2) at points P (n, 2) of one Gaussian (mu (2,), cov (2, 2))."""
    inv, _ = _inverse_and_det(cov)
    return np.exp(-0.5 * _mahalanobis2(P, mu[None], inv[None])[:, 0])


def _moments(P: np.ndarray, rw: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Weighted means (k, 2), covariances (k, 2, 2) and total weights (k,) of P under weights rw (n, k)."""
    nj = rw.sum(0) + 1e-12
    mu = (rw.T @ P) / nj[:, None]
    dx = P[:, None, 0] - mu[None, :, 0]
    dy = P[:, None, 1] - mu[None, :, 1]
    sxx, sxy, syy = ((rw * dx * dx).sum(0), (rw * dx * dy).sum(0), (rw * dy * dy).sum(0))
    cov = np.stack([np.stack([sxx, sxy], -1), np.stack([sxy, syy], -1)], -2) / nj[:, None, None] + 1e-8 * np.eye(2)
    return mu, cov, nj


EM_TOLERANCE = 1e-9  # m: EM stops once no mean moves more than this in an iteration (a nanometre: converged)


def _weighted_em(P: np.ndarray, w: np.ndarray, k: int, iters: int = 40) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Means (k, 2), covariances (k, 2, 2), weights (k,) of a k-Gaussian mixture fitted to points P weighted w.

    One component is the weighted mean and covariance (EM's fixed point, reached in its first iteration);
    more run at most ``iters`` iterations, fewer once converged (:data:`EM_TOLERANCE`)."""
    if k == 1:
        mu, cov, _ = _moments(P, w[:, None])
        return mu, cov, np.ones(1)
    # deterministic k-means++-like start: the highest point, then the heaviest far ones
    idx = [int(np.argmax(w))]
    for _ in range(1, k):
        d2 = np.min([((P - P[i]) ** 2).sum(1) for i in idx], axis=0)
        idx.append(int(np.argmax(w * d2)))
    mu = P[idx].copy()
    spread = np.cov(P.T, aweights=w) + 1e-8 * np.eye(2)
    cov = np.repeat((spread / k)[None], k, axis=0)
    pi = np.full(k, 1.0 / k)
    for _ in range(iters):
        inv, det = _inverse_and_det(cov)
        dens = pi / np.sqrt(det) * np.exp(-0.5 * _mahalanobis2(P, mu, inv))
        r = dens / np.maximum(dens.sum(1, keepdims=True), 1e-300)
        before = mu
        mu, cov, nj = _moments(P, r * w[:, None])
        pi = nj / nj.sum()
        if np.abs(mu - before).max() < EM_TOLERANCE:
            break
    return mu, cov, pi


def _fit_amplitudes(P, h, mu, cov) -> tuple[np.ndarray, float, np.ndarray]:
    G = np.stack([_gauss(P, mu[j], cov[j]) for j in range(len(mu))], 1)
    a, *_ = np.linalg.lstsq(G, h, rcond=None)
    a = np.clip(a, 0, None)
    resid = float(np.sqrt(np.mean((G @ a - h) ** 2)))
    return a, resid, G


def split_hump(P: np.ndarray, h: np.ndarray, variance_kept: float, min_height: float, min_sigma: float,
               max_k: int = 3, improvement: float = 0.6, min_residual: float = 0.05,
               max_points: int = 1500) -> list[Component] | None:
    """The components of a hump with points P (n, 2) and heights h (n,), or None when it is one bump."""
    if len(P) < 30 or h.max() <= 0:
        return None
    full_P, full_h = P, h
    if len(P) > max_points:  # EM on a regular subsample: the fit needs the shape, not every cell
        keep = np.arange(0, len(P), int(np.ceil(len(P) / max_points)))
        P, h = P[keep], h[keep]
    w = np.clip(h, 0, None)
    peak = float(h.max())
    best = None
    prev_resid = None
    for k in range(1, max_k + 1):
        mu, cov, _ = _weighted_em(P, w, k)
        cov = cov / variance_kept
        a, resid, G = _fit_amplitudes(P, h, mu, cov)
        if k == 1:
            prev_resid = resid
            continue
        if prev_resid <= min_residual * peak or resid >= improvement * prev_resid:
            break
        ok = all(a[j] > min_height and np.sqrt(np.linalg.eigvalsh(cov[j])[0]) > min_sigma for j in range(k))
        for i in range(k):
            for j in range(i + 1, k):
                reach = max(np.sqrt(np.linalg.eigvalsh(cov[i])[1]), np.sqrt(np.linalg.eigvalsh(cov[j])[1]))
                ok &= bool(np.linalg.norm(mu[i] - mu[j]) > reach)
        if not ok:
            break
        Gf = np.stack([_gauss(full_P, mu[j], cov[j]) for j in range(k)], 1)
        owner = np.argmax(Gf * a[None, :], axis=1)
        best = [Component(mu[j], cov[j], float(a[j]), owner == j) for j in range(k)]
        prev_resid = resid
    return best
