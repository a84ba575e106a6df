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


def _gauss(P: np.ndarray, mu: np.ndarray, cov: np.ndarray) -> np.ndarray:
    """exp(-m^2/2) at points P (n, 2)."""
    d = P - mu
    inv = np.linalg.inv(cov)
    return np.exp(-0.5 * np.einsum("ni,ij,nj->n", d, inv, d))


def _weighted_em(P: np.ndarray, w: np.ndarray, k: int, iters: int = 40) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Means (k, 2), covariances (k, 2, 2), weights (k,) of a k-Gaussian mixture fitted to points P weighted w."""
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
        dens = np.stack([pi[j] * _gauss(P, mu[j], cov[j]) / np.sqrt(np.linalg.det(cov[j])) for j in range(k)], 1)
        r = dens / np.maximum(dens.sum(1, keepdims=True), 1e-300)
        rw = r * w[:, None]
        nj = rw.sum(0) + 1e-12
        pi = nj / nj.sum()
        mu = (rw.T @ P) / nj[:, None]
        for j in range(k):
            d = P - mu[j]
            cov[j] = (rw[:, j, None, None] * d[:, :, None] * d[:, None, :]).sum(0) / nj[j] + 1e-8 * np.eye(2)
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
