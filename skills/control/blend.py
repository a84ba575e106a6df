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
- the tool's speed within the transit's cap and its vertical speed within the vertical cap
  (``vertical_speed``): the blended sole comes down (or goes up) no faster than a descent (or a lift), or
  than either segment itself does there;
- ``check(window)``: the caller's per-sample checks of the blended samples -- for the iron, the sole's whole
  footprint keeps the margin above the cloth's bound (:class:`skills.control.contact.SoleClearance`) and the
  arms their clearance; a blended sample that fails any of them rules that ``k`` out.

The same blends an action's lift (at rest 3 cm or more above the cloth, where it ends) into the next
action's approach or the iron's park (:meth:`BaxterController.blend_steps`, called by the planner once an
ironing's steps are chosen): the approach starts while the lift still rises. Either way the blended samples
belong to the transit (a "clear" segment: an approach ending, or an approach or park starting), which the
executor watches as such (the sole's contact monitor), never to the descent or the lift, whose straight,
flat lines onto and off the cloth are their own samples; the segment before carries ``blend`` so that the two
are sent as one trajectory (:mod:`skills.act`). Measured: see docs/control.md, "Where the robot time goes".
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
    ``q``; ``speed`` caps its speed and ``vertical_speed`` its vertical speed in the blended window (or the
    fastest ``a`` or ``b`` itself goes there, when that is faster: a transit from higher up comes down as it
    may)."""
    n_a, n_b = len(a), len(b)
    cap = min(n_a - 2, n_b - 2, int(round(MAX_BLEND_SECONDS / dt)), n_b if max_samples is None else max_samples)
    if cap < 1 or np.max(np.abs(b[0] - a[-1])) > 1e-9:
        return 0
    v_lim, a_lim = LIMIT_MARGIN * vmax, LIMIT_MARGIN * amax
    own = np.vstack([np.diff(tool_xyz(a[max(0, n_a - 3 - cap):]), axis=0),  # the two segments' own ends, unblended
                     np.diff(tool_xyz(b[:cap + 3]), axis=0)]) / dt
    speed = max(speed, float(np.linalg.norm(own, axis=1).max()))
    vertical_speed = max(vertical_speed, float(np.abs(own[:, 2]).max()))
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
        if np.any(np.linalg.norm(step, axis=1) > speed * (1 + 1e-9)) or \
                np.any(np.abs(step[:, 2]) > vertical_speed * (1 + 1e-9)):
            continue
        if not check(c[n_a - 1 - k: n_a]):
            continue
        return k
    return 0
