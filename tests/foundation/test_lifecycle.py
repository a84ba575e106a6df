import pytest

from drivers.errors import CommandRefused, DeviceFault, DeviceUnavailable
from drivers.lifecycle import Device, State


class Lamp(Device):
    role = "lights"

    def __init__(self, fail_configure=False, recoverable=True):
        super().__init__("lamp")
        self.fail_configure = fail_configure
        self.recoverable = recoverable
        self.calls = []

    def on_configure(self):
        self.calls.append("configure")
        if self.fail_configure:
            raise DeviceUnavailable(self.name, "not connected")

    def on_activate(self):
        self.calls.append("activate")

    def on_deactivate(self):
        self.calls.append("deactivate")

    def on_shutdown(self):
        self.calls.append("shutdown")

    def on_error(self):
        self.calls.append("error")
        return self.recoverable

    def switch(self):
        self.require_active("switch")
        return True


def test_normal_lifecycle_and_commands_only_when_active():
    lamp = Lamp()
    with pytest.raises(CommandRefused, match="lamp: switch refused: device is unconfigured"):
        lamp.switch()
    lamp.configure()
    assert lamp.state is State.INACTIVE
    with pytest.raises(CommandRefused):
        lamp.switch()
    lamp.activate()
    assert lamp.switch()
    lamp.deactivate()
    assert lamp.state is State.INACTIVE
    lamp.shutdown()
    assert lamp.state is State.FINALIZED
    assert lamp.calls == ["configure", "activate", "deactivate", "shutdown"]


def test_shutdown_from_active_deactivates_first_and_is_idempotent():
    lamp = Lamp()
    lamp.bring_up()
    lamp.shutdown()
    lamp.shutdown()
    assert lamp.calls == ["configure", "activate", "deactivate", "shutdown"]


def test_failing_hook_enters_error_and_recovers():
    lamp = Lamp(fail_configure=True)
    with pytest.raises(DeviceUnavailable, match="lamp: not connected"):
        lamp.configure()
    assert lamp.state is State.ERROR
    lamp.fail_configure = False
    assert lamp.recover()
    lamp.bring_up()
    assert lamp.state is State.ACTIVE


def test_unrecoverable_error_stays():
    lamp = Lamp(fail_configure=True, recoverable=False)
    with pytest.raises(DeviceUnavailable):
        lamp.bring_up()
    assert not lamp.recover()
    with pytest.raises(DeviceUnavailable):
        lamp.bring_up()
    assert lamp.state is State.ERROR


def test_library_exception_in_hook_is_wrapped_with_device_name():
    class Broken(Lamp):
        def on_activate(self):
            raise RuntimeError("bus off")

    lamp = Broken()
    lamp.configure()
    with pytest.raises(DeviceFault, match="lamp: activate failed: bus off"):
        lamp.activate()
    assert lamp.state is State.ERROR


def test_illegal_transition_refused():
    lamp = Lamp()
    with pytest.raises(CommandRefused, match="cannot activate from state unconfigured"):
        lamp.activate()
