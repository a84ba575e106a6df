"""What every simulated CANopen node shares: NMT, heartbeat on the simulated clock, muting.

A :class:`SimulatedNode` is a ``canopen.LocalNode`` built from an EDS. The
library's LocalNode answers SDOs from its dictionary and follows NMT
commands, but it does not act on PDOs, does not answer SYNC and produces its
heartbeat on a wall-clock thread. This base class adds:

- the heartbeat, sent from :meth:`tick` whenever the node's clock has moved
  past the next period (so under a SimClock it follows simulated time);
- the PDO configuration the master wrote over SDO, (re)read when the node
  enters OPERATIONAL, with subclasses told about received RPDOs
  (:meth:`on_object_written`, for SDO and RPDO alike) and asked to fill their TPDOs on SYNC (:meth:`fill_tpdo`);
- fault injection for tests: :meth:`mute` (no SDO, PDO or heartbeat answer:
  a dead or unplugged node) and :meth:`stop_heartbeat` (heartbeat lost only).
"""

from __future__ import annotations

import struct
import threading

import canopen
from canopen.nmt import NMT_STATES

_STATE_CODE = {name: code for code, name in NMT_STATES.items()}
SYNC_COB_ID = 0x80


class NoFaults:
    """The fault source of a node nothing goes wrong with: ``active(kind)`` / ``clear(kind)``."""

    def active(self, kind: str) -> bool:
        return False

    def clear(self, kind: str) -> bool:
        return True


def _unsubscribe(network, can_id, callback) -> None:
    """Remove ``callback`` for ``can_id`` if it is subscribed (the library raises otherwise)."""
    if callback in network.subscribers.get(can_id, ()):
        network.unsubscribe(can_id, callback)


class SimulatedNode(canopen.LocalNode):
    """A LocalNode with SYNC-driven TPDOs and a heartbeat on ``clock``."""

    def __init__(self, node_id: int, eds: str, clock) -> None:
        super().__init__(node_id, str(eds))
        self.clock = clock
        self.lock = threading.RLock()
        self.muted = False
        self.heartbeat_enabled = True
        self._heartbeat_period = 0.0
        self._next_heartbeat = 0.0
        self._pdo_dirty = True
        self._subscribed_rpdos: list = []
        self.add_write_callback(self._on_write)

    # -- bus -----------------------------------------------------------
    def associate_network(self, network) -> None:
        super().associate_network(network)
        # SDO requests go through a gate so a muted node stays silent
        network.unsubscribe(self.sdo.rx_cobid, self.sdo.on_request)
        network.subscribe(self.sdo.rx_cobid, self._on_sdo_request)
        network.subscribe(0, self._on_nmt)
        network.subscribe(SYNC_COB_ID, self._on_sync)

    def remove_network(self) -> None:
        network = self.network
        for can_id, callback in ((self.sdo.rx_cobid, self._on_sdo_request), (0, self._on_nmt),
                                 (SYNC_COB_ID, self._on_sync)):
            _unsubscribe(network, can_id, callback)
        for pdo_map in self._subscribed_rpdos:
            _unsubscribe(network, pdo_map.cob_id, pdo_map.on_message)
        self._subscribed_rpdos = []
        network.subscribe(self.sdo.rx_cobid, self.sdo.on_request)  # what LocalNode expects to remove
        super().remove_network()

    def boot(self) -> None:
        """Power on: send the boot-up message and enter PRE-OPERATIONAL."""
        self.nmt.send_command(129)  # reset node: the boot-up frame
        self.nmt.send_command(128)  # pre-operational
        self.nmt.stop_heartbeat()  # the library's wall-clock heartbeat: ours runs on the clock
        self._heartbeat_period = self.sdo[0x1017].raw / 1000.0
        self._next_heartbeat = self.clock.now()

    # -- fault injection -----------------------------------------------
    def mute(self, muted: bool = True) -> None:
        """Stop (or resume) answering anything, as a node that lost power or its cable."""
        self.muted = muted

    def stop_heartbeat(self) -> None:
        """Keep answering SDO and PDO but send no more heartbeats."""
        self.heartbeat_enabled = False

    # -- time ----------------------------------------------------------
    def tick(self, now: float) -> None:
        """Called after every clock advance: send the heartbeat when it is due, then :meth:`on_tick`."""
        self.on_tick(now)
        if self.muted:
            return
        if self.heartbeat_enabled and self._heartbeat_period > 0 and now >= self._next_heartbeat:
            self.network.send_message(0x700 + self.id, bytes([_STATE_CODE.get(self.nmt.state, 0)]))
            # one frame per due period even after a long jump of simulated time
            self._next_heartbeat = now + self._heartbeat_period

    def on_tick(self, now: float) -> None:
        """Subclasses: look at the world (faults) once per clock advance."""

    # -- handlers (bus thread) -----------------------------------------
    def _on_sdo_request(self, can_id, data, timestamp) -> None:
        if not self.muted:
            with self.lock:
                self.sdo.on_request(can_id, data, timestamp)

    def _on_write(self, index, subindex, od, data) -> None:
        if index == 0x1017:
            self.nmt.stop_heartbeat()
            self._heartbeat_period = struct.unpack_from("<H", data)[0] / 1000.0
            self._next_heartbeat = self.clock.now()
        elif 0x1400 <= index <= 0x1BFF:
            self._pdo_dirty = True
        else:
            self.on_object_written(index, subindex, od.decode_raw(data))

    def _on_nmt(self, can_id, data, timestamp) -> None:
        if self.muted:
            return
        self.nmt.stop_heartbeat()
        if self.nmt.state == "OPERATIONAL" and self._pdo_dirty:
            self._load_pdo_configuration()

    def _load_pdo_configuration(self) -> None:
        """Read the PDO maps from our own dictionary (what the master configured over SDO)."""
        with self.lock:
            for pdo_map in self._subscribed_rpdos:
                _unsubscribe(self.network, pdo_map.cob_id, pdo_map.on_message)
            self.tpdo.read(from_od=False)
            self.rpdo.read(from_od=False)
            # TPDOs are ours to send: the library subscribed them as if received
            for pdo_map in self.tpdo.map.values():
                _unsubscribe(self.network, pdo_map.cob_id, pdo_map.on_message)
            self._subscribed_rpdos = [m for m in self.rpdo.map.values() if m.enabled]
            for pdo_map in self._subscribed_rpdos:
                pdo_map.add_callback(self._on_rpdo_message)
            self._pdo_dirty = False

    def _on_rpdo_message(self, pdo_map) -> None:
        if self.muted or self.nmt.state != "OPERATIONAL":
            return
        values = [(var.index, var.subindex, var.od, var.data) for var in pdo_map if var.length]
        with self.lock:
            # store as an SDO download would, so both paths run the same write hooks;
            # objects are written in mapping order except that a controlword goes last,
            # after the target it commands
            values.sort(key=lambda v: v[0] == 0x6040)
            for index, subindex, od, data in values:
                self.set_data(index, subindex, bytes(data))

    def _on_sync(self, can_id, data, timestamp) -> None:
        if self.muted or self.nmt.state != "OPERATIONAL":
            return
        with self.lock:
            for pdo_map in self.tpdo.map.values():
                if not pdo_map.enabled or pdo_map.trans_type is None or pdo_map.trans_type > 240:
                    continue
                values = self.fill_tpdo()
                for var in pdo_map:
                    if var.length and var.index in values:
                        var.raw = values[var.index]
                pdo_map.transmit()

    # -- for subclasses ------------------------------------------------
    def on_object_written(self, index: int, subindex: int, value) -> None:
        """Act on an object written by SDO or RPDO (decoded value); called before it is stored."""

    def fill_tpdo(self) -> dict[int, int]:
        """The current values of mappable objects (``{index: raw}``) for the TPDOs sent on SYNC."""
        return {}
