"""Properties that hold for any input: bad scenarios never crash, pulls never touch permanent wrinkles,
nothing ever makes a wrinkle or a bump grow except the crease rule."""

from __future__ import annotations

import numpy as np
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from drivers.mount_model import rot_z
from drivers.rig import Rig
from drivers.sim import parse_scenario, random_scenario
from drivers.sim.cloth import Cloth
from drivers.sim.physics import ClothPhysics
from drivers.yamlsource import ConfigError

scalars = st.one_of(st.none(), st.booleans(), st.integers(-5, 5), st.floats(-2, 2, allow_nan=False),
                    st.text(max_size=4))
values = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=3),
                                                         st.dictionaries(st.sampled_from(
                                                             ["size", "p0", "p1", "height", "width", "center",
                                                              "sigma", "device", "kind", "at_s", "x"]), inner,
                                                             max_size=4)), max_leaves=12)


@settings(max_examples=150, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.dictionaries(st.sampled_from(["format", "seed", "cloth", "bumps", "wrinkles", "sensors", "faults",
                                        "lights", "physics", "junk"]), values, max_size=6))
def test_any_mangled_scenario_loads_or_raises_config_error(data):
    data = {"format": "ironing-scenario/1", "cloth": {"size": [0.5, 0.4]}, **data}
    try:
        parse_scenario(yaml.safe_dump(data), "fuzz.yaml")
    except ConfigError as e:
        assert e.problems and all(str(p).startswith("fuzz.yaml") for p in e.problems)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(seed=st.integers(0, 10_000), moves=st.lists(st.tuples(st.floats(-0.35, 0.35), st.floats(-0.3, 0.3),
                                                             st.floats(-0.02, 0.02), st.floats(-0.02, 0.02)),
                                                   min_size=1, max_size=6))
def test_pulls_only_lower_bumps_and_never_touch_permanent_wrinkles(seed, moves):
    sc = random_scenario(seed)
    cloth = Cloth.from_scenario(sc)
    ph = ClothPhysics(cloth, sc.physics, Rig())
    sole = np.eye(4)
    sole[2, 3] = 0.3
    before_b = [b.height for b in cloth.bumps]
    perm = [w.amp.copy() for w in cloth.wrinkles]
    t = 0.0
    for x, y, dx, dy in moves:
        ph.step(t, t, sole, np.array([x, y, 0.01]), True, True)
        for k in range(1, 6):
            ph.step(t, t + 0.1, sole, np.array([x + dx * k / 5, y + dy * k / 5, 0.01]), True, True)
            t += 0.1
        ph.step(t, t, sole, np.array([x + dx, y + dy, 0.01]), False, True)
    assert all(b.height <= h0 + 1e-12 for b, h0 in zip(cloth.bumps, before_b))
    for w, a in zip(cloth.wrinkles, perm):
        assert np.array_equal(w.amp, a)  # amplitude samples untouched; riding folds follow only their bump
    assert len(cloth.wrinkles) == len(perm)


@settings(max_examples=30, deadline=None, derandomize=True)
@given(seed=st.integers(0, 10_000), x=st.floats(-0.2, 0.2), y=st.floats(-0.15, 0.15), yaw=st.floats(-3.2, 3.2),
       depth=st.floats(-0.01, 0.01), hold=st.floats(0.0, 3.0))
def test_ironing_never_raises_an_amplitude(seed, x, y, yaw, depth, hold):
    sc = random_scenario(seed)
    cloth = Cloth.from_scenario(sc)
    ph = ClothPhysics(cloth, sc.physics, Rig())
    T = np.eye(4)
    T[:3, :3] = rot_z(yaw)
    T[:3, 3] = (x, y, cloth.thickness - depth)
    amps = [w.amp.copy() for w in cloth.wrinkles]
    heights = [b.height for b in cloth.bumps]
    for k in range(10):
        ph.step(k * hold / 10, (k + 1) * hold / 10, T, np.array([0, 0, 0.3]), False, True)
    for w, a in zip(cloth.wrinkles, amps):
        assert np.all(w.amp <= a) and np.all(w.amp >= 0)
    assert all(0 <= b.height <= h for b, h in zip(cloth.bumps, heights))
    if depth < sc.physics.press_threshold - 1e-9:
        assert all(np.array_equal(w.amp, a) for w, a in zip(cloth.wrinkles, amps))
