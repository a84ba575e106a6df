"""An independent renderer of recorded scans (``ironing-scan/1``), for training and for the generalisation check.

It shares no code with ``drivers/`` (it must not import it): its own height field, its own shading and noise
models, its own textures, so a pipeline that works on both this renderer's scans and the simulator's is not
tuned to either. Plain numpy + OpenCV.

Scene model (all in the table frame, metres):

- The table is the plane z = 0 with a faint grain texture; the cloth a rotated rectangle of thickness
  0.3-1 mm with one of the textures ``plain``, ``weave``, ``stripes``, ``print``, ``check``, ``plaid``.
- Bumps are smooth anisotropic Gaussians; wrinkles are sharp ridges along a segment or, curved, along a
  circular arc (a triangular-ish or narrow Gaussian cross-section, tapered over the last centimetre of each
  end). A wrinkle may be placed on a bump on purpose (``on_bump``: not a permanent wrinkle, the analysis
  must keep it under threshold).
- Depth frames come from a camera about 0.8 m above the table whose look-at point circles the table centre
  (both mount axes turn together); Kinect-like noise (axial sigma growing with depth and incidence), 1/8 px
  disparity quantisation, holes, and a slightly mis-calibrated recorded pose.
- Light images: Lambertian point lights on two adjacent sides, inverse-square fall-off, vignetting, a weak
  specular lobe, ambient light, shot + read noise, 8-bit or 16-bit, gray or BGR.

Conditions of cloths as they come (issue 13), each drawn in this renderer's own way (``CONDITIONS``):

- ``dark``: base albedo 0.15-0.3;
- ``striped``: stripes of +-10-30% relative contrast around the base, 0.8-3 cm period, sharp or soft;
- ``plaid``: a tartan of thin dark lines (1-3 mm, Gaussian-edged) in two directions along the cloth, with
  different periods (1.2-4 cm) and a second, fainter family of wider bands;
- ``print``: high-contrast motifs (60-90% darker);
- ``subtle``: permanent wrinkles 1.0-1.5 mm high;
- ``curved``: wrinkles of 8 cm or more bent into circular arcs bulging 1-2 cm (5-10% of their length);
- ``askew``: a smaller cloth (36-50 x 28-40 cm) turned 5-15 deg and shifted up to 5 cm, so its edge and
  the bare table enter the work area;
- ``unequal_lamps``: one exposure for both lamps, lamp 2 at 70-130% of lamp 1's power;
- ``ambient``: room light 6-15% of the lamps' level;
- ``dropouts``: dark or shiny spots fixed on the cloth (no reading in any frame) plus clustered holes that
  change from frame to frame.

A random scene mixes them in (each with its own probability); ``render(..., conditions=[...])`` asks for
exactly those. They are drawn from their own random stream, so a scene without a condition is the scene
this renderer drew before conditions existed.

``render(seed, out_dir, **overrides)`` writes a scan directory plus ``truth.json`` (cloth with its outline,
bumps, wrinkles with their polylines and lengths, in the table frame, and the conditions drawn),
``truth_height.npy`` (the true height on a 1 mm grid over the work area) and ``label.png`` (wrinkle pixels
of the light images, non-zero). Run as a script to write many scenes::

    python bench/alt_render.py OUT_DIR --count 30 --seed 0 [--condition plaid]
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
import yaml

WORK_AREA = ((-0.3, -0.25), (0.3, 0.25))
FINE = 0.0005  # height-field sampling step of the renderer (m)
EXTENT = ((-0.45, -0.40), (0.45, 0.40))  # region covered by the fine height field
TEXTURES = ("plain", "weave", "stripes", "print", "check")  # the random draw's choices (plaid: a condition)
CONDITIONS = ("dark", "striped", "plaid", "print", "subtle", "curved", "askew", "unequal_lamps", "ambient",
              "dropouts")
# probability of each condition in a random scene; striped / plaid / print replace the texture (one at most)
MIX = {"dark": 0.2, "striped": 0.15, "plaid": 0.15, "print": 0.15, "subtle": 0.15, "curved": 0.25,
       "askew": 0.25, "unequal_lamps": 0.3, "ambient": 0.2, "dropouts": 0.25}
TEXTURE_CONDITIONS = ("striped", "plaid", "print")


@dataclass
class Scene:
    cloth_center: tuple
    cloth_size: tuple
    cloth_angle: float
    thickness: float
    texture: str
    bumps: list = field(default_factory=list)  # dicts: center, sigma, angle, height
    wrinkles: list = field(default_factory=list)  # dicts: p0, p1, height, width, profile, on_bump[, polyline]
    conditions: tuple = ()  # names from CONDITIONS this scene was drawn with


def draw_conditions(crng: np.random.Generator) -> tuple:
    """A random mix of conditions (see ``MIX``)."""
    out = [c for c in CONDITIONS if c not in TEXTURE_CONDITIONS and crng.random() < MIX[c]]
    u = crng.random()
    for c in TEXTURE_CONDITIONS:
        if u < MIX[c]:
            out.append(c)
            break
        u -= MIX[c]
    return tuple(c for c in CONDITIONS if c in out)


# ----------------------------------------------------------------------------------------- scene sampling
def _inside_cloth(scene: Scene, p, margin: float) -> bool:
    c, s = math.cos(-scene.cloth_angle), math.sin(-scene.cloth_angle)
    dx, dy = p[0] - scene.cloth_center[0], p[1] - scene.cloth_center[1]
    lx, ly = c * dx - s * dy, s * dx + c * dy
    return abs(lx) <= scene.cloth_size[0] / 2 - margin and abs(ly) <= scene.cloth_size[1] / 2 - margin


def _bump_distance(b: dict, p) -> float:
    """Mahalanobis distance of point p from bump b."""
    c, s = math.cos(b["angle"]), math.sin(b["angle"])
    dx, dy = p[0] - b["center"][0], p[1] - b["center"][1]
    u, v = c * dx + s * dy, -s * dx + c * dy
    return math.hypot(u / b["sigma"][0], v / b["sigma"][1])


def random_scene(rng: np.random.Generator, texture: str | None = None, n_bumps: int | None = None,
                 n_wrinkles: int | None = None, fold_on_bump: bool | None = None, conditions: tuple = (),
                 crng: np.random.Generator | None = None) -> Scene:
    """A random cloth: size, pose, texture, 0-3 bumps, 1-4 wrinkles kept apart from the bumps; ``conditions``
    (drawn from ``crng``) change the cloth's pose, texture, wrinkle heights and shapes."""
    crng = crng if crng is not None else np.random.default_rng(0)
    size = (float(rng.uniform(0.36, 0.58)), float(rng.uniform(0.30, 0.48)))
    scene = Scene(cloth_center=(float(rng.uniform(-0.02, 0.02)), float(rng.uniform(-0.02, 0.02))),
                  cloth_size=size, cloth_angle=float(rng.uniform(-0.12, 0.12)),
                  thickness=float(rng.uniform(0.0003, 0.001)),
                  texture=texture or str(rng.choice(TEXTURES)), conditions=tuple(conditions))
    if "askew" in conditions:
        scene.cloth_size = (float(crng.uniform(0.36, 0.50)), float(crng.uniform(0.28, 0.40)))
        scene.cloth_angle = float(crng.choice([-1, 1]) * math.radians(crng.uniform(5, 15)))
        scene.cloth_center = (float(crng.uniform(-0.05, 0.05)), float(crng.uniform(-0.05, 0.05)))
    for c in TEXTURE_CONDITIONS:
        if c in conditions:
            scene.texture = {"striped": "stripes"}.get(c, c)
    nb = int(rng.integers(0, 4)) if n_bumps is None else n_bumps
    for _ in range(200):
        if len(scene.bumps) >= nb:
            break
        sig = sorted([float(rng.uniform(0.02, 0.05)), float(rng.uniform(0.02, 0.05))], reverse=True)
        if rng.random() < 0.4:  # round
            sig = [sig[0], sig[0] * float(rng.uniform(0.85, 1.0))]
        b = {"center": [float(rng.uniform(-0.2, 0.2)), float(rng.uniform(-0.15, 0.15))], "sigma": sig,
             "angle": float(rng.uniform(-math.pi / 2, math.pi / 2)), "height": float(rng.uniform(0.008, 0.025))}
        if not _inside_cloth(scene, b["center"], 2.2 * sig[0]):
            continue
        if any(math.dist(b["center"], o["center"]) < 2.5 * (sig[0] + o["sigma"][0]) for o in scene.bumps):
            continue
        scene.bumps.append(b)
    nw = int(rng.integers(1, 5)) if n_wrinkles is None else n_wrinkles
    for _ in range(400):
        if len(scene.wrinkles) >= nw:
            break
        length = float(rng.uniform(0.06, 0.2))
        ang = float(rng.uniform(0, math.pi))
        c = (float(rng.uniform(-0.22, 0.22)), float(rng.uniform(-0.18, 0.18)))
        d = (math.cos(ang) * length / 2, math.sin(ang) * length / 2)
        p0, p1 = (c[0] - d[0], c[1] - d[1]), (c[0] + d[0], c[1] + d[1])
        if not (_inside_cloth(scene, p0, 0.03) and _inside_cloth(scene, p1, 0.03)):
            continue
        pts = [(p0[0] + t * (p1[0] - p0[0]), p0[1] + t * (p1[1] - p0[1])) for t in np.linspace(0, 1, 9)]
        if any(min(_bump_distance(b, p) for p in pts) < 3.2 for b in scene.bumps):
            continue
        if any(_segment_distance(p, w["p0"], w["p1"]) < 0.04 for w in scene.wrinkles for p in pts):
            continue
        w = _wrinkle(rng, p0, p1, on_bump=False)
        if "subtle" in conditions:
            w["height"] = float(crng.uniform(0.001, 0.0015))
        if "curved" in conditions and length >= 0.08:
            _bend(w, scene, crng)
        scene.wrinkles.append(w)
    want_fold = (rng.random() < 0.3) if fold_on_bump is None else fold_on_bump
    if want_fold and scene.bumps:
        b = scene.bumps[int(rng.integers(0, len(scene.bumps)))]
        ang = b["angle"] + float(rng.uniform(-0.5, 0.5))
        length = float(rng.uniform(0.04, 0.08))
        d = (math.cos(ang) * length / 2, math.sin(ang) * length / 2)
        c = b["center"]
        scene.wrinkles.append(_wrinkle(rng, (c[0] - d[0], c[1] - d[1]), (c[0] + d[0], c[1] + d[1]), on_bump=True))
    return scene


def _wrinkle(rng, p0, p1, on_bump: bool) -> dict:
    return {"p0": [float(p0[0]), float(p0[1])], "p1": [float(p1[0]), float(p1[1])],
            "height": float(rng.uniform(0.0015, 0.004)), "width": float(rng.uniform(0.004, 0.009)),
            "profile": str(rng.choice(["crease", "gauss"])), "on_bump": on_bump}


def _bend(w: dict, scene: Scene, crng: np.random.Generator) -> None:
    """Bend wrinkle ``w`` into a circular arc through its ends, bulging 5-10% of its length (1-2 cm at most),
    to whichever side keeps it on the cloth and off the bumps; left straight if neither does."""
    a, b = np.array(w["p0"]), np.array(w["p1"])
    chord = float(np.hypot(*(b - a)))
    sag = min(0.02, max(0.01, float(crng.uniform(0.05, 0.10)) * chord))
    radius = (chord ** 2 / 4 + sag ** 2) / (2 * sag)
    half = math.asin(min(1.0, chord / 2 / radius))
    mid, n = (a + b) / 2, np.array([-(b - a)[1], (b - a)[0]]) / chord
    for side in (1.0, -1.0) if crng.random() < 0.5 else (-1.0, 1.0):
        centre = mid - side * n * (radius - sag)
        phi0 = math.atan2(*(mid + side * n * sag - centre)[::-1])
        # from a to b around the arc: angles phi0 -+ half, ordered so the first point is a
        phis = np.linspace(phi0 - half, phi0 + half, 33)
        arc = centre + radius * np.stack([np.cos(phis), np.sin(phis)], -1)
        if np.linalg.norm(arc[0] - a) > np.linalg.norm(arc[-1] - a):
            arc = arc[::-1]
        arc[0], arc[-1] = a, b
        if all(_inside_cloth(scene, p, 0.02) for p in arc) and \
                all(min(_bump_distance(bm, p) for p in arc) >= 3.2 for bm in scene.bumps):
            w["polyline"] = arc.tolist()
            return


def _polyline(w: dict) -> np.ndarray:
    """The wrinkle's centre line (M, 2): its arc, or its two ends."""
    return np.array(w.get("polyline") or [w["p0"], w["p1"]], float)


def _arc_length(line: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(line, axis=0), axis=1)))


def _segment_distance(p, a, b) -> float:
    ax, ay = b[0] - a[0], b[1] - a[1]
    t = max(0.0, min(1.0, ((p[0] - a[0]) * ax + (p[1] - a[1]) * ay) / max(ax * ax + ay * ay, 1e-12)))
    return math.hypot(p[0] - a[0] - t * ax, p[1] - a[1] - t * ay)


# ----------------------------------------------------------------------------------------- fields
def _grid(step: float, extent=EXTENT):
    xs = np.arange(extent[0][0], extent[1][0] + 1e-9, step, dtype=np.float32)
    ys = np.arange(extent[0][1], extent[1][1] + 1e-9, step, dtype=np.float32)
    return np.meshgrid(xs, ys)


def _cloth_mask(scene: Scene, X, Y) -> np.ndarray:
    c, s = math.cos(-scene.cloth_angle), math.sin(-scene.cloth_angle)
    dx, dy = X - scene.cloth_center[0], Y - scene.cloth_center[1]
    lx, ly = c * dx - s * dy, s * dx + c * dy
    # a soft 1 mm edge so the cloth boundary is a ramp, not a cliff
    e = np.minimum(scene.cloth_size[0] / 2 - np.abs(lx), scene.cloth_size[1] / 2 - np.abs(ly))
    return np.clip(e / 0.001 + 0.5, 0, 1).astype(np.float32)


def _curve_coordinates(line: np.ndarray, X, Y, reach: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For the grid points within ``reach`` of a curved centre line: a mask, their distance to the line and
    the arc length of their nearest point on it, by nearest neighbour among samples every 0.2 mm."""
    from scipy.spatial import cKDTree

    seg = np.linalg.norm(np.diff(line, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    s_dense = np.linspace(0.0, cum[-1], max(2, int(cum[-1] / 0.0002) + 1))
    dense = np.stack([np.interp(s_dense, cum, line[:, 0]), np.interp(s_dense, cum, line[:, 1])], -1)
    lo, hi = line.min(axis=0) - reach, line.max(axis=0) + reach
    mask = (X >= lo[0]) & (X <= hi[0]) & (Y >= lo[1]) & (Y <= hi[1])
    d, k = cKDTree(dense).query(np.stack([X[mask], Y[mask]], -1))
    return mask, d, s_dense[k]


def _wrinkle_height(w: dict, X, Y) -> np.ndarray:
    if "polyline" in w:  # curved: distance and arc length from the nearest sample of the arc
        line = _polyline(w)
        L = _arc_length(line)
        mask, d_m, s_m = _curve_coordinates(line, X, Y, w["width"])
        d = np.full(X.shape, np.inf, np.float32)
        s = np.zeros(X.shape, np.float32)
        d[mask], s[mask] = d_m, s_m
    else:
        a, b = np.array(w["p0"], np.float32), np.array(w["p1"], np.float32)
        ab = b - a
        L = float(np.hypot(*ab))
        t = ((X - a[0]) * ab[0] + (Y - a[1]) * ab[1]) / (L * L)
        s = t * L  # arc length along the wrinkle
        d = np.abs((X - a[0]) * ab[1] - (Y - a[1]) * ab[0]) / L
    taper = np.clip(np.minimum(s, L - s) / 0.01, 0, 1)
    taper = np.sin(taper * math.pi / 2) ** 2
    half = w["width"] / 2
    if w["profile"] == "crease":
        prof = np.clip(1 - d / half, 0, 1) ** 1.6
    else:
        prof = np.exp(-0.5 * (d / (half / 2.0)) ** 2)
    return (w["height"] * prof * taper).astype(np.float32)


def height_field(scene: Scene, X, Y) -> np.ndarray:
    """True surface height (m) on the grid X, Y: table 0, cloth thickness, bumps and wrinkles on the cloth."""
    m = _cloth_mask(scene, X, Y)
    h = np.full(X.shape, scene.thickness, np.float32)
    for b in scene.bumps:
        c, s = math.cos(b["angle"]), math.sin(b["angle"])
        dx, dy = X - b["center"][0], Y - b["center"][1]
        u, v = c * dx + s * dy, -s * dx + c * dy
        h += b["height"] * np.exp(-0.5 * ((u / b["sigma"][0]) ** 2 + (v / b["sigma"][1]) ** 2))
    for w in scene.wrinkles:
        h += _wrinkle_height(w, X, Y)
    return h * m


def _plaid(scene: Scene, crng: np.random.Generator, X, Y, base: float) -> np.ndarray:
    """A tartan printed along the cloth: thin dark lines with Gaussian edges in the cloth's two directions
    (each its own period and phase), and fainter wide bands in between."""
    c, s = math.cos(scene.cloth_angle), math.sin(scene.cloth_angle)
    u = (X - scene.cloth_center[0]) * c + (Y - scene.cloth_center[1]) * s
    v = -(X - scene.cloth_center[0]) * s + (Y - scene.cloth_center[1]) * c
    shade = np.ones(X.shape, np.float32)
    depth = float(crng.uniform(0.2, 0.45))
    for coord in (u, v):
        period = float(crng.uniform(0.012, 0.04))
        phase = float(crng.uniform(0, period))
        width = float(crng.uniform(0.001, 0.003))
        off = np.abs((coord - phase + period / 2) % period - period / 2)
        shade *= 1 - depth * np.exp(-0.5 * (off / (width / 2.355)) ** 2)  # FWHM = width
        band = 0.5 + 0.5 * np.cos(2 * math.pi * (coord - phase) / period - math.pi)
        shade *= 1 - 0.06 * band
    return (base * shade).astype(np.float32)


def albedo_field(scene: Scene, rng: np.random.Generator, X, Y, crng: np.random.Generator | None = None
                 ) -> np.ndarray:
    """Reflectance of cloth and table on the grid; the table's own grain cancels in the reference."""
    crng = crng if crng is not None else np.random.default_rng(0)
    table = 0.55 + 0.03 * np.sin(X * 180 + 2 * np.sin(Y * 40))
    base = float(rng.uniform(0.35, 0.85))
    if "dark" in scene.conditions:
        base = float(crng.uniform(0.15, 0.3))
    tex = scene.texture
    ang = float(rng.uniform(0, math.pi))
    u = X * math.cos(ang) + Y * math.sin(ang)
    if tex == "plaid":
        cl = _plaid(scene, crng, X, Y, base)
    elif tex == "stripes" and "striped" in scene.conditions:  # +-10-30% around the base
        period = float(crng.uniform(0.008, 0.03))
        rel = float(crng.uniform(0.1, 0.3))
        wave = np.sin(2 * math.pi * u / period)
        sq = np.tanh(wave * float(crng.choice([2.0, 30.0])))  # soft or sharp edges
        cl = base * (1 + rel * sq)
    elif tex == "plain":
        cl = np.full(X.shape, base, np.float32)
    elif tex == "weave":
        cl = base * (1 + 0.06 * np.sin(X * 2 * math.pi / 0.0015) * np.sin(Y * 2 * math.pi / 0.0015))
    elif tex == "stripes":
        period = float(rng.uniform(0.008, 0.03))
        duty = float(rng.uniform(0.2, 0.6))
        contrast = float(rng.uniform(0.25, 0.6))
        phase = (u / period) % 1.0
        if rng.random() < 0.5:
            sq = (phase < duty).astype(np.float32)
            sq = cv2.GaussianBlur(sq, (0, 0), 0.6)
        else:
            sq = 0.5 + 0.5 * np.sin(2 * math.pi * u / period)
        cl = base * (1 - contrast * sq)
    elif tex == "check":
        period = float(rng.uniform(0.01, 0.03))
        v = -X * math.sin(ang) + Y * math.cos(ang)
        sq = ((np.floor(u / period) + np.floor(v / period)) % 2).astype(np.float32)
        cl = base * (1 - float(rng.uniform(0.2, 0.5)) * cv2.GaussianBlur(sq, (0, 0), 0.6))
    else:  # print: random motifs (discs, rings, thin lines) in a second colour
        cl = np.full(X.shape, base, np.float32)
        img = np.zeros(X.shape, np.uint8)
        sx, sy = X.shape[1] / (EXTENT[1][0] - EXTENT[0][0]), X.shape[0] / (EXTENT[1][1] - EXTENT[0][1])
        for _ in range(int(rng.integers(25, 70))):
            cx = int((rng.uniform(-0.3, 0.3) - EXTENT[0][0]) * sx)
            cy = int((rng.uniform(-0.25, 0.25) - EXTENT[0][1]) * sy)
            kind = rng.integers(0, 3)
            r = int(rng.uniform(0.005, 0.025) * sx)
            if kind == 0:
                cv2.circle(img, (cx, cy), r, 255, -1, cv2.LINE_AA)
            elif kind == 1:
                cv2.circle(img, (cx, cy), r, 255, max(2, r // 4), cv2.LINE_AA)
            else:
                a2 = rng.uniform(0, math.pi)
                dx, dy = int(2.5 * r * math.cos(a2)), int(2.5 * r * math.sin(a2))
                cv2.line(img, (cx - dx, cy - dy), (cx + dx, cy + dy), 255, max(2, r // 5), cv2.LINE_AA)
        strength = float(rng.uniform(0.25, 0.55))
        if "print" in scene.conditions:
            strength = float(crng.uniform(0.6, 0.9))
        cl = cl * (1 - strength * img.astype(np.float32) / 255)
    cl = cl * (1 + 0.02 * rng.standard_normal(X.shape).astype(np.float32))
    m = _cloth_mask(scene, X, Y)
    return (m * cl + (1 - m) * table).astype(np.float32)


# ----------------------------------------------------------------------------------------- cameras
def look_at(eye, target, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    """T_table_camera (OpenCV camera: x right, y down, z forward) at eye looking at target."""
    eye, target = np.asarray(eye, float), np.asarray(target, float)
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, np.asarray(up, float))
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, y, z, eye
    return T


def _small_rotation(rng, sigma_rad: float) -> np.ndarray:
    rvec = rng.standard_normal(3) * sigma_rad
    R, _ = cv2.Rodrigues(rvec)
    return R


class FieldSampler:
    """Bilinear samples of fine-grid fields at table xy, through cv2.remap."""

    def __init__(self, step: float, extent=EXTENT):
        self.step, self.x0, self.y0 = step, extent[0][0], extent[0][1]

    def __call__(self, field_img: np.ndarray, x: np.ndarray, y: np.ndarray, border=0.0) -> np.ndarray:
        mx = ((x - self.x0) / self.step).astype(np.float32)
        my = ((y - self.y0) / self.step).astype(np.float32)
        return cv2.remap(field_img, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=border)


def intersect(H: np.ndarray, sampler: FieldSampler, K: np.ndarray, T: np.ndarray, w: int, h: int):
    """Ray / height-field intersection for every pixel: returns table points (h, w, 3) and z-depth."""
    u, v = np.meshgrid(np.arange(w, dtype=np.float32), np.arange(h, dtype=np.float32))
    d_cam = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones_like(u)], -1)
    d = d_cam @ T[:3, :3].T.astype(np.float32)
    o = T[:3, 3].astype(np.float32)
    t = (0.0 - o[2]) / d[..., 2]  # z-depth, since d_cam has unit z
    for _ in range(7):  # fixed-point iteration onto the surface, enough for slopes below ~0.5
        p = o + t[..., None] * d
        z = sampler(H, p[..., 0], p[..., 1])
        t = (z - o[2]) / d[..., 2]
    p = o + t[..., None] * d
    return p, t


def render_depth(H, sampler, K, T, rng, w=640, h=480, noise=1.0, hole_fraction=0.01, dropouts=None):
    """``dropouts``: (spots field, its random stream) of the ``dropouts`` condition, or None."""
    p, z = intersect(H, sampler, K, T, w, h)
    # incidence: the table normal against the viewing ray raises the axial noise at grazing angles
    ray = p - T[:3, 3]
    cosi = np.abs(ray[..., 2]) / np.linalg.norm(ray, axis=-1)
    sigma = (0.0012 + 0.0019 * (z - 0.4) ** 2) / np.maximum(cosi, 0.3) ** 0.5
    zn = z + noise * sigma * rng.standard_normal(z.shape).astype(np.float32)
    fb = K[0, 0] * 0.075  # focal length x baseline of a Kinect-class sensor
    disp = np.round(fb / zn * 8) / 8  # 1/8-pixel disparity steps
    zq = fb / disp
    # holes: random blobs
    holes = (rng.random((h // 8, w // 8)) < hole_fraction * 2).astype(np.uint8)
    holes = cv2.resize(holes, (w, h), interpolation=cv2.INTER_NEAREST).astype(bool)
    holes &= rng.random((h, w)) < 0.7
    zq[holes] = 0
    zq[(p[..., 0] < EXTENT[0][0]) | (p[..., 0] > EXTENT[1][0]) | (p[..., 1] < EXTENT[0][1]) |
       (p[..., 1] > EXTENT[1][1])] = 0
    if dropouts is not None:
        zq[_clustered_dropouts(p, sampler, *dropouts)] = 0
    return zq.astype(np.float32)


def render_light(H, A, normal_x, normal_y, sampler, K, T, light, rng, w, h, params):
    p, _ = intersect(H, sampler, K, T, w, h)
    a = sampler(A, p[..., 0], p[..., 1], border=0.55)
    nx = sampler(normal_x, p[..., 0], p[..., 1])
    ny = sampler(normal_y, p[..., 0], p[..., 1])
    n = np.stack([nx, ny, np.ones_like(nx)], -1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    L = np.asarray(light, np.float32) - p
    r2 = np.sum(L * L, -1)
    L /= np.sqrt(r2)[..., None]
    lam = np.maximum(np.sum(n * L, -1), 0)
    V = T[:3, 3].astype(np.float32) - p
    V /= np.linalg.norm(V, axis=-1, keepdims=True)
    Hh = L + V
    Hh /= np.linalg.norm(Hh, axis=-1, keepdims=True)
    spec = params["specular"] * np.maximum(np.sum(n * Hh, -1), 0) ** 30
    u, v = np.meshgrid(np.arange(w, dtype=np.float32), np.arange(h, dtype=np.float32))
    rr = ((u - w / 2) ** 2 + (v - h / 2) ** 2) / (w / 2) ** 2
    vignette = 1 - params["vignette"] * rr
    img = (a * lam / r2 * params["gain"] + spec / r2 * params["gain"] + params["ambient"] * a) * vignette
    img = img + np.sqrt(np.maximum(img, 0)) * params["shot"] * rng.standard_normal(img.shape)
    img = img + params["read"] * rng.standard_normal(img.shape)
    return img.astype(np.float32)


def cloth_outline(scene: Scene) -> np.ndarray:
    """The cloth's four corners in the table frame, counter-clockwise."""
    c, s = math.cos(scene.cloth_angle), math.sin(scene.cloth_angle)
    hx, hy = scene.cloth_size[0] / 2, scene.cloth_size[1] / 2
    local = np.array([(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)])
    return np.asarray(scene.cloth_center) + local @ np.array([[c, s], [-s, c]])


def _cloth_spots(scene: Scene, crng: np.random.Generator, X, Y) -> np.ndarray:
    """A field (1 = no reading) of 5-20 dark or shiny spots printed on the cloth, 0.5-2.5 cm across:
    blurred random discs, so each spot is an irregular blob."""
    img = np.zeros(X.shape, np.float32)
    x0, y0 = float(X[0, 0]), float(Y[0, 0])
    for _ in range(int(crng.integers(5, 21))):
        for _ in range(50):
            p = (float(crng.uniform(X.min(), X.max())), float(crng.uniform(Y.min(), Y.max())))
            if _inside_cloth(scene, p, 0.01):
                break
        r = float(crng.uniform(0.0025, 0.0125))
        for _ in range(3):  # each spot: a cluster of three overlapping discs
            q = (p[0] + crng.normal(0, r / 2), p[1] + crng.normal(0, r / 2))
            cv2.circle(img, (int((q[0] - x0) / FINE), int((q[1] - y0) / FINE)), int(r / FINE * 0.7), 1.0, -1)
    return (cv2.GaussianBlur(img, (0, 0), 2.0) > 0.5).astype(np.float32)


def _clustered_dropouts(p: np.ndarray, sampler, spots, crng: np.random.Generator) -> np.ndarray:
    """Pixels (h, w) without reading: those seeing the cloth's spots (table points ``p``), and clusters that
    move from frame to frame (thresholded smooth noise, 1-4% of the pixels)."""
    h, w = p.shape[:2]
    lost = sampler(spots, p[..., 0], p[..., 1]) > 0.5
    noise = cv2.GaussianBlur(crng.standard_normal((h // 8, w // 8)).astype(np.float32), (0, 0), 1.2)
    noise = cv2.resize(noise, (w, h), interpolation=cv2.INTER_CUBIC)
    return lost | (noise > np.quantile(noise, 1.0 - float(crng.uniform(0.01, 0.04))))


def _to_file_image(img: np.ndarray, bits: int, bgr: bool, tint) -> np.ndarray:
    full = 255.0 if bits == 8 else 65535.0
    out = np.clip(img * full, 0, full)
    out = out.astype(np.uint8 if bits == 8 else np.uint16)
    if bgr:
        out = np.stack([np.clip(out * t, 0, full).astype(out.dtype) for t in tint], -1)
    return out


# ----------------------------------------------------------------------------------------- scan writing
def render(seed: int, out_dir: str | Path, n_frames: int = 12, texture: str | None = None,
           n_bumps: int | None = None, n_wrinkles: int | None = None, fold_on_bump: bool | None = None,
           scene: Scene | None = None, conditions=None) -> Path:
    """Render one random scene (or ``scene``) as a scan directory with truth; returns the directory.

    ``conditions``: names from ``CONDITIONS`` to apply (None: a random mix for a random scene, the given
    ``scene``'s own ``conditions`` for a given one)."""
    rng = np.random.default_rng(seed)
    crng = np.random.default_rng([seed, 13])  # the conditions' own stream: the rest is drawn as before
    out = Path(out_dir)
    (out / "depth").mkdir(parents=True, exist_ok=True)
    if conditions is not None:
        unknown = set(conditions) - set(CONDITIONS)
        if unknown:
            raise ValueError(f"unknown conditions {sorted(unknown)}; known: {', '.join(CONDITIONS)}")
        if sum(c in TEXTURE_CONDITIONS for c in conditions) > 1:
            raise ValueError(f"at most one of {', '.join(TEXTURE_CONDITIONS)} (each is a texture)")
    if scene is None:
        wanted = draw_conditions(crng) if conditions is None else tuple(c for c in CONDITIONS if c in conditions)
        scene = random_scene(rng, texture=texture, n_bumps=n_bumps, n_wrinkles=n_wrinkles,
                             fold_on_bump=fold_on_bump, conditions=wanted, crng=crng)
    elif conditions is not None:
        scene.conditions = tuple(c for c in CONDITIONS if c in conditions)
    cond = set(scene.conditions)
    X, Y = _grid(FINE)
    H = height_field(scene, X, Y)
    A = albedo_field(scene, rng, X, Y, crng)
    spots = _cloth_spots(scene, crng, X, Y) if "dropouts" in cond else None
    gy, gx = np.gradient(H, FINE)
    nxf, nyf = (-gx).astype(np.float32), (-gy).astype(np.float32)
    sampler = FieldSampler(FINE)

    f_d = float(rng.uniform(560, 590))
    Kd = np.array([[f_d, 0, 319.5], [0, f_d, 239.5], [0, 0, 1]])
    cam_h = float(rng.uniform(0.72, 0.9))
    base = np.array([rng.uniform(-0.03, 0.03), rng.uniform(-0.12, -0.05), cam_h])
    radius = float(rng.uniform(0.04, 0.09))
    depth_noise = float(rng.uniform(0.7, 1.4))
    depth_scale = float(rng.choice([1000.0, 5000.0]))
    frames = []
    for i in range(n_frames):
        phi = 2 * math.pi * i / n_frames
        eye = base + np.array([0.02 * math.cos(phi), 0.02 * math.sin(phi), 0.0])
        target = np.array([radius * math.cos(phi), radius * math.sin(phi), 0.0])
        T = look_at(eye, target)
        z = render_depth(H, sampler, Kd, T, rng, noise=depth_noise, hole_fraction=float(rng.uniform(0, 0.03)),
                         dropouts=None if spots is None else (spots, crng))
        T_rec = T.copy()  # slightly mis-calibrated recorded pose
        T_rec[:3, :3] = _small_rotation(rng, 0.0004) @ T[:3, :3]
        T_rec[:3, 3] += rng.standard_normal(3) * 0.0005
        cv2.imwrite(str(out / f"depth/{i:03d}.png"), np.clip(np.round(z * depth_scale), 0, 65535).astype(np.uint16))
        frames.append({"image": f"depth/{i:03d}.png", "T_table_camera": T_rec.tolist(),
                       "mount": {"pan": float(0.1 * math.cos(phi)), "tilt": float(0.1 * math.sin(phi))}})

    f_c = float(rng.uniform(500, 560))
    wc, hc = 640, 480
    Kc = np.array([[f_c, 0, (wc - 1) / 2], [0, f_c, (hc - 1) / 2], [0, 0, 1]])
    Tc = look_at(np.array([rng.uniform(-0.03, 0.03), rng.uniform(-0.15, -0.08), rng.uniform(0.72, 0.85)]),
                 np.array([rng.uniform(-0.01, 0.01), rng.uniform(-0.01, 0.01), 0.0]))
    Tc_rec = Tc.copy()
    Tc_rec[:3, :3] = _small_rotation(rng, 0.0003) @ Tc[:3, :3]
    # two lights on adjacent sides; which pair of sides is random
    sides = [(-1, 0), (0, 1), (1, 0), (0, -1)]
    k = int(rng.integers(0, 4))
    lights = []
    for sx, sy in (sides[k], sides[(k + 1) % 4]):
        along = float(rng.uniform(-0.15, 0.15))
        dist = float(rng.uniform(0.45, 0.7))
        pos = [sx * dist + (along if sx == 0 else 0), sy * dist + (along if sy == 0 else 0),
               float(rng.uniform(0.25, 0.5))]
        lights.append(pos)
    params = {"gain": 0.0, "specular": float(rng.uniform(0.0, 0.08)), "vignette": float(rng.uniform(0.0, 0.35)),
              "ambient": float(rng.uniform(0.0, 0.05)), "shot": float(rng.uniform(0.002, 0.01)),
              "read": float(rng.uniform(0.002, 0.008))}
    if "ambient" in cond:
        params["ambient"] = float(crng.uniform(0.06, 0.15))
    # lamp powers: equal, each exposed on its own (the old scenes); or unequal under one exposure
    powers = [1.0, float(crng.uniform(0.7, 1.3))] if "unequal_lamps" in cond else None
    bits = int(rng.choice([8, 16]))
    bgr = bool(rng.random() < 0.4)
    tint = rng.uniform(0.85, 1.0, 3)
    flat = Scene(cloth_center=(0, 0), cloth_size=(0, 0), cloth_angle=0.0, thickness=0.0, texture="plain")
    H0 = np.zeros_like(H)
    A0 = albedo_field(flat, np.random.default_rng(seed + 1), X, Y)  # table only (cloth mask is empty)
    zeros = np.zeros_like(H)
    spec_lights = []
    # exposure: each lamp's brightest reference pixel at about 75% of full scale; with unequal lamps, one
    # exposure for both, set by the brighter
    peaks = [float(np.percentile(render_light(H0, A0, zeros, zeros, sampler, Kc, Tc, pos, np.random.default_rng(0),
                                              wc, hc, dict(params, gain=1.0, shot=0.0, read=0.0)), 99.5))
             for pos in lights]
    gains = [0.75 / peak for peak in peaks] if powers is None else \
        [0.75 / max(pw * pk for pw, pk in zip(powers, peaks)) * pw for pw in powers]
    for idx, pos in enumerate(lights, start=1):
        params["gain"] = gains[idx - 1]
        img = render_light(H, A, nxf, nyf, sampler, Kc, Tc, pos, rng, wc, hc, params)
        ref = render_light(H0, A0, zeros, zeros, sampler, Kc, Tc, pos, rng, wc, hc, params)
        cv2.imwrite(str(out / f"light{idx}.png"), _to_file_image(img, bits, bgr, tint))
        cv2.imwrite(str(out / f"ref{idx}.png"), _to_file_image(ref, bits, bgr, tint))
        spec_lights.append({"image": f"light{idx}.png", "reference": f"ref{idx}.png", "position": pos})

    # labels in the light images: pixels whose surface point lies on a permanent wrinkle's core
    p, _ = intersect(H, sampler, Kc, Tc, wc, hc)
    label = np.zeros((hc, wc), np.uint8)
    for w in scene.wrinkles:
        core = max(0.002, w["width"] / 3)
        if "polyline" in w:
            line = _polyline(w)
            L = _arc_length(line)
            mask, d, s_arc = _curve_coordinates(line, p[..., 0], p[..., 1], core)
            on = np.zeros(mask.shape, bool)
            on[mask] = (s_arc > 0.03 * L) & (s_arc < 0.97 * L) & (d < core)
            label[on] = 255
            continue
        a, b = np.array(w["p0"]), np.array(w["p1"])
        ab = b - a
        L = np.hypot(*ab)
        t = ((p[..., 0] - a[0]) * ab[0] + (p[..., 1] - a[1]) * ab[1]) / (L * L)
        d = np.abs((p[..., 0] - a[0]) * ab[1] - (p[..., 1] - a[1]) * ab[0]) / L
        label[(t > 0.03) & (t < 0.97) & (d < core)] = 255
    cv2.imwrite(str(out / "label.png"), label)

    doc = {
        "format": "ironing-scan/1",
        "depth_camera": {"intrinsics": {"width": 640, "height": 480, "fx": f_d, "fy": f_d, "cx": 319.5, "cy": 239.5},
                         "depth_scale": depth_scale, "frames": frames},
        "color_camera": {"intrinsics": {"width": wc, "height": hc, "fx": f_c, "fy": f_c,
                                        "cx": float(Kc[0, 2]), "cy": float(Kc[1, 2])},
                         "T_table_camera": Tc_rec.tolist(), "lights": spec_lights},
        "work_area": {"min": list(WORK_AREA[0]), "max": list(WORK_AREA[1])},
    }
    (out / "scan.yaml").write_text(yaml.safe_dump(doc, sort_keys=False))
    truth = {"renderer": "alt_render", "seed": seed, "texture": scene.texture,
             "conditions": list(scene.conditions),
             "cloth": {"center": list(scene.cloth_center), "size": list(scene.cloth_size),
                       "angle": scene.cloth_angle, "outline": cloth_outline(scene).tolist()},
             "bumps": scene.bumps,
             "wrinkles": [dict(w, permanent=not w["on_bump"], polyline=_polyline(w).tolist(),
                               length=_arc_length(_polyline(w))) for w in scene.wrinkles]}
    (out / "truth.json").write_text(json.dumps(truth, indent=1))
    Xw, Yw = _grid(0.001, WORK_AREA)
    np.save(out / "truth_height.npy", height_field(scene, Xw + 0.0005, Yw + 0.0005).astype(np.float32)[:-1, :-1])
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--count", type=int, default=30)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--frames", type=int, default=12)
    ap.add_argument("--texture", choices=TEXTURES + ("plaid",))
    ap.add_argument("--condition", action="append", choices=CONDITIONS,
                    help="apply this condition (repeat for several; default: a random mix)")
    args = ap.parse_args(argv)
    for i in range(args.count):
        d = render(args.seed + i, Path(args.out) / f"scene_{args.seed + i:03d}", n_frames=args.frames,
                   texture=args.texture, conditions=args.condition)
        print(d)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
