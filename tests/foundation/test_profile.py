import textwrap

import pytest

from drivers import registry
from drivers.base import Lights
from drivers.profile import build_drivers, load_profile, make_clock
from drivers.clock import SimClock
from drivers.yamlsource import ConfigError


class FakeLamps(Lights):
    """Lamps that only exist in this test: proves the entry-point path, not hardware."""

    PARAMS = {"type": "object", "additionalProperties": False,
              "properties": {"count": {"type": "integer", "minimum": 1}}}

    @classmethod
    def from_params(cls, name, params, context):
        dev = cls(name, context.clock)
        dev.params = params
        return dev

    def set(self, light, on):
        self.require_active("set")

    def states(self):
        return (False, False)


@pytest.fixture
def fake_lamps(monkeypatch):
    monkeypatch.setitem(registry.BUILTIN, "fake_lamps", f"{__name__}:FakeLamps")
    import sys
    sys.modules.setdefault(__name__, sys.modules[FakeLamps.__module__])


def write(tmp_path, text):
    p = tmp_path / "rig.yaml"
    p.write_text(textwrap.dedent(text))
    return p


def test_valid_profile_builds_unconfigured_drivers(tmp_path, fake_lamps):
    p = write(tmp_path, """\
        format: ironing-hardware/1
        clock: sim
        rig:
          iron: {arm: left, length: 0.2}
        devices:
          lights: {driver: fake_lamps, params: {count: 2}}
        """)
    profile = load_profile(p)
    assert profile.rig.iron.arm == "left" and profile.rig.pull_arm == "right"
    assert profile.rig.iron.length == 0.2
    clock = make_clock(profile)
    assert isinstance(clock, SimClock)
    drivers = build_drivers(profile, clock)
    assert drivers.lights.params == {"count": 2}
    assert drivers.lights.state.value == "unconfigured"
    assert drivers.extra["rig"] is profile.rig


def test_every_problem_is_reported_with_its_line(tmp_path, fake_lamps):
    p = write(tmp_path, """\
        format: ironing-hardware/1
        clock: sundial
        colour: red
        rig:
          iron: {arm: middle}
        devices:
          lights: {driver: fake_lamps, params: {count: 0, volts: 12}}
          arm: {driver: fake_lamps}
          camera: {driver: no_such_camera}
          mount: {driver: fake_lamps}
        """)
    with pytest.raises(ConfigError) as e:
        load_profile(p)
    lines = str(e.value).splitlines()
    f = str(p)
    assert f"{f}:2:1: clock: clock is sim or wall, not 'sundial'" in lines
    assert f"{f}:3:1: colour: unknown key" in lines
    assert any(l.startswith(f"{f}:5:") and "rig.iron.arm" in l for l in lines)
    assert any(l.startswith(f"{f}:7:") and "devices.lights.params.count" in l and "minimum" in l for l in lines)
    assert any(l.startswith(f"{f}:7:") and "devices.lights.params.volts: unknown key" in l for l in lines)
    assert any(l.startswith(f"{f}:8:") and "unknown role 'arm'" in l for l in lines)
    assert any(l.startswith(f"{f}:9:") and "unknown driver type 'no_such_camera'" in l for l in lines)
    assert any(l.startswith(f"{f}:10:") and "is a lights driver, not mount" in l for l in lines)
    assert len(lines) == 8


def test_missing_profile_names_the_file(tmp_path):
    with pytest.raises(ConfigError, match="nothing.yaml: no such file"):
        load_profile(tmp_path / "nothing.yaml")
