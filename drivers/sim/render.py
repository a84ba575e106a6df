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
   reading outside 0.4 - 4.5 m.

Light model (:func:`render_light`): Lambertian cloth and table, irradiance
``power * cos(incidence) / r^2`` from a point light, zero where the shadow ray
to the light is blocked (cast shadows make wrinkles visible at low
elevation), plus ``ambient``; an off or dead light contributes nothing.
Sensor noise is Gaussian with std ``image_noise`` times the signal plus a
small floor. Images are float in [0, 1] (1 = saturation).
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


def _grid_mesh(x: np.ndarray, y: np.ndarray, Z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    X, Y = np.meshgrid(x, y)
    verts = np.stack([X.ravel(), Y.ravel(), Z.ravel()], -1).astype(np.float32)
    ny, nx = Z.shape
    idx = np.arange(ny * nx).reshape(ny, nx)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    tris = np.concatenate([np.stack([a, b, c], -1), np.stack([a, c, d], -1)]).astype(np.uint32)
    return verts, tris


class ClothScene:
    """The ray-casting scene of one cloth state (cloth mesh id 0, table id 1)."""

    def __init__(self, cloth: Cloth | None, with_cloth: bool = True) -> None:
        self.cloth = cloth
        self.version = cloth.version if cloth is not None else -1
        self.scene = o3d.t.geometry.RaycastingScene()
        if cloth is not None and with_cloth:
            v, t = _grid_mesh(*cloth.height_map())
            self.scene.add_triangles(o3d.core.Tensor(v), o3d.core.Tensor(t))
        h = TABLE_HALF
        tv = np.array([[-h, -h, 0], [h, -h, 0], [h, h, 0], [-h, h, 0]], np.float32)
        tt = np.array([[0, 1, 2], [0, 2, 3]], np.uint32)
        self.scene.add_triangles(o3d.core.Tensor(tv), o3d.core.Tensor(tt))
        self.has_relief = bool(cloth is not None and with_cloth and (
            any(b.height > 0 for b in cloth.bumps) or any(w.amp.max(initial=0) > 0 for w in cloth.wrinkles)))

    def cast(self, T_table_camera: np.ndarray, K: Intrinsics) -> dict:
        """Cast one ray per pixel: t (z-depth, inf on a miss), points (H, W, 3), normals facing the camera,
        unit ray directions ``dirs``, ``hit`` mask; float32."""
        extrinsic = np.linalg.inv(T_table_camera)
        rays = o3d.t.geometry.RaycastingScene.create_rays_pinhole(
            o3d.core.Tensor(K.matrix()), o3d.core.Tensor(extrinsic), K.width, K.height)
        hit = self.scene.cast_rays(rays)
        r = rays.numpy()
        t = hit["t_hit"].numpy()
        n = hit["primitive_normals"].numpy()
        finite = np.isfinite(t)
        d = r[..., 3:]
        pts = r[..., :3] + np.where(finite, t, np.float32(0))[..., None] * d
        dots = np.einsum("ijk,ijk->ij", n, d)
        n *= np.where(dots > 0, np.float32(-1), np.float32(1))[..., None]
        dirs = d / np.sqrt(np.einsum("ijk,ijk->ij", d, d))[..., None]
        return {"t": t, "points": pts, "normals": n, "dirs": dirs, "hit": finite}

    def occluded(self, origins: np.ndarray, targets: np.ndarray) -> np.ndarray:
        """For each origin (N, 3), whether the segment to its target (N, 3) is blocked."""
        d = targets - origins
        start = origins + 2e-4 * d / np.maximum(np.linalg.norm(d, axis=-1), 1e-9)[:, None]
        # unnormalised directions: t = 1 is the target for every ray, so one tfar serves all
        rays = np.concatenate([start, targets - start], -1).astype(np.float32)
        occ = self.scene.test_occlusions(o3d.core.Tensor(rays), tnear=0.0, tfar=0.999)
        return occ.numpy().astype(bool)


def render_depth(scene: ClothScene, T_table_camera: np.ndarray, K: Intrinsics, rng: np.random.Generator, *,
                 noise: bool = True, noise_scale: float = 1.0, smoothing_px: float = 1.5,
                 holes: float = 0.004, baseline: float = KINECT_BASELINE) -> np.ndarray:
    """A (H, W) float32 depth image (m along z, 0 = no reading); see the module docstring."""
    c = scene.cast(T_table_camera, K)
    valid = c["hit"]
    z = np.where(valid, c["t"], np.float32(0))
    if not noise:
        return z.astype(np.float32)
    cos_inc = np.abs(np.einsum("ijk,ijk->ij", c["dirs"], c["normals"]))
    theta = np.arccos(np.minimum(cos_inc, np.float32(1)))
    valid &= theta < np.float32(np.radians(80))
    if scene.cloth is not None and scene.has_relief:
        # Projector shadows: only raised cloth can hide a point from the projector, so only points
        # over the cloth (plus a margin for shadows cast just past its edge) need the test.
        projector = (T_table_camera @ np.array([baseline, 0.0, 0.0, 1.0]))[:3].astype(np.float32)
        pts_all = c["points"].reshape(-1, 3)
        near = valid.ravel() & scene.cloth.contains(pts_all[:, :2], margin=0.02)
        idx = np.flatnonzero(near)
        pts = pts_all[idx] + np.float32(1e-4) * c["normals"].reshape(-1, 3)[idx]
        shadow = scene.occluded(pts, np.broadcast_to(projector, pts.shape))
        valid.ravel()[idx[shadow]] = False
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
    return z.astype(np.float32)


def render_light(scene: ClothScene, cloth: Cloth | None, T_table_camera: np.ndarray, K: Intrinsics,
                 light, *, power: float, ambient: float,
                 table_albedo: float, rng: np.random.Generator | None, image_noise: float = 0.0) -> np.ndarray:
    """A (H, W) float32 image in [0, 1] lit by ``light`` (one position [x, y, z], a list of them, or None)
    plus ambient; see the module docstring."""
    c = scene.cast(T_table_camera, K)
    pts = c["points"]
    if cloth is not None:
        albedo = cloth.albedo_at(pts[..., :2])
    else:
        albedo = np.full(pts.shape[:2], table_albedo)
    radiance = np.full(pts.shape[:2], ambient)
    lights = [] if light is None or len(light) == 0 else [light] if np.ndim(light) == 1 else list(light)
    for L in lights:
        L = np.asarray(L, float)
        to_light = L - pts
        r = np.linalg.norm(to_light, axis=-1)
        lam = np.clip(np.sum(c["normals"] * to_light, -1) / np.maximum(r, 1e-9), 0.0, None)
        lit = (lam > 0) & c["hit"]
        idx = np.flatnonzero(lit.ravel())
        flat_pts = pts.reshape(-1, 3)[idx] + 1e-4 * c["normals"].reshape(-1, 3)[idx]
        blocked = scene.occluded(flat_pts, np.broadcast_to(L, flat_pts.shape))
        vis = np.zeros(lit.size, bool)
        vis[idx[~blocked]] = True
        radiance = radiance + np.where(vis.reshape(lit.shape), power * lam / np.maximum(r, 1e-3) ** 2, 0.0)
    img = np.where(c["hit"], albedo * radiance, 0.0)
    if rng is not None and image_noise > 0:
        img = img + rng.standard_normal(img.shape) * image_noise * (img + 0.005)
    return np.clip(img, 0.0, 1.0).astype(np.float32)
