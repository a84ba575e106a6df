"""Benchmark of the CANopen mount on the strict simulated drives (in-process bus, same process).

Prints JSON:

- ``ack_latency_ms``: command -> acknowledgement, from writing a set-point
  (RPDO: target + new-set-point bit) to reading the drive's set-point
  acknowledge (SYNC -> TPDO with statusword bit 12); median and p95;
- ``sdo_round_trip_ms``: one SDO upload of the statusword (request ->
  answer) on the in-process bus the simulated devices use, and as its
  baseline, measured in the same run, ``sdo_round_trip_virtual_ms``: the same
  upload from the same simulated drive through python-can's ``virtual``
  interface (a queue and a receive thread per bus);
- ``sweep``: a full scan sweep (``sweep_path``: both axes turning together
  over two turns) through ``move_to`` on a SimClock: wall seconds the driver
  needs, simulated seconds the motion takes, and the simulated seconds of the
  same sweep on the bare mechanics (no bus) as its baseline.

    python bench/can.py [--repeats 200] [--frames 24]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

# this file is bench/can.py: its folder must not shadow python-can's ``can`` package
_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _HERE]
sys.path.insert(0, str(_HERE.parent))

from drivers.canopen import DRIVE_EDS as DRIVE_EDS_PATH  # noqa: E402
from drivers.canopen.axis import CW_CHANGE_IMMEDIATELY, CW_ENABLE, CW_NEW_SETPOINT, SW_SETPOINT_ACK  # noqa: E402
from drivers.canopen.sim.mechanics import MountMechanics  # noqa: E402
from drivers.canopen.mount import CiA402Mount  # noqa: E402
from drivers.clock import SimClock  # noqa: E402
from drivers.mount_model import sweep_path  # noqa: E402
from drivers.registry import DriverContext  # noqa: E402

AXES = {name: {"node_id": nid, "counts_per_rad": 32595.9, "min": -0.5, "max": 0.5, "velocity": 1.0,
               "acceleration": 4.0, "homing_method": 35} for name, nid in (("pan", 11), ("tilt", 12))}


def stats(samples_s: list[float]) -> dict:
    a = np.asarray(samples_s) * 1000.0
    return {"median": round(float(np.median(a)), 4), "p95": round(float(np.percentile(a, 95)), 4), "n": len(a)}


def make_mount(clock) -> CiA402Mount:
    mount = CiA402Mount.from_params("mount", {"interface": "virtual", "channel": "bench", "simulate": True,
                                              "axes": AXES}, DriverContext(clock=clock))
    mount.bring_up()
    return mount


def ack_latency(mount: CiA402Mount, repeats: int) -> list[float]:
    axis = mount.axes[0]
    out = []
    for i in range(repeats):
        target = axis.to_counts(0.001 * (i % 20))
        t0 = time.perf_counter()
        axis.write_setpoint(target, CW_ENABLE | CW_CHANGE_IMMEDIATELY | CW_NEW_SETPOINT)
        while True:
            mount._read_status()
            if axis.status.statusword & SW_SETPOINT_ACK:
                break
        out.append(time.perf_counter() - t0)
        axis.write_controlword(CW_ENABLE | CW_CHANGE_IMMEDIATELY)
        while True:
            mount._read_status()
            if not axis.status.statusword & SW_SETPOINT_ACK:
                break
    mount.move_to(0.0, 0.0, timeout=5.0)
    return out


def sdo_round_trip(mount: CiA402Mount, repeats: int) -> list[float]:
    node = mount.axes[0].node
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        node.sdo[0x6041].raw
        out.append(time.perf_counter() - t0)
    return out


def sdo_round_trip_virtual(clock, repeats: int) -> list[float]:
    """The same SDO upload against the same simulated drive, through python-can's virtual interface."""
    import canopen

    from drivers.canopen.sim import Drive402Model

    device_side, master = canopen.Network(), canopen.Network()
    device_side.connect(interface="virtual", channel="bench-virtual", receive_own_messages=False)
    master.connect(interface="virtual", channel="bench-virtual", receive_own_messages=False)
    try:
        drive = Drive402Model(11, "pan", MountMechanics(clock), clock)
        device_side.add_node(drive)
        drive.power_on()
        node = master.add_node(11, str(DRIVE_EDS_PATH))
        out = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            node.sdo.upload(0x6041, 0)
            out.append(time.perf_counter() - t0)
        return out
    finally:
        master.disconnect()
        device_side.disconnect()


def sweep(mount: CiA402Mount, clock: SimClock, frames: int) -> dict:
    path = sweep_path(frames, amplitude=0.3)
    t_sim, t_wall = clock.now(), time.perf_counter()
    for pan, tilt in path:
        mount.move_to(pan, tilt, timeout=10.0)
    wall, sim = time.perf_counter() - t_wall, clock.now() - t_sim
    # the same points on the bare mechanics, polled at the same period: the motion's own duration
    bare_clock = SimClock()
    bare = MountMechanics(bare_clock)
    start = bare_clock.now()
    for point in path:
        for axis, target in zip(("pan", "tilt"), point):
            bare.command(axis, target, 1.0, 4.0)
        while not (bare.at_target("pan") and bare.at_target("tilt")):
            bare_clock.advance(mount.poll_period)
    return {"frames": frames, "wall_s": round(wall, 4), "sim_s": round(sim, 4),
            "baseline_bare_mechanics_sim_s": round(bare_clock.now() - start, 4),
            "wall_per_move_ms": round(1000 * wall / frames, 3)}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=200)
    ap.add_argument("--frames", type=int, default=24)
    args = ap.parse_args(argv)
    clock = SimClock()
    mount = make_mount(clock)
    try:
        result = {
            "bench": "can",
            "ack_latency_ms": stats(ack_latency(mount, args.repeats)),
            "sdo_round_trip_ms": stats(sdo_round_trip(mount, args.repeats)),
            "sdo_round_trip_virtual_ms": stats(sdo_round_trip_virtual(SimClock(), args.repeats)),
            "sweep": sweep(mount, clock, args.frames),
        }
    finally:
        mount.shutdown()
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
