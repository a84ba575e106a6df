"""Random scenarios that cover the cloths users meet (:func:`random_scenario`; docs/simulation.md, "Random
scenarios").

The envelope (each range a keyword argument):

- a cloth from 40 x 30 cm up to the whole work area, turned up to +-15 deg (less when a turned cloth would
  not fit) and shifted anywhere it fits, so that the whole cloth lies inside the work area (``overhang``
  lets it reach that far beyond, bumps and wrinkles still inside);
- 0-3 bumps anywhere on the cloth (their 1.5-sigma footprint on it), round or elongated, 8-30 mm high (at
  most 1.2 times their short sigma), any orientation; each carries a fold riding on it with
  ``fold_probability`` (the fold crosses the bump's centre: pulling the bump removes it);
- 1-8 permanent wrinkles anywhere: ``near_edge_probability`` of them lie along an edge (5 mm-4 cm inside
  it), ``near_bump_probability`` just outside a bump (tangent to its 3-3.5 sigma ellipse: close, but not
  riding on it), the rest anywhere; ``curved_probability`` of those 8 cm or longer are arcs bulging 5-10%
  of their length (at most 2 cm); no two closer than 1.5 cm;
- every texture (``textures``), base albedo 0.15-0.9 (dark cloths included), contrast by texture (stripes up
  to +-30%, prints up to 70%, plaid lines 10-40%), table albedo 0.25-0.6;
- lamps moved by up to ``light_jitter``, of unequal power (lamp 2 at 70-130% of lamp 1) with
  ``unequal_lamps_probability``, ambient 0-5%; depth noise x0.7-1.5, image noise 0.3-3%, clustered dropouts
  (5-30 per frame) with ``dropout_probability``.

Every draw is valid by construction (the result goes through the same validation as a file; a rule it could
break is checked while drawing, and a feature that does not fit is drawn again).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .geometry import Pose2D, along, polyline_distance
from .scenario import (TEXTURES, Bump, FaultSpec, LightSetup, Scenario, Sensors, Wrinkle, validate_dict)

WORK_AREA = ((-0.30, -0.25), (0.30, 0.25))  # the sim profile's (drivers.rig.Rig's default)
RIDING_CLEARANCE = 3.0  # bump sigmas a permanent wrinkle keeps from every bump (riding is <= 2.5)
WRINKLE_GAP = 0.015  # m between two wrinkles
EDGE_GAP = 0.005  # m: a wrinkle's points stay this far inside the cloth's edge
CONTRAST = {"none": (0.0, 0.0), "weave": (0.02, 0.12), "stripes": (0.05, 0.30), "print": (0.10, 0.70),
            "plaid": (0.10, 0.40)}
PERIOD = {"stripes": (0.008, 0.03), "plaid": (0.015, 0.04)}


class _Draw:
    """The random stream and the cloth being drawn."""

    def __init__(self, seed: int, work_area) -> None:
        self.rng = np.random.default_rng(seed)
        self.area = (np.asarray(work_area[0], float), np.asarray(work_area[1], float))

    def u(self, r) -> float:
        return float(self.rng.uniform(*r))


def _place_cloth(d: _Draw, size_range, max_angle_deg: float, overhang: float) -> tuple[tuple, Pose2D]:
    """Size, then angle (shrunk until the turned cloth fits), then an offset where it fits."""
    lo, hi = d.area[0] - overhang, d.area[1] + overhang
    room = hi - lo
    w = round(min(d.u(size_range[0]), room[0]), 3)
    h = round(min(d.u(size_range[1]), room[1]), 3)
    angle = np.radians(d.u((-max_angle_deg, max_angle_deg)))
    while True:
        c, s = abs(np.cos(angle)), abs(np.sin(angle))
        box = np.array([w * c + h * s, w * s + h * c])
        if np.all(box <= room + 1e-9) or abs(angle) < np.radians(0.1):
            break
        angle *= 0.8
    angle = round(float(angle), 5) if np.all(box <= room + 1e-9) else 0.0
    box = np.array([w * abs(np.cos(angle)) + h * abs(np.sin(angle)), w * abs(np.sin(angle)) + h * abs(np.cos(angle))])
    centre = (lo + hi) / 2
    slack = np.maximum(room - box - 0.0002, 0.0) / 2  # (less the offset's rounding)
    offset = centre + np.array([d.u((-slack[0], slack[0])), d.u((-slack[1], slack[1]))])
    return (w, h), Pose2D((round(float(offset[0]), 4), round(float(offset[1]), 4)), angle)


class _Cloth:
    """Where features may go: on the posed cloth, inside the work area."""

    def __init__(self, size, pose: Pose2D, area) -> None:
        self.half = np.array(size) / 2
        self.pose = pose
        self.area = area

    def fits(self, pts, margin_u, margin_v=None) -> bool:
        pts = np.atleast_2d(np.asarray(pts, float))
        margin_v = margin_u if margin_v is None else margin_v
        uv = self.pose.to_local(pts)
        on = np.all(np.abs(uv[:, 0]) <= self.half[0] - margin_u) and np.all(np.abs(uv[:, 1]) <= self.half[1] - margin_v)
        inside = np.all(pts >= self.area[0] + 0.005) and np.all(pts <= self.area[1] - 0.005)
        return bool(on and inside)


def _mahalanobis(b: Bump, pts: np.ndarray) -> np.ndarray:
    c, s = np.cos(b.angle), np.sin(b.angle)
    dx, dy = pts[:, 0] - b.center[0], pts[:, 1] - b.center[1]
    return np.hypot((c * dx + s * dy) / b.sigma[0], (-s * dx + c * dy) / b.sigma[1])


def _bumps(d: _Draw, cloth: _Cloth, count: int, height_range, sigma_range) -> list[Bump]:
    out: list[Bump] = []
    for _ in range(200):
        if len(out) >= count:
            break
        s_long = d.u(sigma_range)
        s_short = max(0.012, s_long * (d.u((0.8, 1.0)) if d.rng.random() < 0.35 else d.u((0.35, 0.8))))
        s_long = max(s_long, s_short)
        height = min(d.u(height_range), 1.2 * s_short)
        angle = d.u((0.0, np.pi))
        rel = angle - cloth.pose.angle  # the footprint's extent along the cloth's sides
        ext_u = np.hypot(s_long * np.cos(rel), s_short * np.sin(rel))
        ext_v = np.hypot(s_long * np.sin(rel), s_short * np.cos(rel))
        room = cloth.half - 1.5 * np.array([ext_u, ext_v])
        if np.any(room < 0.01):
            continue
        centre = cloth.pose.to_table(np.array([d.u((-room[0], room[0])), d.u((-room[1], room[1]))]))
        if not cloth.fits(centre, 0.0):
            continue
        if any(np.hypot(*(centre - b.center)) < 2.0 * (s_long + max(b.sigma)) for b in out):
            continue
        out.append(Bump((round(float(centre[0]), 4), round(float(centre[1]), 4)),
                        (round(s_long, 4), round(s_short, 4)), round(angle, 5), round(height, 4)))
    return out


def _arc(p0: np.ndarray, p1: np.ndarray, sag: float, n: int = 13) -> np.ndarray:
    """A circular arc from p0 to p1 bulging ``sag`` to the left of p0 -> p1 (negative: to the right)."""
    chord = p1 - p0
    L = float(np.hypot(*chord))
    normal = np.array([-chord[1], chord[0]]) / L
    t = np.linspace(-1.0, 1.0, n)
    # exact circle through the ends with sagitta |sag|: offset at chord position x is sqrt(R^2 - x^2) - (R - s)
    R = (L ** 2 / 4 + sag ** 2) / (2 * abs(sag))
    x = t * L / 2
    off = np.sign(sag) * (np.sqrt(np.maximum(R ** 2 - x ** 2, 0.0)) - (R - abs(sag)))
    return (p0 + p1) / 2 + x[:, None] * (chord / L) + off[:, None] * normal


def _rounded(path: np.ndarray) -> tuple[tuple[float, float], ...]:
    return tuple((round(float(x), 4), round(float(y), 4)) for x, y in path)


def _clear_of(path: np.ndarray, others: list[np.ndarray], gap: float) -> bool:
    pts = along(path, np.linspace(0, 1, 40))
    return all(polyline_distance(pts, o)[0].min() >= gap for o in others)


def _permanent_wrinkles(d: _Draw, cloth: _Cloth, bumps: list[Bump], taken: list[np.ndarray], count: int, *,
                        height_range, width_range, length_range, near_edge: float, near_bump: float,
                        curved: float) -> list[Wrinkle]:
    out: list[Wrinkle] = []
    for _ in range(600):
        if len(out) >= count:
            break
        length = min(d.u(length_range), 0.8 * 2 * float(cloth.half.min()))
        kind = d.rng.random()
        if kind < near_edge:  # along one of the cloth's sides, 5 mm - 4 cm inside it
            side = int(d.rng.integers(4))
            axis = side % 2  # 0: the sides at u = +-hx, 1: at v = +-hy
            sign = 1.0 if side < 2 else -1.0
            inset = d.u((EDGE_GAP, 0.04))
            mid_local = np.zeros(2)
            mid_local[axis] = sign * (cloth.half[axis] - inset)
            mid_local[1 - axis] = d.u((-cloth.half[1 - axis], cloth.half[1 - axis]))
            angle_local = (np.pi / 2 if axis == 0 else 0.0) + d.u((-0.35, 0.35))
            mid = cloth.pose.to_table(mid_local)
            angle = angle_local + cloth.pose.angle
        elif kind < near_edge + near_bump and bumps:  # tangent to a bump's 3-3.5 sigma ellipse
            b = bumps[int(d.rng.integers(len(bumps)))]
            phi, r = d.u((0.0, 2 * np.pi)), d.u((RIDING_CLEARANCE + 0.05, RIDING_CLEARANCE + 0.5))
            c, s = np.cos(b.angle), np.sin(b.angle)
            a1, a2 = np.array([c, s]), np.array([-s, c])
            mid = np.asarray(b.center) + r * (b.sigma[0] * np.cos(phi) * a1 + b.sigma[1] * np.sin(phi) * a2)
            tangent = -b.sigma[0] * np.sin(phi) * a1 + b.sigma[1] * np.cos(phi) * a2
            angle = float(np.arctan2(tangent[1], tangent[0]))
        else:
            mid = cloth.pose.to_table(np.array([d.u((-cloth.half[0], cloth.half[0])),
                                                d.u((-cloth.half[1], cloth.half[1]))]))
            angle = d.u((0.0, np.pi))
        half = 0.5 * length * np.array([np.cos(angle), np.sin(angle)])
        p0, p1 = mid - half, mid + half
        path = np.array([p0, p1])
        if length >= 0.08 and d.rng.random() < curved:
            sag = min(0.02, d.u((0.05, 0.10)) * length) * (1.0 if d.rng.random() < 0.5 else -1.0)
            path = _arc(p0, p1, sag)
        path = np.array(_rounded(path))
        if np.hypot(*(path[-1] - path[0])) < 0.01 or not cloth.fits(path, EDGE_GAP):
            continue
        samples = along(path, np.linspace(0, 1, 64))
        if any(_mahalanobis(b, samples).min() < RIDING_CLEARANCE for b in bumps):
            continue
        if not _clear_of(path, taken, WRINKLE_GAP):
            continue
        taken.append(path)
        pts = _rounded(path)
        out.append(Wrinkle(pts[0], pts[-1], round(d.u(height_range), 5), round(d.u(width_range), 4),
                           tuple(pts[1:-1])))
    return out


def _folds(d: _Draw, cloth: _Cloth, bumps: list[Bump], probability: float, taken: list[np.ndarray]
           ) -> list[Wrinkle]:
    """Folds riding on bumps: through the centre, roughly along the long axis, within the bump."""
    out = []
    for b in bumps:
        if d.rng.random() >= probability:
            continue
        length = min(d.u((0.03, 0.08)), 3.0 * b.sigma[0])
        angle = b.angle + d.u((-0.5, 0.5))
        half = 0.5 * length * np.array([np.cos(angle), np.sin(angle)])
        path = np.array(_rounded(np.array([np.asarray(b.center) - half, np.asarray(b.center) + half])))
        if not cloth.fits(path, EDGE_GAP) or not _clear_of(path, taken, WRINKLE_GAP):
            continue
        taken.append(path)
        pts = _rounded(path)
        out.append(Wrinkle(pts[0], pts[1], round(d.u((0.0015, 0.004)), 5), round(d.u((0.004, 0.008)), 4)))
    return out


def random_scenario(
    seed: int,
    *,
    n_wrinkles: tuple[int, int] = (1, 8),
    n_bumps: tuple[int, int] = (0, 3),
    cloth_size: tuple[tuple[float, float], tuple[float, float]] = ((0.40, 0.60), (0.30, 0.50)),
    max_angle_deg: float = 15.0,
    overhang: float = 0.0,
    work_area: tuple[tuple[float, float], tuple[float, float]] = WORK_AREA,
    wrinkle_height: tuple[float, float] = (0.001, 0.006),
    wrinkle_width: tuple[float, float] = (0.004, 0.012),
    wrinkle_length: tuple[float, float] = (0.05, 0.30),
    bump_height: tuple[float, float] = (0.008, 0.03),
    bump_sigma: tuple[float, float] = (0.015, 0.06),
    fold_probability: float = 0.4,
    near_edge_probability: float = 0.25,
    near_bump_probability: float = 0.2,
    curved_probability: float = 0.3,
    textures: tuple[str, ...] = TEXTURES,
    albedo_base: tuple[float, float] = (0.15, 0.9),
    unequal_lamps_probability: float = 0.5,
    dropout_probability: float = 0.3,
    image_noise: tuple[float, float] = (0.003, 0.03),
    depth_noise_scale: tuple[float, float] = (0.7, 1.5),
    light_jitter: float = 0.12,
    faults: tuple[FaultSpec, ...] = (),
) -> Scenario:
    """A valid scenario drawn from ``seed`` (same seed, same scenario), from the envelope of the module
    docstring; each ``(lo, hi)`` range is sampled uniformly, each probability per feature."""
    d = _Draw(seed, work_area)
    size, pose = _place_cloth(d, cloth_size, max_angle_deg, overhang)
    cloth = _Cloth(size, pose, d.area)
    bumps = _bumps(d, cloth, int(d.rng.integers(n_bumps[0], n_bumps[1] + 1)), bump_height, bump_sigma)
    taken: list[np.ndarray] = []
    folds = _folds(d, cloth, bumps, fold_probability, taken)
    wrinkles = _permanent_wrinkles(
        d, cloth, bumps, taken, int(d.rng.integers(n_wrinkles[0], n_wrinkles[1] + 1)),
        height_range=wrinkle_height, width_range=wrinkle_width, length_range=wrinkle_length,
        near_edge=near_edge_probability, near_bump=near_bump_probability, curved=curved_probability)
    texture = str(d.rng.choice(textures))
    period = round(d.u(PERIOD[texture]), 4) if texture in PERIOD else None
    base = LightSetup()
    positions = []
    for p in base.positions:
        q = np.array(p) + d.rng.uniform(-light_jitter, light_jitter, 3)
        q[2] = np.clip(q[2], 0.08, 0.35)
        positions.append(tuple(round(float(c), 4) for c in q))
    power = d.u((0.18, 0.35))
    powers = (round(power, 4), round(power * d.u((0.7, 1.3)), 4)) if d.rng.random() < unequal_lamps_probability \
        else round(power, 4)
    blobs = int(d.rng.integers(5, 31)) if d.rng.random() < dropout_probability else 0
    scenario = Scenario(
        cloth_size=size, seed=int(seed), pose=pose, albedo_base=round(d.u(albedo_base), 3), texture=texture,
        contrast=round(d.u(CONTRAST[texture]), 3) if texture != "none" else Scenario.contrast, period=period,
        table_albedo=round(d.u((0.25, 0.6)), 3), bumps=tuple(bumps), wrinkles=tuple(folds + wrinkles),
        sensors=Sensors(depth_noise_scale=round(d.u(depth_noise_scale), 3), image_noise=round(d.u(image_noise), 4),
                        dropout_blobs=blobs),
        lights=LightSetup(positions=tuple(positions), power=powers, ambient=round(d.u((0.0, 0.05)), 4)),
        faults=tuple(faults), source=f"<random_scenario seed={seed}>",
    )
    # round-trip through validation so a random scenario is exactly as valid as a file
    return replace(validate_dict(scenario.to_dict(), scenario.source), source=scenario.source)
