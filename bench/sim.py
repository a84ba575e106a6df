"""Speed of the simulator; prints JSON with medians (seconds).

- ``depth_frame``: one 640x480 depth frame of the default scenario (Kinect model on);
  the baseline ``depth_frame_raw_cast`` is Open3D's bare ``cast_rays`` of the same
  rays, measured in the same run (what the noise model adds is the difference);
- ``light_pair``: the two light images (one lamp each, with shadows) at a pose the scene has not cast yet
  (wall seconds, like the others unless said);
- ``slide_sim_second``: one simulated second of the iron sliding on the cloth through
  Baxter's joints (100 physics sub-steps with FK and the cloth rules);
- ``scene_build``: building the ray-casting scene after the cloth changed;
- ``light_scan``: what one light scan of a mission renders (``CaptureLights``: a dark image, one under each
  lamp, the two bare-table references, each a call of its own; process CPU seconds, every thread's, median over new
  cloth states); the baseline
  ``light_scan_uncached`` renders the same with the scene's pose cache off (``render.LIT_POSES = 0``: one ray
  cast, albedo look-up and shadow test per image, as before it existed), in the same run, and
  ``light_scan_identical`` says whether the two gave the same images bit for bit;
- ``process_start``: CPU seconds of a fresh process building the controller's one-off models
  (``BaxterController(Rig()).prepare()``, imports excluded) with an empty reach-grid file cache (``cold``) and
  with the one that run left (``warm``; skills/control/seed_cache.py);
- ``conditions``: the same depth frame, light pair and scene build for a cloth as it comes
  (``CONDITIONS``: posed, plaid, a curved wrinkle, unequal lamps, dropout blobs), and after a pull
  has dragged its edge (``dragged``: the grid grows and the polygon test decides).

Usage: ``.venv/bin/python bench/sim.py [--repeat N] [--no-process-start]``
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import open3d as o3d

from drivers.clock import SimClock
from drivers.rig import Rig
from drivers.sim import load_scenario, make_world
from drivers.sim.render import DEFAULT_COLOR_INTRINSICS, DEFAULT_DEPTH_INTRINSICS, ClothScene
from drivers.sim.robot import ARM_JOINTS

ROOT = Path(__file__).resolve().parents[1]
CONDITIONS = """\
format: ironing-scenario/1
seed: 5
cloth:
  size: [0.50, 0.40]
  pose: {offset: [0.02, -0.01], angle_deg: 11}
  albedo: {base: 0.25, texture: plaid, contrast: 0.3, period: 0.025}
bumps:
  - {center: [0.10, 0.05], sigma: [0.05, 0.025], angle_deg: 30, height: 0.016}
wrinkles:
  - {polyline: [[-0.18, -0.10], [-0.13, -0.085], [-0.08, -0.08], [-0.03, -0.085], [0.02, -0.10]],
     height: 0.002, width: 0.005}
  - {p0: [-0.15, 0.05], p1: [-0.05, 0.12], height: 0.003, width: 0.006}
lights: {power: [0.28, 0.2], ambient: 0.04}
sensors: {dropout_blobs: 20}
"""


def _median(fn, repeat: int) -> float:
    fn()  # warm-up (BVH build, caches)
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def _slide_waypoints(world, xs, y: float, depth: float) -> list[np.ndarray]:
    """Joint positions putting the flat sole at (x, y), ``depth`` below the cloth top, for each x."""
    from scipy.optimize import least_squares

    arm = world.rig.iron.arm
    idx = [ARM_JOINTS.index(f"{arm}_{j}") for j in ("s0", "s1", "e0", "e1", "w0", "w1", "w2")]
    lim = world.kinematics.limits
    T_base, T_sole = world.rig.T_table_base(), world.rig.iron.T_hand_sole()
    q = world.arms.q.copy()
    out = []
    for x in xs:
        target = np.array([x, y, world.cloth.thickness - depth])

        def residual(v, q=q):
            qq = q.copy()
            qq[idx] = v
            T = T_base @ world.kinematics.poses(qq, (world.rig.iron.hand_frame,))[0] @ T_sole
            return np.concatenate([(T[:3, 3] - target) * 10, T[:3, 2] - [0, 0, 1], 0.3 * (T[:3, 0] - [1, 0, 0])])

        r = least_squares(residual, q[idx], bounds=(lim.lower[idx] + 1e-3, lim.upper[idx] - 1e-3))
        q = q.copy()
        q[idx] = r.x
        out.append(q)
    return out


def _first_pair(world) -> list:
    """The two light images at a pose not cast before in this cloth state (the scene's pose cache emptied)."""
    world.renderer.scene.forget_poses()
    return world.renderer.images(world.true_color_pose(), DEFAULT_COLOR_INTRINSICS, [[1], [2]], world.rng)


def _light_scan(world, repeat: int) -> dict:
    """A mission's light scan (dark, lamp 1, lamp 2, two references), with and without the pose cache."""
    from drivers.sim import render

    K = DEFAULT_COLOR_INTRINSICS

    def scan():
        images = []
        for lamps in ([], [1], [2]):
            for k in (1, 2):
                world.lamps.set(k, k in lamps)
            images.append(world.render_color(K))
        images += [world.render_reference(k, K) for k in (1, 2)]
        return images

    def new_state():  # a new cloth state (as after an iteration), its scene built and its BVH too, same draws
        world.cloth.changed()
        ray = o3d.core.Tensor(np.array([[0, 0, 1, 0, 0, -1]], np.float32))
        world.renderer.scene.scene.cast_rays(ray)
        world.rng = np.random.default_rng(7)

    def timed() -> float:
        times = []
        for _ in range(repeat + 1):  # the first a warm-up
            new_state()
            t = time.process_time()
            scan()
            times.append(time.process_time() - t)
        return statistics.median(times[1:])

    out = {"light_scan": timed()}
    new_state()
    cached = scan()
    keep = render.LIT_POSES
    render.LIT_POSES = 0
    try:
        out["light_scan_uncached"] = timed()
        new_state()
        uncached = scan()
    finally:
        render.LIT_POSES = keep
    for k in (1, 2):
        world.lamps.set(k, False)
    out["light_scan_identical"] = all(np.array_equal(a, b) for a, b in zip(cached, uncached))
    return out


_START = """
import time
from drivers.rig import Rig
from skills.control import BaxterController
t = time.process_time()
BaxterController(Rig()).prepare()
print(time.process_time() - t)
"""


def _process_start() -> dict:
    """CPU seconds of ``BaxterController(Rig()).prepare()`` in a fresh process, reach-grid cache cold then warm."""
    with tempfile.TemporaryDirectory() as d:
        env = dict(os.environ, IRONING_CACHE_DIR=d)
        run = lambda: float(subprocess.run([sys.executable, "-c", _START], env=env, cwd=ROOT, check=True,
                                           capture_output=True, text=True).stdout.split()[-1])
        cold = run()
        warm = [run() for _ in range(3)]
        return {"cold": cold, "warm": statistics.median(warm)}


def _conditions(repeat: int) -> dict:
    """Rendering a cloth as it comes, before and after a pull drags its edge."""
    from drivers.sim import parse_scenario

    world = make_world(parse_scenario(CONDITIONS, "conditions"), SimClock(), Rig())
    K = DEFAULT_DEPTH_INTRINSICS
    out = {}
    for name in ("posed", "dragged"):
        if name == "dragged":  # a 2 cm pull at the +v edge, near the bump
            edge = np.array(world.cloth.pose.to_table(np.array([0.08, 0.195])))
            world.cloth.outline.drag(edge, 0.02 * np.array([-np.sin(world.cloth.pose.angle),
                                                            np.cos(world.cloth.pose.angle)]))
            world.cloth.changed()
        out[name] = {
            "depth_frame": _median(lambda: world.render_depth(K), repeat),
            "light_pair": _median(lambda: _first_pair(world), repeat),
            "scene_build": _median(lambda: ClothScene(world.cloth), max(3, repeat // 3)),
        }
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument("--no-process-start", action="store_true", help="leave out process_start (~10 s CPU)")
    args = ap.parse_args()
    scenario = load_scenario(ROOT / "trees" / "scenarios" / "default.yaml")
    clock = SimClock()
    world = make_world(scenario, clock, Rig())
    K = DEFAULT_DEPTH_INTRINSICS
    T = world.true_depth_pose()
    scene = world.renderer.scene
    rays = o3d.t.geometry.RaycastingScene.create_rays_pinhole(
        o3d.core.Tensor(K.matrix()), o3d.core.Tensor(np.linalg.inv(T)), K.width, K.height)
    out = {
        "depth_frame": _median(lambda: world.render_depth(K), args.repeat),
        "depth_frame_raw_cast": _median(lambda: scene.scene.cast_rays(rays), args.repeat),
        "light_pair": _median(lambda: _first_pair(world), args.repeat),
        "scene_build": _median(lambda: ClothScene(world.cloth), max(3, args.repeat // 3)),
    }

    # a slide: joint waypoints (found by least squares) that drag the pressed sole 12 cm along x
    waypoints = _slide_waypoints(world, np.linspace(-0.02, 0.10, 13), y=-0.05, depth=0.005)
    world.set_joints(dict(zip(ARM_JOINTS, waypoints[0])))
    world.arms.enabled = True
    step = 0  # which 1 s leg of the slide runs next (legs of 1 cm at 1 cm/s, back and forth)

    def sim_second() -> None:
        nonlocal step
        a, b = (step, step + 1) if (step // 12) % 2 == 0 else (12 - step % 12, 11 - step % 12)
        a, b = a % 13, b % 13
        world.arms.start(np.array([0.0, 1.0]), np.vstack([world.arms.q, waypoints[b]]), clock.now(), "bench slide")
        clock.advance(1.0)
        step += 1

    out["slide_sim_second"] = _median(sim_second, args.repeat)
    out.update(_light_scan(world, max(3, args.repeat // 3)))
    if not args.no_process_start:
        out["process_start"] = _process_start()
    out["conditions"] = _conditions(args.repeat)
    out["slide_contact"] = world.truth()["iron_contact"]["count"] > 0
    out["targets"] = {"depth_frame": 0.050, "light_pair": 0.150}
    out["repeat"] = args.repeat
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
