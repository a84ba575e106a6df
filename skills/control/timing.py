"""Time-parameterisation of joint paths: trapezoidal speed along the path, sampled at a fixed rate.

A path is a list of joint waypoints (IK solutions along a Cartesian line).
It is interpolated in the path parameter s (one unit per waypoint interval)
by a cubic spline (C2: no acceleration spikes at the waypoints) with
not-a-knot ends; where that would overshoot a joint limit given in
``lower``/``upper``, by a monotone cubic (PCHIP) instead, which never leaves
its waypoints' range. It is then timed along s: at each waypoint interval
ds/dt is the largest that keeps every joint within its velocity limit (and
the tool within a Cartesian speed cap, if given), and a forward/backward
pass limits how fast ds/dt may change so that every joint stays within its
acceleration limit (the classic phase-plane profile, with s piecewise
linear in time between knots; the bound on how fast ds/dt changes is set per waypoint interval, by
that interval's largest |dq/ds| and its neighbours', not by the path's largest). Of each acceleration limit,
the path's
bends (q'' sdot^2) get what they need at the highest speed the path can
reach and the speed changes (q' sddot) the rest, at least
``TANGENTIAL_SHARE``: where the bends would need more, the speed is capped
where the path bends in joint space. A straight joint-space line (a
transit) needs nothing for its bends; a short Cartesian line that barely
bends (a descent, a lift) a few per cent. The sampled trajectory is then checked by finite
differences; where a sample is over a limit the path is slowed down around
it (``LOCAL_ATTEMPTS`` times), then as a whole, until it passes: limits hold
on the samples the robot receives, not just on paper. Every segment starts
and ends at rest (ds/dt = 0).

Choices, measured on the 6-wrinkle benchmark layout (robot time, 1 s
presses): "clamped" spline ends (dq/ds = 0 at both ends) put large q'' where
the motion starts, which the profile does not see, and every short segment
then failed the sampled check and was slowed down as a whole; not-a-knot
ends and a tangential share of 0.8 took the layout from 44.2 s to 36.7 s
(0.5: 40.1 s, 0.9: 40.4 s: too little left for the bends). The path parameter's acceleration bounded per
interval instead of by the path's steepest interval (where the joints move most per waypoint): 5 iron
actions from home (two presses 1.3 rad apart in yaw, slides, raised and joint-space approaches) 21.30 ->
20.95 s, the same CPU time; the sampled check still holds every limit.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator

LIMIT_MARGIN = 0.95  # use at most 95% of each limit, for the sampled check's rounding
TANGENTIAL_SHARE = 0.8  # of each acceleration limit for q' sddot; the rest for the path's bends, q'' sdot^2
STRAIGHT_BEND = 1e-9  # rad: waypoints whose second differences stay below this lie on a straight joint-space line
LOCAL_ATTEMPTS = 4  # sampled-check failures fixed by slowing down near them before slowing the whole path


def _speed_profile(caps: np.ndarray, accel, ds: float) -> np.ndarray:
    """Largest ds/dt at each grid point (``ds`` apart): below ``caps``, rest at both ends, |d(sdot^2)/ds| <= 2 accel
    (one value, or one per grid interval)."""
    # In w = v^2 both passes are w[i] = min(cap[i], w[i -/+ 1] + c[i - 1 / i]) with c = 2 accel ds per interval:
    # running minima of cap[j] + (C[i] - C[j]), C the cumulative sum of c.
    w = np.asarray(caps, float) ** 2
    w[0] = w[-1] = 0.0
    c = np.broadcast_to(2.0 * np.asarray(accel, float) * ds, (len(w) - 1,))
    C = np.concatenate([[0.0], np.cumsum(c)])
    w = np.minimum(w, C + np.minimum.accumulate(w - C))  # forward: accelerate no faster than allowed
    w = np.minimum(w, np.minimum.accumulate((w + C)[::-1])[::-1] - C)  # backward: able to stop
    return np.sqrt(np.maximum(w, 0.0))


def time_parameterize(waypoints: np.ndarray, vmax: np.ndarray, amax: np.ndarray, rate: float, *,
                      cart_lengths: np.ndarray | None = None, cart_speed: float | None = None,
                      cart_accel: float | None = None, slowdown: float = 1.0,
                      lower: np.ndarray | None = None, upper: np.ndarray | None = None):
    """Time a joint path.

    Args:
        waypoints: (M, J) joint positions along the path (M >= 1).
        vmax, amax: (J,) velocity and acceleration limits.
        rate: sampling rate in Hz.
        cart_lengths: (M,) cumulative Cartesian path length at each waypoint (metres); with
            ``cart_speed`` (one cap, or one per waypoint interval, (M-1,)) / ``cart_accel`` it caps the
            tool's speed and acceleration.
        slowdown: start with the speed divided by this factor (>= 1).

    Returns:
        (times (N,), positions (N, J), velocities (N, J), s (N,)): samples at ``1/rate`` from 0 to
        the end (the last sample is exactly the last waypoint, at rest); ``s`` is the path
        parameter (fractional waypoint index) of each sample.
    """
    waypoints = np.atleast_2d(np.asarray(waypoints, float))
    m = len(waypoints)
    dt = 1.0 / rate
    if m == 1:
        return np.array([0.0]), waypoints.copy(), np.zeros_like(waypoints), np.array([0.0])
    knots = np.arange(m, dtype=float)
    spline = CubicSpline(knots, waypoints, axis=0, bc_type="not-a-knot")
    if lower is not None and upper is not None:
        dense = spline(np.linspace(0.0, m - 1.0, 8 * (m - 1) + 1))
        if np.any(dense < lower) or np.any(dense > upper):
            spline = PchipInterpolator(knots, waypoints, axis=0)
    steps = np.maximum(np.abs(np.diff(waypoints, axis=0)), 1e-12)  # (M-1, J): |dq/ds| per interval
    seg_cap = np.min(LIMIT_MARGIN * vmax / steps, axis=1)  # ds/dt allowed by the joint velocities
    dc = None
    if cart_lengths is not None:
        dc = np.diff(np.asarray(cart_lengths, float))
        if cart_speed is not None and np.all(np.asarray(cart_speed) > 0):
            seg_cap = np.minimum(seg_cap, np.where(dc > 0, np.asarray(cart_speed, float) / np.maximum(dc, 1e-12),
                                                   np.inf))
    # Joint acceleration is q'' sdot^2 + q' sddot. The first term is the path's bends in joint space
    # (q'' ~ the waypoints' second difference); the second, the speed changes along it. The bends get
    # what they need at the highest speed each interval can have (its cap, and no more than all of the
    # acceleration limit from rest at the nearer end of the path gives), the larger |q''| of its two knots;
    # the speed changes get the rest. When the bends would need more than 1 - TANGENTIAL_SHARE, they get
    # that much and cap sdot locally where the path bends, so one sharp corner slows the path near it
    # only. A straight joint-space line (a transit) needs nothing for its bends; a short Cartesian line
    # that barely bends in joint space (a vertical descent or lift) a few per cent.
    share = 1.0
    if m > 2:
        bend = np.abs(np.diff(waypoints, 2, axis=0))  # (M-2, J) at inner knots
        if float(bend.max()) > STRAIGHT_BEND:
            at_knot = np.vstack([np.zeros((1, bend.shape[1])), bend, np.zeros((1, bend.shape[1]))])
            worst = np.maximum(at_knot[:-1], at_knot[1:])  # (M-1, J): the larger of each interval's two knots
            a_full = float(np.min(LIMIT_MARGIN * amax / steps.max(axis=0)))  # sddot with all of every limit
            # s from each interval to the nearer end of the path (at most half of it)
            from_end = np.minimum(np.minimum(np.arange(1, m), np.arange(m - 1, 0, -1)), 0.5 * (m - 1))
            fastest = np.minimum(seg_cap, np.sqrt(2.0 * a_full * from_end))
            need = float(np.max(worst * fastest[:, None] ** 2 / (LIMIT_MARGIN * amax)))
            share = max(TANGENTIAL_SHARE, 1.0 - need)
            if need > 1.0 - TANGENTIAL_SHARE:
                knot_cap = np.sqrt(np.min((1.0 - share) * LIMIT_MARGIN * amax / np.maximum(bend, 1e-12), axis=1))
                knot_cap = np.concatenate([[np.inf], knot_cap, [np.inf]])
                seg_cap = np.minimum(seg_cap, np.minimum(knot_cap[:-1], knot_cap[1:]))
    # sddot allowed along the path: by the largest |dq/ds| of the interpolant at each profile grid point and its
    # neighbours, not by the path's steepest waypoint interval (which slowed a whole path down to its pace)
    sub = 16  # profile grid points per waypoint interval
    grid = np.linspace(0.0, float(m - 1), sub * (m - 1) + 1)

    def grid_accel(interp) -> np.ndarray:
        slope = np.abs(interp(grid, 1))  # (G, J): |dq/ds| at the grid points
        cell = np.maximum(np.maximum(slope[:-1], slope[1:]), np.repeat(steps, sub, axis=0))
        return np.min(share * LIMIT_MARGIN * amax / np.maximum(cell, 1e-12), axis=1)

    a_s = grid_accel(spline)
    if dc is not None and cart_accel and dc.max() > 0:
        a_s = np.minimum(a_s, np.repeat(np.where(dc > 0, cart_accel / np.maximum(dc, 1e-12), np.inf), sub))
    seg_cap = seg_cap / slowdown
    a_s /= slowdown * slowdown
    for attempt in range(30):
        cell_cap = np.repeat(seg_cap, sub)  # cap of each grid interval
        grid_cap = np.minimum(np.concatenate([[cell_cap[0]], cell_cap]), np.concatenate([cell_cap, [cell_cap[-1]]]))
        v = _speed_profile(grid_cap, a_s, 1.0 / sub)
        # time across each grid interval at the mean of its end speeds
        dt_seg = (2.0 / sub) / np.maximum(v[:-1] + v[1:], 1e-12)
        t_knots = np.concatenate([[0.0], np.cumsum(dt_seg)])
        n = max(1, int(np.ceil(t_knots[-1] / dt - 1e-9)))
        stretch = (n * dt) / t_knots[-1]  # stretch slightly so that the end falls on a sample
        t_knots *= stretch
        dt_seg = dt_seg * stretch
        v = v / stretch
        times = np.arange(n + 1) * dt
        # exact constant-acceleration motion within each grid interval
        acc_s = (v[1:] ** 2 - v[:-1] ** 2) * sub / 2.0
        idx = np.clip(np.searchsorted(t_knots, times, side="right") - 1, 0, len(dt_seg) - 1)
        tau = times - t_knots[idx]
        s = np.minimum(grid[idx] + v[idx] * tau + 0.5 * acc_s[idx] * tau * tau, grid[idx + 1])
        s[-1] = length = float(m - 1)
        q = spline(s)
        if lower is not None and upper is not None and isinstance(spline, CubicSpline) and \
                (np.any(q < lower) or np.any(q > upper)):
            # the spline bulges past a limit between the checked points (waypoints on the limit): the monotone
            # cubic never leaves its waypoints' range
            spline = PchipInterpolator(knots, waypoints, axis=0)
            q = spline(s)
            a_s = np.minimum(a_s, grid_accel(spline))
        vel = np.gradient(q, times, axis=0)
        vel[0] = vel[-1] = 0.0
        step_vel = np.diff(q, axis=0) / dt  # what a driver checking successive samples sees
        acc = np.diff(q, 2, axis=0) / (dt * dt)
        ratio_v = np.max(np.abs(step_vel) / vmax, axis=1)  # per step between samples k and k+1
        ratio_a = np.max(np.abs(acc) / amax, axis=1) if len(acc) else np.zeros(0)  # at samples 1..n-1
        over_v = float(ratio_v.max()) if len(ratio_v) else 0.0
        over_a = float(ratio_a.max()) if len(ratio_a) else 0.0
        if over_v <= 1.0 and over_a <= 1.0:
            return times, q, vel, s
        if attempt < LOCAL_ATTEMPTS:
            # slow down only around the samples over a limit (a bend of the path, mostly): the
            # waypoint intervals each side of them, by the factor that sample needs
            need = np.ones(m - 1)
            for ks, ratios, power in ((s[:-1], ratio_v, 1.0), (s[1:-1], ratio_a, 0.5)):
                over = ratios > 1.0
                if over.any():
                    cell = np.clip(ks[over].astype(int), 0, m - 2)
                    f = np.maximum(ratios[over] ** power, 1.05)
                    for off in (-1, 0, 1):
                        np.maximum.at(need, np.clip(cell + off, 0, m - 2), f)
            seg_cap = seg_cap / need
            a_s = a_s / np.repeat(need, sub) ** 2  # and the ramps into and out of them
            if attempt == LOCAL_ATTEMPTS - 1:
                a_s /= 1.1  # the violations may be in the speed-up / slow-down ramps: lower those too
            continue
        factor = max(over_v, np.sqrt(over_a), 1.05)
        seg_cap = seg_cap / factor
        a_s /= factor * factor
    raise RuntimeError("time parameterisation did not converge within the limits")


def concatenate(parts, names: tuple[str, ...], label: str):
    """One :class:`drivers.base.JointTrajectory` from timed parts ``[(times, positions), ...]`` that each start
    where the previous one ended (the shared sample kept once); velocities by finite differences, at rest at
    both ends."""
    from drivers.base import JointTrajectory

    times, pos = [parts[0][0]], [parts[0][1]]
    for tt, pp in parts[1:]:
        times.append(tt[1:] + times[-1][-1])
        pos.append(pp[1:])
    t, p = np.concatenate(times), np.concatenate(pos)
    v = np.gradient(p, t, axis=0) if len(t) > 1 else np.zeros_like(p)
    v[0] = v[-1] = 0.0
    return JointTrajectory(names, t, p, v, label)
