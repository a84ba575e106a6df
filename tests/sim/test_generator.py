"""The generator's envelope (docs/simulation.md, "Random scenarios"): every draw valid and inside the work
area, and the draws together cover what the envelope promises."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from drivers.profile import load_profile
from drivers.sim import random_scenario
from drivers.sim.cloth import Cloth
from drivers.sim.generator import WORK_AREA
from drivers.sim.scenario import TEXTURES

SEEDS = range(100)
pytestmark = pytest.mark.xdist_group("sim_generator")  # one worker draws them once for both tests


@pytest.fixture(scope="module")
def draws():
    return [(sc, Cloth.from_scenario(sc)) for sc in map(random_scenario, SEEDS)]  # each passed validation


def test_the_generator_draws_inside_the_sim_profiles_work_area(draws):
    rig = load_profile("sim").rig
    assert WORK_AREA == (rig.work_area_min, rig.work_area_max)
    lo, hi = np.array(WORK_AREA[0]), np.array(WORK_AREA[1])
    for sc, cloth in draws:
        assert np.all(cloth.outline.corners() >= lo - 1e-9) and np.all(cloth.outline.corners() <= hi + 1e-9)
        for w in cloth.wrinkles:
            assert np.all(w.path >= lo) and np.all(w.path <= hi) and cloth.contains(w.path).all()
        for b in cloth.bumps:
            assert cloth.contains(np.array(b.spec.center)) and 0.008 <= b.height <= 0.03


def test_the_draws_cover_the_envelope(draws):
    sizes = np.array([sc.cloth_size for sc, _ in draws])
    assert sizes.min(axis=0) == pytest.approx([0.40, 0.30], abs=0.01)
    assert sizes.max(axis=0) == pytest.approx([0.60, 0.50], abs=0.01)
    angles = np.degrees([sc.pose.angle for sc, _ in draws])
    assert np.abs(angles).max() <= 15 and np.mean(np.abs(angles) > 5) > 0.2
    assert np.ptp([sc.pose.offset[0] for sc, _ in draws]) > 0.08
    assert Counter(len(sc.bumps) for sc, _ in draws).keys() == {0, 1, 2, 3}
    permanent = [[w for w in c.wrinkles if w.on_bump is None] for _, c in draws]
    assert {len(p) for p in permanent} == set(range(1, 9))
    assert sum(w.on_bump is not None for _, c in draws for w in c.wrinkles) > 20  # folds riding on bumps
    flat = [(w, c) for p, (_, c) in zip(permanent, draws) for w in p]
    assert np.mean([len(w.path) > 2 for w, _ in flat]) > 0.1  # curved
    assert np.mean([min(c.edge_distance(q) for q in w.path) < 0.02 for w, c in flat]) > 0.15  # by an edge
    near = [min(b.mahalanobis(w.samples()).min() for b in c.bumps) for w, c in flat if c.bumps]
    assert min(near) >= 3.0 and np.mean(np.array(near) < 4.0) > 0.1  # close to bumps, never riding on them
    bumps = [b for _, c in draws for b in c.bumps]
    aspect = np.array([min(b.spec.sigma) / max(b.spec.sigma) for b in bumps])
    assert (aspect > 0.8).any() and (aspect < 0.6).any()
    assert {sc.texture for sc, _ in draws} == set(TEXTURES)
    assert any(sc.albedo_base < 0.25 for sc, _ in draws) and any(sc.albedo_base > 0.8 for sc, _ in draws)
    unequal = [sc.lights.powers for sc, _ in draws if sc.lights.powers[0] != sc.lights.powers[1]]
    assert len(unequal) > 30 and max(abs(b / a - 1) for a, b in unequal) > 0.2
    assert sum(sc.sensors.dropout_blobs > 0 for sc, _ in draws) > 15
