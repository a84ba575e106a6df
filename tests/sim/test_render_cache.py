"""The colour camera's per-pose cache (ClothScene.lit_geometry): the same images bit for bit, never stale."""

from __future__ import annotations

import numpy as np
import pytest

from drivers.base import Intrinsics
from drivers.mount_model import MountModel
from drivers.sim import load_scenario, render
from drivers.sim.cloth import Cloth
from drivers.sim.scan import SceneRenderer

K = Intrinsics(160, 120, 131.25, 131.25, 79.5, 59.5)  # the colour camera at a quarter of its resolution


def _scan(renderer: SceneRenderer, T: np.ndarray, seed: int) -> list[np.ndarray]:
    """What a mission's light scan renders, one call each: dark, lamp 1, lamp 2, both references."""
    rng = np.random.default_rng(seed)
    return [renderer.light(T, K, lamps, rng) for lamps in (None, 1, 2)] + \
        [renderer.light(T, K, k, rng, reference=True) for k in (1, 2)]


@pytest.fixture
def setup():
    sc = load_scenario("tests/scenarios/fold_on_bump.yaml")
    return sc, MountModel.from_params(sc.mount).T_table_color(0.0, 0.0)


def test_cached_images_are_the_uncached_ones_bit_for_bit(setup, monkeypatch):
    sc, T = setup
    cached = SceneRenderer(Cloth.from_scenario(sc), sc)
    first, again = _scan(cached, T, 3), _scan(cached, T, 3)  # the second scan is served from the cache
    monkeypatch.setattr(render, "LIT_POSES", 0)  # every call casts again, as before the cache
    uncached = SceneRenderer(Cloth.from_scenario(sc), sc)
    fresh = _scan(uncached, T, 3)
    assert len(uncached.scene._lit) == 0 and len(uncached._bare._lit) == 0  # the setting took: nothing kept
    for a, b, c in zip(first, again, fresh):
        assert a.dtype == np.float32 and np.array_equal(a, c) and np.array_equal(b, c)
    assert not np.array_equal(fresh[1], fresh[2])  # the lamps differ: the check compares real images


def test_a_changed_cloth_is_rendered_anew(setup):
    sc, T = setup
    cloth = Cloth.from_scenario(sc)
    renderer = SceneRenderer(cloth, sc)
    before = _scan(renderer, T, 4)
    cloth.bumps[0].height = 0.0  # pulled flat
    cloth.changed()
    after = _scan(renderer, T, 4)
    expected = _scan(SceneRenderer(cloth, sc), T, 4)
    assert not np.array_equal(before[1], after[1])
    for a, e in zip(after, expected):
        assert np.array_equal(a, e)


def test_another_pose_is_another_entry_and_only_a_few_are_kept(setup):
    sc, T = setup
    renderer = SceneRenderer(Cloth.from_scenario(sc), sc)
    rng = np.random.default_rng(0)
    mount = MountModel.from_params(sc.mount)
    poses = [mount.T_table_color(p, 0.0) for p in (0.0, 0.05, 0.1)]
    images = [renderer.light(P, K, 1, rng) for P in poses]
    assert not np.array_equal(images[0], images[1])
    assert len(renderer.scene._lit) == render.LIT_POSES
    cached = renderer.scene._lit
    assert all(g.idx.flags.writeable is False and g.albedo.flags.writeable is False for g in cached.values())
