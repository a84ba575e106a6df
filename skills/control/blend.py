"""Blending two timed segments: the second starts while the first is still slowing down.

Every segment is timed on its own and ends at rest (:mod:`.timing`). Where an approach ends (3 cm or more
above the cloth, at rest) and the descent starts (at rest, straight down), the robot stops for nothing:
the approach's last samples slow it down while the descent's first samples speed it up again. Blended, the
descent starts ``k`` samples before the approach ends and the two motions add up in joint space::

    C[i] = A[min(i, n_a - 1)] + B[clip(i - (n_a - 1 - k), 0, n_b - 1)] - B[0]

so the pair takes ``k`` samples (``k / rate`` seconds) less. ``C[: n_a]`` is the first segment (it now ends
moving, ``k`` samples into the second one's path) and ``C[n_a - 1 :]`` the second, which from there is the
second's own samples ``B[k:]`` unchanged: the descent onto the cloth keeps its straight, flat line and its
checks. Only the ``k`` blended samples (and the samples either side, for the finite differences) are new,
and :func:`blend_overlap` takes the largest ``k`` (at most ``max_samples``) for which every one of them
passes:

- every joint's velocity and acceleration between samples, as the sampled check of :mod:`.timing` and
  within its ``LIMIT_MARGIN`` of each limit (the driver refuses a trajectory over a velocity limit);
- the tool's speed within the first segment's cap and its downward speed within the vertical cap
  (``vertical_speed``): the blended sole comes down no faster than a descent (or than the first segment
  itself comes down there);
- ``check(window)``: the caller's per-sample checks of the blended samples -- for the iron, the sole's whole
  footprint keeps the margin above the cloth's bound (:class:`skills.control.contact.SoleClearance`) and the
  arms their clearance; a blended sample that fails any of them rules that ``k`` out.

The blended samples belong to the first segment (a "clear" approach): the executor watches them as such
(the sole's contact monitor), and the segment carries ``blend`` so that it is sent with the next one as one
trajectory (:mod:`skills.act`). Measured: see docs/control.md, "Where the robot time goes".
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .timing import LIMIT_MARGIN

# s: the longest overlap tried (the approach's slow-down and the descent's speed-up each take about 0.1-0.3 s)
MAX_BLEND_SECONDS = 0.4


def blended(a: np.ndarray, b: np.ndarray, k: int) -> np.ndarray:
    """The samples of ``a`` then ``b`` (``b[0] == a[-1]``) with ``b`` started ``k`` samples before ``a`` ends."""
    n_a, n_b = len(a), len(b)
    idx = np.arange(n_a + n_b - 1 - k)
    ia = np.minimum(idx, n_a - 1)
    ib = np.clip(idx - (n_a - 1 - k), 0, n_b - 1)
    return a[ia] + b[ib] - b[0]


def blend_overlap(a: np.ndarray, b: np.ndarray, dt: float, vmax: np.ndarray, amax: np.ndarray, *,
                  tool_xyz: Callable[[np.ndarray], np.ndarray],
                  speed: float, vertical_speed: float, check: Callable[[np.ndarray], bool],
                  max_samples: int | None = None) -> int:
    """The largest overlap ``k`` (samples, 0: none) of ``b`` into the end of ``a`` that keeps every blended sample
    within the limits and ``check`` (see the module doc). ``a`` and ``b`` are (n, J) samples ``dt`` apart, each
    starting and ending at rest, ``b[0] == a[-1]``. ``tool_xyz(q)`` gives the tool's positions (n, 3) of samples
    ``q``; ``speed`` caps its speed and ``vertical_speed`` its downward speed in the blended window (or the
    fastest ``a`` itself goes there, when that is faster: a transit from higher up comes down as it may)."""
    n_a, n_b = len(a), len(b)
    cap = min(n_a - 2, n_b - 2, int(round(MAX_BLEND_SECONDS / dt)) if max_samples is None else max_samples)
    if cap < 1 or np.max(np.abs(b[0] - a[-1])) > 1e-9:
        return 0
    v_lim, a_lim = LIMIT_MARGIN * vmax, LIMIT_MARGIN * amax
    tail = np.diff(tool_xyz(a[max(0, n_a - 3 - cap):]), axis=0) / dt  # the first segment's own end, unblended
    speed = max(speed, float(np.linalg.norm(tail, axis=1).max()))
    vertical_speed = max(vertical_speed, float((-tail[:, 2]).max()))
    for k in range(cap, 0, -1):
        c = blended(a, b, k)
        lo, hi = max(0, n_a - 1 - k - 2), min(len(c), n_a + 2)  # the blended samples and two either side
        w = c[lo:hi]
        if np.any(np.abs(np.diff(w, axis=0)) / dt > v_lim):
            continue
        if np.any(np.abs(np.diff(w, 2, axis=0)) / (dt * dt) > a_lim):
            continue
        xyz = tool_xyz(w)
        step = np.diff(xyz, axis=0) / dt
        if np.any(np.linalg.norm(step, axis=1) > speed * (1 + 1e-9)) or np.any(-step[:, 2] > vertical_speed * (1 + 1e-9)):
            continue
        if not check(c[n_a - 1 - k: n_a]):
            continue
        return k
    return 0
