"""The mount against real drives' EDS files (../shared/eds): as the master's EDS, as the simulated drive's, both.

A vendor file as the master's EDS means the driver works from what that drive
declares; as the simulated drive's dictionary it means the drive has only
those objects (absent ones are aborted 0x06020000 / 0x06090011) and only those
PDO mappings. The shipped ``cia402_servo`` EDS plays the other side.
"""

from __future__ import annotations

import pytest
from canopen.sdo import SdoAbortedError

from drivers.canopen import DRIVE_EDS
from drivers.errors import DeviceFault

from .conftest import DRIVE_EDS_FILES, HOMING_OBJECTS, vendor_eds, with_axes

SHIPPED = str(DRIVE_EDS)


def _homing(master: str, drive: str) -> dict:
    """A switch method where both EDS files have the homing objects, else none (the drives' encoders absolute)."""
    both = all(HOMING_OBJECTS.get(name, True) for name in (master, drive))
    return with_axes(homing_method=19) if both else with_axes(homing_method=0)


@pytest.mark.parametrize("vendor", DRIVE_EDS_FILES)
@pytest.mark.parametrize("side", ["both", "master", "drive"])
def test_the_mount_works_from_each_vendor_eds(make_mount, context, vendor, side):
    master = vendor_eds(vendor) if side in ("both", "master") else SHIPPED
    drive = vendor_eds(vendor) if side in ("both", "drive") else SHIPPED
    names = (vendor if side != "drive" else "shipped", vendor if side != "master" else "shipped")
    mount = make_mount(axes=_homing(*names), eds=master, simulation={"eds": drive})
    mount.bring_up()
    mechanics = context.shared["sim_mount_mechanics"]
    state = mount.move_to(0.3, -0.2, timeout=5.0)
    assert (state.pan, state.tilt) == pytest.approx((0.3, -0.2), abs=1e-4)
    assert (mechanics.position("pan"), mechanics.position("tilt")) == pytest.approx((0.3, -0.2), abs=1e-4)
    assert mount.home(timeout=5.0).pan == pytest.approx(0.0, abs=1e-4)
    mount.start_move(-0.3, 0.3, timeout=5.0)
    context.clock.advance(0.3)
    mount.deactivate()  # mid-move: halt, standstill, then the power stage
    for drive_model in mount.sim_drives.values():
        assert drive_model.violations == []
        assert drive_model.state == "READY TO SWITCH ON"


def test_the_library_pdo_save_fails_on_an_ipos_as_issue_14_says_and_the_driver_does_not(make_mount):
    """canopen's PdoMap.save() writes the inhibit time its master EDS declares (0x14xx:3, as the EDS shipped
    before had); an iPOS has no such sub-index: aborted 0x06090011, "drive refused the PDO mapping"."""
    import canopen
    from canopen.objectdictionary import UNSIGNED16, ODVariable

    mount = make_mount(axes=with_axes(homing_method=0), simulation={"eds": vendor_eds("technosoft_iPOS.eds")})
    mount.bring_up()  # the driver writes only COB-ID, transmission type and mapping: fine
    node = mount.axes[0].node
    inhibit = ODVariable("Inhibit time", 0x1401, 3)
    inhibit.data_type, inhibit.access_type = UNSIGNED16, "rw"
    node.object_dictionary[0x1401].add_member(inhibit)
    rpdo = canopen.pdo.RPDO(node)
    rpdo.network = node.network
    rpdo.read(from_od=True)
    rpdo[2].inhibit_time = 0
    with pytest.raises(SdoAbortedError) as caught:
        rpdo[2].save()  # RPDO2, which the driver does not use
    assert caught.value.code == 0x06090011


def test_a_drive_without_0x603f_reports_its_fault_by_the_emcy_code(make_mount, context):
    mount = make_mount(axes=with_axes(homing_method=0), eds=vendor_eds("technosoft_iPOS.eds"))
    mount.bring_up()
    mount.start_move(0.4, 0.4, timeout=5.0)
    context.clock.advance(0.2)
    mount.sim_drives["pan"].inject_lasting_fault(0x7300)
    with pytest.raises(DeviceFault, match=r"mount/pan \(node 11\): drive in FAULT \(error code 0x7300 "
                                          r"\(sensor fault\)\)"):
        mount._wait_settled()


def test_prl120_moves_with_target_and_mode_display_by_sdo(make_mount):
    eds = vendor_eds("PRL120.eds")
    mount = make_mount(axes=with_axes(homing_method=0), eds=eds)
    mount.bring_up()
    assert "not in PDOs (read/written by SDO): 0x6061, 0x607A" in mount.axes[0].notes
    assert mount.move_to(0.2, 0.1, timeout=5.0).tilt == pytest.approx(0.1, abs=1e-4)


def test_a_homing_method_for_a_drive_without_homing_objects_is_refused(make_mount):
    mount = make_mount(axes=with_axes(homing_method=19), eds=vendor_eds("Schunk.eds"))
    with pytest.raises(DeviceFault, match=r"mount/pan \(node 11\): has no homing method object 0x6098 .*"
                                          r"set homing_method: 0 if its encoder is absolute"):
        mount.bring_up()


def test_too_coarse_units_are_refused_naming_the_quantity(make_mount):
    """Velocity in increments per millisecond leaves 1 rad/s^2 at 0.03 units: the drive would never move."""
    mount = make_mount(axes=with_axes(homing_method=0, time_base=0.001), eds=vendor_eds("technosoft_iPOS.eds"),
                       simulation={"time_base": 0.001})
    with pytest.raises(DeviceFault, match=r"mount/pan \(node 11\): acceleration \(rad/s\^2\) 1 is 0.0326 drive "
                                          r"units, which rounds to 0 .*factors: in the profile"):
        mount.bring_up()


def test_units_follow_the_drives_factor_group_and_time_base(make_mount, context, sim_clock):
    """An iPOS-like drive counting velocity in increments per millisecond: the profile says so (time_base)."""
    eds = vendor_eds("technosoft_iPOS.eds")
    factors = {"position": [2, 1], "acceleration": [1, 1000]}  # acceleration in 1/1000 increment per ms^2
    mount = make_mount(axes=with_axes(homing_method=0, time_base=0.001, factors=factors), eds=eds,
                       simulation={"time_base": 0.001})
    mount.bring_up()
    pan = mount.sim_drives["pan"]
    assert (pan.value(0x6093, 1), pan.value(0x6093, 2)) == (2, 1)  # written, then read back
    assert mount.axes[0].units.position == pytest.approx(32595.9 / 2)
    assert pan.value(0x6081) == round(0.5 * 32595.9 * 0.001)  # 0.5 rad/s in increments per ms
    assert pan.value(0x6083) == round(1.0 * 32595.9 * 1e-6 * 1000)
    start = sim_clock.now()
    mount.move_to(0.3, -0.2, timeout=5.0)
    assert sim_clock.now() - start == pytest.approx(1.1, abs=0.05)  # the profile's speeds, as on the shipped EDS
    assert context.shared["sim_mount_mechanics"].position("pan") == pytest.approx(0.3, abs=1e-4)
