"""Rendering the cloth: Kinect-class depth and the colour camera under point lights.

Both cast rays into one Open3D ``RaycastingScene`` holding the cloth's height
map as a triangle mesh over the cloth rectangle plus a large table plane at
z = 0 (:class:`ClothScene`, rebuilt only when the cloth changes).

Depth model (:func:`render_depth`), in this order:

1. exact z-depth by ray casting (``t_hit`` along pinhole rays is z);
2. projector shadows: a point the IR projector (``baseline`` to the camera's
   +x) cannot see gets no reading, nor do grazing surfaces (> 80 deg);
3. the structured-light correlation window smooths depth over a few pixels:
   a normalised Gaussian of ``smoothing_px`` over valid pixels;
4. axial noise (Nguyen et al. 2012) sigma = 0.0012 + 0.0019 (z - 0.4)^2
   + 0.0001 / sqrt(z) * theta^2 / (pi/2 - theta)^2 (theta: incidence angle),
   independent per pixel, times ``depth_noise_scale``. Noise comes after the
   smoothing so that the per-pixel statistics are the model's;
5. disparity quantisation to 1/8 pixel: d = f b / z rounded to 1/8;
6. random dropouts in small clusters (``holes`` of the pixels), and no
   reading outside 0.4 - 4.5 m;
7. ``blobs`` clustered dropouts per frame (:func:`dropout_blobs`: dark or
   shiny spots, 0.6-3 cm across).

Light model (:func:`render_light`): Lambertian cloth and table, irradiance
``power * cos(incidence) / r^2`` from a point light (each lamp its own power), zero where the shadow ray
to the light is blocked (cast shadows make wrinkles visible at low
elevation), plus ``ambient``; an off or dead light contributes nothing.
Sensor noise is Gaussian with std ``image_noise`` times the signal plus a
small floor. Images are float in [0, 1] (1 = saturation).

What does not change between the images of one pose is computed once
(:meth:`ClothScene.lit_geometry`): a light scan's dark image and its two lit
ones share one ray cast, one albedo look-up and one shadow test per lamp, and
the bare table's references (their scene never changes) are shaded once a
process. Only the noise is drawn per image, in the same order as before, so
the images are the same bit for bit.
"""

from __future__ import annotations

import cv2
import numpy as np
import open3d as o3d

from ..base import Intrinsics
from .cloth import Cloth

KINECT_BASELINE = 0.075  # m between IR camera and projector
DISPARITY_STEP = 1.0 / 8.0  # px
DEPTH_RANGE = (0.4, 4.5)
TABLE_HALF = 2.0  # m: the table plane drawn around the cloth
DEFAULT_DEPTH_INTRINSICS = Intrinsics(640, 480, 575.8, 575.8, 319.5, 239.5)
DEFAULT_COLOR_INTRINSICS = Intrinsics(640, 480, 525.0, 525.0, 319.5, 239.5)

LIT_POSES = 2  # colour camera poses whose LitGeometry a scene keeps (a mission's scans use one, the home pose)
_cast_threads = 0  # Open3D's ray-casting threads; 0: its own choice (every core)


def set_cast_threads(n: int) -> None:
    """Ray casting uses at most ``n`` threads from now on in this process (0: every core).

    A process that shares the machine with others, such as one of a sweep's missions, sets its share.
    """
    global _cast_threads
    _cast_threads = max(0, int(n))


def kinect_sigma(z: np.ndarray, theta: np.ndarray | float = 0.0) -> np.ndarray:
    """Axial depth noise std (m) at depth ``z`` (m) and incidence angle ``theta`` (rad)."""
    z = np.asarray(z)
    theta = np.clip(np.asarray(theta), 0.0, np.radians(85))
    return 0.0012 + 0.0019 * (z - 0.4) ** 2 + 0.0001 / np.sqrt(np.maximum(z, 1e-3)) * theta ** 2 / (np.pi / 2 - theta) ** 2


def quantise_depth(z: np.ndarray, fx: float, baseline: float = KINECT_BASELINE) -> np.ndarray:
    """Round depth to the nearest 1/8-pixel disparity step (0 stays 0)."""
    z = np.asarray(z)
    out = np.zeros_like(z)
    ok = z > 0
    d = fx * baseline / z[ok]
    dq = np.maximum(np.round(d / DISPARITY_STEP), 1.0) * DISPARITY_STEP
    out[ok] = fx * baseline / dq
    return out


def _grid_mesh(X: np.ndarray, Y: np.ndarray, Z: np.ndarray, on: np.ndarray | None = None
               ) -> tuple[np.ndarray, np.ndarray]:
    """Triangles over a grid of points (ny, nx) ordered along a right-handed frame (normals up); with ``on``,
    only the triangles whose three corners are on the cloth."""
    verts = np.stack([X.ravel(), Y.ravel(), Z.ravel()], -1).astype(np.float32)
    ny, nx = Z.shape
    idx = np.arange(ny * nx).reshape(ny, nx)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    tris = np.concatenate([np.stack([a, b, c], -1), np.stack([a, c, d], -1)]).astype(np.uint32)
    if on is not None:
        keep = on.ravel()
        tris = tris[keep[tris].all(axis=1)]
    return verts, tris


def pixel_centred(K: Intrinsics) -> np.ndarray:
    """The camera matrix to give Open3D for rays through the pixel centres of ``K``'s convention.

    Open3D's ``create_rays_pinhole`` casts pixel (u, v) through (u + 0.5, v + 0.5); the scan format (and
    OpenCV) puts pixel (u, v)'s centre at (u, v), so that cx = 319.5 is the middle of a 640-pixel row.
    Without this, every simulated image was shifted by half a pixel (0.7 mm on the table at 0.8 m)."""
    M = np.array(K.matrix(), float)
    M[0, 2] += 0.5
    M[1, 2] += 0.5
    return M


class ClothScene:
    """The ray-casting scene of one cloth state (cloth mesh id 0, table id 1)."""

    def __init__(self, cloth: Cloth | None, with_cloth: bool = True) -> None:
        self.cloth = cloth
        self.version = cloth.version if cloth is not None else -1
        self.scene = o3d.t.geometry.RaycastingScene()
        self._lit: dict = {}  # pose -> LitGeometry (lit_geometry)
        self.max_slope, self.top = 0.0, 0.0  # steepest gradient and highest point of the cloth
        if cloth is not None and with_cloth:
            X, Y, Z, on = cloth.surface_grid()
            v, t = _grid_mesh(X, Y, Z, on)
            self.scene.add_triangles(o3d.core.Tensor(v), o3d.core.Tensor(t))
            gy, gx = np.gradient(Z, cloth.resolution)
            self.max_slope, self.top = float(np.hypot(gx, gy).max()), float(Z.max())
        h = TABLE_HALF
        tv = np.array([[-h, -h, 0], [h, -h, 0], [h, h, 0], [-h, h, 0]], np.float32)
        tt = np.array([[0, 1, 2], [0, 2, 3]], np.uint32)
        self.scene.add_triangles(o3d.core.Tensor(tv), o3d.core.Tensor(tt))
        self.has_relief = bool(cloth is not None and with_cloth and (
            any(b.height > 0 for b in cloth.bumps) or any(w.amp.max(initial=0) > 0 for w in cloth.wrinkles)))

    def cast(self, T_table_camera: np.ndarray, K: Intrinsics) -> dict:
        """Cast one ray per pixel. Returns float32 arrays: ``t`` (H, W) z-depth (inf on a miss), ``hit`` mask,
        ``normals`` (H, W, 3), ``dirs`` (H, W, 3) the unnormalised ray directions (z = 1 in the camera
        frame), ``origin`` (3,) the camera centre, ``inv_len`` (H, W) 1 / |dirs|.

        The height field's and the table's triangles are wound so that their normals point up (+z), towards
        any camera above the table, so no normal needs flipping.
        """
        extrinsic = np.linalg.inv(T_table_camera)
        rays = o3d.t.geometry.RaycastingScene.create_rays_pinhole(
            o3d.core.Tensor(pixel_centred(K)), o3d.core.Tensor(extrinsic), K.width, K.height)
        hit = self.scene.cast_rays(rays, nthreads=_cast_threads)
        r = rays.numpy()
        t = hit["t_hit"].numpy()
        return {"t": t, "hit": np.isfinite(t), "normals": hit["primitive_normals"].numpy(), "dirs": r[..., 3:],
                "origin": r[0, 0, :3].copy(), "inv_len": _inverse_ray_lengths(K)}

    def lit_geometry(self, cloth: Cloth | None, T_table_camera: np.ndarray, K: Intrinsics,
                     table_albedo: float) -> "LitGeometry":
        """The :class:`LitGeometry` of a colour camera pose (the last ``LIT_POSES`` poses kept): a light scan's
        dark image, its two lit ones and, on the bare table, every reference of a mission share one ray cast,
        one albedo look-up and one shadow test per lamp."""
        key = (np.asarray(T_table_camera, np.float64).tobytes(), K, id(cloth),
               cloth.version if cloth is not None else -1, float(table_albedo))
        g = self._lit.pop(key, None)
        if g is None:
            g = LitGeometry(self.cast(T_table_camera, K), cloth, table_albedo)
        self._lit[key] = g  # the most recent last
        while len(self._lit) > LIT_POSES:
            self._lit.pop(next(iter(self._lit)))
        return g

    def forget_poses(self) -> None:
        """Drop the cached :class:`LitGeometry` (benchmarks: the cost of a pose's first images)."""
        self._lit.clear()

    def occluded_towards(self, points: np.ndarray, target: np.ndarray) -> np.ndarray:
        """For points (N, 3), whether the segment from each (lifted 0.2 mm off the surface) to ``target`` is blocked."""
        d = (np.asarray(target, np.float32) - points).astype(np.float32)
        start = points + np.float32(2e-4) * d / np.sqrt(np.einsum("ij,ij->i", d, d))[:, None]
        # unnormalised directions: t = 1 is the target for every ray, so one tfar serves all
        rays = np.concatenate([start, d], -1)
        return self.scene.test_occlusions(o3d.core.Tensor(rays), tnear=0.0, tfar=0.999, nthreads=_cast_threads).numpy().astype(bool)


class LitGeometry:
    """What a colour image's pixels see from one pose, the same for every image of that pose until the cloth
    changes: the hit pixels ``idx``, their points and normals, their albedo, and the irradiance of each lamp
    (``shading``, by (position, power), filled on first use). Arrays are read-only."""

    def __init__(self, c: dict, cloth: Cloth | None, table_albedo: float) -> None:
        idx = np.flatnonzero(c["hit"])
        t, d, o = c["t"].ravel()[idx], c["dirs"].reshape(-1, 3), c["origin"]
        self.cloth = cloth  # held: the cache's key names it by id()
        self.idx = idx
        self.pts = np.stack([o[k] + t * d[idx, k] for k in range(3)], -1)
        self.normals = c["normals"].reshape(-1, 3)[idx]
        self.albedo = (cloth.albedo_at(self.pts[:, :2]) if cloth is not None
                       else np.full(len(idx), table_albedo)).astype(np.float32)
        for a in (self.idx, self.pts, self.normals, self.albedo):
            a.setflags(write=False)
        self.shading: dict[tuple, np.ndarray] = {}

    def irradiance(self, scene: "ClothScene", position: tuple, power: float) -> np.ndarray:
        """power cos(incidence) / r^2 at every hit point from a lamp at ``position``, 0 where its light is blocked."""
        pts, normals = self.pts, self.normals
        to_light = (np.asarray(position, np.float32) - pts).astype(np.float32)
        r2 = np.einsum("ij,ij->i", to_light, to_light)
        cos = np.einsum("ij,ij->i", normals, to_light) / np.sqrt(r2)
        irr = np.where(cos > 0, np.float32(power) * cos / np.maximum(r2, np.float32(1e-6)), np.float32(0))
        lit = np.flatnonzero(irr > 0)
        blocked = scene.occluded_towards(pts[lit], np.asarray(position, np.float32))
        irr[lit[blocked]] = 0.0
        irr.setflags(write=False)
        return irr


_LEN_CACHE: dict = {}


def _inverse_ray_lengths(K: Intrinsics) -> np.ndarray:
    """1 / |(u - cx) / fx, (v - cy) / fy, 1|: the pinhole rays' lengths do not depend on the pose."""
    if K not in _LEN_CACHE:
        u = (np.arange(K.width) - K.cx) / K.fx
        v = (np.arange(K.height) - K.cy) / K.fy
        _LEN_CACHE[K] = (1.0 / np.sqrt(u[None, :] ** 2 + v[:, None] ** 2 + 1.0)).astype(np.float32)
    return _LEN_CACHE[K]


def _projector_shadows(scene: ClothScene, c: dict, valid: np.ndarray, projector: np.ndarray) -> np.ndarray:
    """Pixels whose surface point the IR projector cannot see.

    Only a raised feature can hide a point, and only if the surface rises faster than the line from the
    point to the projector, whose slope is at least (projector height - cloth top) / (farthest
    horizontal distance to the cloth). Typical folds are far gentler (that line is within ~30 deg of
    vertical), so the ray test usually runs on no pixel at all; otherwise it runs on the points near
    raised features.
    """
    shadow = np.zeros_like(valid)
    outline = scene.cloth.outline.polygon()
    far = float(np.hypot(outline[:, 0] - projector[0], outline[:, 1] - projector[1]).max())
    if scene.max_slope * far < projector[2] - scene.top:
        return shadow
    t, d, o = c["t"], c["dirs"], c["origin"]
    x, y = o[0] + t * d[..., 0], o[1] + t * d[..., 1]
    near = np.zeros_like(valid)
    for x0, x1, y0, y1 in scene.cloth.relief_boxes(margin=0.01):
        near |= (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
    idx = np.flatnonzero(valid & near)
    if len(idx):
        pts = np.stack([x.ravel()[idx], y.ravel()[idx], (o[2] + t * d[..., 2]).ravel()[idx]], -1)
        shadow.ravel()[idx[scene.occluded_towards(pts, projector)]] = True
    return shadow


def dropout_blobs(shape: tuple[int, int], count: int, rng: np.random.Generator, fx: float) -> np.ndarray:
    """Mask (H, W) of ``count`` clustered dropouts: ellipses 0.6-3 cm across on a table 0.8 m away (scaled by
    the focal length), turned at random, each with a ragged edge (a dark or shiny spot the sensor cannot read)."""
    h, w = shape
    mask = np.zeros(shape, np.uint8)
    scale = fx / 575.8 * 21.0  # px per cm at 0.8 m for the Kinect's focal length
    centres = rng.uniform((0, 0), (w, h), (count, 2))
    axes = rng.uniform(0.3, 1.5, (count, 2)) * scale
    angles = rng.uniform(0, 180, count)
    for (cx, cy), (a, b), ang in zip(centres, axes, angles):
        cv2.ellipse(mask, (int(cx), int(cy)), (max(1, int(a)), max(1, int(b))), float(ang), 0, 360, 1, -1)
    if count:  # ragged edges: the ellipses' rims keep a random half of their pixels
        rim = cv2.dilate(mask, np.ones((3, 3), np.uint8)) - cv2.erode(mask, np.ones((3, 3), np.uint8))
        mask[(rim > 0) & (rng.random(shape) < 0.5)] = 0
    return mask.astype(bool)


def render_depth(scene: ClothScene, T_table_camera: np.ndarray, K: Intrinsics, rng: np.random.Generator, *,
                 noise: bool = True, noise_scale: float = 1.0, smoothing_px: float = 1.5,
                 holes: float = 0.004, blobs: int = 0, baseline: float = KINECT_BASELINE) -> np.ndarray:
    """A (H, W) float32 depth image (m along z, 0 = no reading); see the module docstring."""
    c = scene.cast(T_table_camera, K)
    valid = c["hit"]
    z = np.where(valid, c["t"], np.float32(0))
    if not noise:
        return z
    cos_inc = np.abs(np.einsum("ijk,ijk->ij", c["dirs"], c["normals"])) * c["inv_len"]
    theta = np.arccos(np.minimum(cos_inc, np.float32(1)))
    valid &= theta < np.float32(np.radians(80))
    if scene.cloth is not None and scene.has_relief:
        projector = (T_table_camera @ np.array([baseline, 0.0, 0.0, 1.0]))[:3].astype(np.float32)
        valid &= ~_projector_shadows(scene, c, valid, projector)
    if smoothing_px > 0:
        w = valid.astype(np.float32)
        num = cv2.GaussianBlur(z * w, (0, 0), smoothing_px)
        den = cv2.GaussianBlur(w, (0, 0), smoothing_px)
        z = np.where(den > 1e-6, num / np.maximum(den, np.float32(1e-6)), np.float32(0))
    z = z + rng.standard_normal(z.shape, dtype=np.float32) * (kinect_sigma(z, theta) * noise_scale).astype(np.float32)
    z = quantise_depth(np.where(valid, z, np.float32(0)), K.fx, baseline)
    if holes > 0:
        small = rng.standard_normal((K.height // 4 + 1, K.width // 4 + 1)).astype(np.float32)
        field = cv2.resize(small, (K.width, K.height), interpolation=cv2.INTER_LINEAR)
        cut = np.quantile(field[::4, ::4], 1.0 - holes)
        z[field > cut] = 0.0
    z[(z < DEPTH_RANGE[0]) | (z > DEPTH_RANGE[1])] = 0.0
    if blobs > 0:  # drawn last: a scenario without blobs draws the same noise as before they existed
        z[dropout_blobs(z.shape, blobs, rng, K.fx)] = 0.0
    return z.astype(np.float32)


def render_lights(scene: ClothScene, cloth: Cloth | None, T_table_camera: np.ndarray, K: Intrinsics,
                  light_sets: list, *, power: float, ambient: float, table_albedo: float,
                  rng: np.random.Generator | None, image_noise: float = 0.0,
                  exposure: float = 1.0) -> list[np.ndarray]:
    """One (H, W) float32 image in [0, 1] per entry of ``light_sets`` (each a list of lamps that are on,
    empty = only ambient; a lamp is a position [x, y, z] of power ``power``, or a pair (position, its own
    power)), from one ray cast; ``exposure`` scales the signal before noise and saturation; see the module
    docstring."""
    g = scene.lit_geometry(cloth, T_table_camera, K, table_albedo)
    idx, albedo, shading = g.idx, g.albedo, g.shading
    images = []
    for lights in light_sets:
        radiance = np.full(len(idx), ambient, np.float32)
        for L in lights:
            position, p = (L, power) if np.ndim(L[0]) == 0 else L
            key = (tuple(float(v) for v in position), float(p))
            if key not in shading:
                shading[key] = g.irradiance(scene, *key)
            radiance = radiance + shading[key]
        img = np.zeros(K.height * K.width, np.float32)
        img[idx] = np.float32(exposure) * albedo * radiance
        img = img.reshape(K.height, K.width)
        if rng is not None and image_noise > 0:
            img = img + rng.standard_normal(img.shape, dtype=np.float32) * np.float32(image_noise) * (img + np.float32(0.005))
        images.append(np.clip(img, 0.0, 1.0).astype(np.float32))
    return images


def render_light(scene: ClothScene, cloth: Cloth | None, T_table_camera: np.ndarray, K: Intrinsics,
                 light, *, power: float, ambient: float,
                 table_albedo: float, rng: np.random.Generator | None, image_noise: float = 0.0) -> np.ndarray:
    """A (H, W) float32 image in [0, 1] lit by ``light`` (one position [x, y, z], a list of them, or None)
    plus ambient; see the module docstring."""
    lights = [] if light is None or len(light) == 0 else [light] if np.ndim(light) == 1 else list(light)
    return render_lights(scene, cloth, T_table_camera, K, [lights], power=power, ambient=ambient,
                         table_albedo=table_albedo, rng=rng, image_noise=image_noise)[0]
