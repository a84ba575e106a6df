"""Rendering a whole recorded scan of a scenario (what ``ironing sim render`` writes).

:func:`render_scan` renders ``n_frames`` depth frames over
:func:`drivers.mount_model.sweep_path`, the two light images and their
bare-table references from the colour camera at the mount's home pose, and
writes them with :func:`drivers.scanfile.write_scan`, plus ``truth.json``
(:func:`cloth_truth`): the cloth's outline, pose and texture, every bump and
every wrinkle (its polyline in the table frame), the lamps' positions and
powers, the ambient level, the sensor settings and the work area, for training
and scoring perception, and ``label.png`` (:func:`wrinkle_label`): the wrinkle
pixels of the light images, the label ``ironing train-classifier`` reads
(format: docs/perception.md).
"""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import cv2
import numpy as np

from ..base import DepthFrame, Intrinsics
from ..mount_model import MountModel, sweep_path
from ..rig import Rig
from ..scanfile import write_scan
from .cloth import Cloth
from .render import (DEFAULT_COLOR_INTRINSICS, DEFAULT_DEPTH_INTRINSICS, ClothScene, render_depth,
                     render_lights)
from .scenario import Scenario, load_scenario

TRUTH_FORMAT = "ironing-sim-truth/1"


def cloth_truth(cloth: Cloth, min_height: float = 0.0) -> dict:
    """JSON-able description of the cloth now: outline, bumps, wrinkles (current heights)."""
    outline = cloth.outline.reported()
    wrinkles = []
    for i, w in enumerate(cloth.wrinkles):
        t = w.as_truth(cloth.bump_ratio(w), i)
        if t["max_height"] >= min_height:
            wrinkles.append(t)
    bumps = [dict(b.as_truth(), index=i) for i, b in enumerate(cloth.bumps) if b.height >= min_height]
    return {
        "cloth": {"min": outline.min(axis=0).tolist(), "max": outline.max(axis=0).tolist(),
                  "outline": outline.tolist(), "dragged": cloth.outline.deformed,
                  "pose": {"offset": list(cloth.pose.offset), "angle_deg": float(np.degrees(cloth.pose.angle))},
                  "size": list(cloth.size), "thickness": cloth.thickness,
                  "texture": cloth.texture, "albedo": cloth.albedo_base, "contrast": cloth.contrast,
                  "period": cloth.period},
        "bumps": bumps,
        "wrinkles": wrinkles,
    }


class SceneRenderer:
    """Renders one cloth: caches the ray-casting scenes (cloth, bare table) until the cloth changes."""

    def __init__(self, cloth: Cloth, scenario: Scenario):
        self.cloth = cloth
        self.scenario = scenario
        self._scene: ClothScene | None = None
        self._bare = ClothScene(None)
        self._exposure: dict = {}

    @property
    def scene(self) -> ClothScene:
        if self._scene is None or self._scene.version != self.cloth.version:
            self._scene = ClothScene(self.cloth)
        return self._scene

    def depth(self, T_table_depth: np.ndarray, K: Intrinsics, rng: np.random.Generator) -> np.ndarray:
        s = self.scenario.sensors
        return render_depth(self.scene, T_table_depth, K, rng, noise=s.depth_noise == "kinect",
                            noise_scale=s.depth_noise_scale, smoothing_px=s.smoothing_px, holes=s.holes,
                            blobs=s.dropout_blobs)

    def _lamps(self, which) -> list:
        """(position, power) of lamps 1 and/or 2."""
        L = self.scenario.lights
        return [(L.positions[k - 1], L.powers[k - 1]) for k in which]

    def light(self, T_table_color: np.ndarray, K: Intrinsics, light, rng: np.random.Generator | None,
              *, reference: bool = False) -> np.ndarray:
        """Image with ``light`` on (1, 2, a list of them, or None = dark); ``reference``: the bare table instead."""
        on = [] if light is None else [light] if isinstance(light, int) else list(light)
        return self.images(T_table_color, K, [on], rng, reference=reference)[0]

    def images(self, T_table_color: np.ndarray, K: Intrinsics, lamp_sets: list, rng: np.random.Generator | None,
               *, reference: bool = False) -> list[np.ndarray]:
        """One image per set of lamps that are on (e.g. ``[[1], [2]]``), sharing one ray cast."""
        L = self.scenario.lights
        scene, cloth = (self._bare, None) if reference else (self.scene, self.cloth)
        return render_lights(scene, cloth, T_table_color, K, [self._lamps(on) for on in lamp_sets],
                             power=L.powers[0], ambient=L.ambient, table_albedo=self.cloth.table_albedo, rng=rng,
                             image_noise=self.scenario.sensors.image_noise, exposure=self.exposure(K))

    def exposure(self, K: Intrinsics, T_home: np.ndarray | None = None) -> float:
        """The colour camera's fixed exposure, set as at calibration: a white card on the table under the
        brighter lamp, seen from the mount's home pose, peaks at 0.9 of full scale (never above 1: no gain).
        Only cloth slopes facing a lamp can still saturate, as on a real camera."""
        if K not in self._exposure:
            T = T_home if T_home is not None else MountModel.from_params(self.scenario.mount).T_table_color()
            L = self.scenario.lights
            lamps = [self._lamps([1]), self._lamps([2])]
            refs = render_lights(self._bare, None, T, K, lamps, power=L.powers[0],
                                 ambient=L.ambient, table_albedo=self.cloth.table_albedo, rng=None)
            peak = max(float(r.max()) for r in refs)
            # render_lights saturates at 1: a clipped peak means the true peak is higher; find it unclipped
            if peak >= 1.0:
                raw = render_lights(self._bare, None, T, K, lamps, power=L.powers[0],
                                    ambient=L.ambient, table_albedo=self.cloth.table_albedo, rng=None,
                                    exposure=1e-3)
                peak = max(float(r.max()) for r in raw) * 1e3
            peak /= self.cloth.table_albedo  # as a white (albedo 1) card on the table would see it
            self._exposure[K] = min(1.0, 0.9 / max(peak, 1e-6))
        return self._exposure[K]


LABEL_MIN_HEIGHT = 0.0005  # m: a wrinkle's part lower than this is flat cloth in the label
LABEL_END_TRIM = 0.03  # fraction of a wrinkle's length left out at each end (its rounded tips)


def wrinkle_label(renderer: SceneRenderer, T_table_color: np.ndarray, K: Intrinsics) -> np.ndarray:
    """uint8 (H, W) mask of the colour camera: 255 where it sees the ridge of a wrinkle (within max(2 mm,
    width / 3) of its line, where it still stands ``LABEL_MIN_HEIGHT`` high, ends trimmed), else 0.

    Folds riding on bumps are labelled too: the classifier finds discontinuities; Q keeps those off the iron.
    """
    cloth = renderer.cloth
    c = renderer.scene.cast(T_table_color, K)
    pts = (c["origin"][:2] + c["t"][..., None] * c["dirs"][..., :2]).reshape(-1, 2)
    hit = c["hit"].ravel()
    label = np.zeros(K.height * K.width, bool)
    for w in cloth.wrinkles:
        s = w.samples()
        standing = cloth.wrinkle_heights(w) >= LABEL_MIN_HEIGHT
        half = max(0.002, w.width / 3)
        lo, hi = s.min(0) - half, s.max(0) + half
        idx = np.flatnonzero(hit & np.all((pts >= lo) & (pts <= hi), axis=1))
        if len(idx) == 0 or len(s) < 2:
            continue
        p = pts[idx]
        seg_len = np.linalg.norm(np.diff(s, axis=0), axis=1)
        start = np.concatenate([[0.0], np.cumsum(seg_len)])
        total = max(float(start[-1]), 1e-9)
        near = np.zeros(len(idx), bool)
        for k in range(len(s) - 1):
            if not (standing[k] and standing[k + 1]) or seg_len[k] <= 0:
                continue
            d = (s[k + 1] - s[k]) / seg_len[k]
            q = p - s[k]
            t = q @ d
            along = (start[k] + t) / total
            near |= (t >= 0) & (t <= seg_len[k]) & (np.abs(q[:, 0] * d[1] - q[:, 1] * d[0]) <= half) & \
                (along > LABEL_END_TRIM) & (along < 1 - LABEL_END_TRIM)
        label[idx[near]] = True
    return (label.reshape(K.height, K.width) * 255).astype(np.uint8)


def render_scan(scenario: Scenario | str | Path, out_dir: str | Path, *, n_frames: int = 12,
                amplitude: float = 0.10, rig: Rig | None = None, mount: MountModel | None = None,
                depth_intrinsics: Intrinsics = DEFAULT_DEPTH_INTRINSICS,
                color_intrinsics: Intrinsics = DEFAULT_COLOR_INTRINSICS, cloth: Cloth | None = None) -> Path:
    """Render and write a scan directory plus ``truth.json``; returns the scan.yaml path.

    ``scenario`` is a :class:`Scenario` or a scenario file (ConfigError if invalid).
    The mount model defaults to the scenario's true mount (``mount:`` key).
    ``cloth`` renders a given cloth state instead of the scenario's initial one.
    All noise is drawn from the scenario's seed: the same call writes the same files.
    """
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    rig = rig or Rig()
    mount = mount or MountModel.from_params(sc.mount)
    cloth = cloth or Cloth.from_scenario(sc)
    renderer = SceneRenderer(cloth, sc)
    rng = np.random.default_rng([sc.seed, 1])
    frames = []
    for i, (pan, tilt) in enumerate(sweep_path(n_frames, amplitude)):
        T = mount.T_table_depth(pan, tilt)
        frames.append(DepthFrame(renderer.depth(T, depth_intrinsics, rng), depth_intrinsics, T, 0.1 * i,
                                 (pan, tilt)))
    T_c = mount.T_table_color(0.0, 0.0)
    imgs = renderer.images(T_c, color_intrinsics, [[1], [2]], rng)
    refs = renderer.images(T_c, color_intrinsics, [[1], [2]], rng, reference=True)
    lights = [(imgs[k], refs[k], sc.lights.positions[k]) for k in (0, 1)]
    path = write_scan(out_dir, depth_frames=frames, color_intrinsics=color_intrinsics, T_table_color=T_c,
                      lights=lights, work_area=(rig.work_area_min, rig.work_area_max))
    truth = {"format": TRUTH_FORMAT, "scenario": sc.source, "seed": sc.seed, **cloth_truth(cloth),
             "lights": [list(p) for p in sc.lights.positions], "light_power": list(sc.lights.powers),
             "ambient": sc.lights.ambient, "sensors": asdict(sc.sensors),
             "work_area": {"min": list(rig.work_area_min), "max": list(rig.work_area_max)}}
    (Path(out_dir) / "truth.json").write_text(json.dumps(truth, indent=1), encoding="utf-8")
    if not cv2.imwrite(str(Path(out_dir) / "label.png"), wrinkle_label(renderer, T_c, color_intrinsics)):
        raise OSError(f"{Path(out_dir) / 'label.png'}: cannot write")
    return path
