"""A simulated CANopen device built from a real EDS that holds its master to CiA 301.

:class:`StrictNode` is a ``canopen.LocalNode`` (its SDO server answers from
the EDS's object dictionary: an object the EDS lacks is aborted with
0x06020000, a missing sub-index with 0x06090011, a write to a read-only
object with 0x06010002) with the rest of CiA 301 a master can get wrong:

- value range: a write outside the EDS's LowLimit / HighLimit is aborted with
  0x06090031 (too high) / 0x06090032 (too low);
- PDO communication (0x1400.., 0x1800..), following CiA 301's procedure and
  CANopenNode's implementation of it (``301/CO_PDO.c``): the COB-ID may only
  change while the PDO is invalid (bit 31 set), bits 11..29 must be 0, a
  restricted CAN-ID (NMT, SYNC/EMCY, SDO, heartbeat ranges) or an empty
  mapping cannot be made valid, transmission types 241..253 are refused, the
  inhibit time and SYNC start value only change while invalid: each refused
  with 0x06090030 (invalid value);
- PDO mapping (0x1600.., 0x1A00..): entries may only be written while the
  PDO is invalid and sub-index 0 is 0 (else 0x06010000, as CANopenNode); an
  entry must name an existing, PDO-mappable object of the right direction and
  its full length (0x06020000 / 0x06090011 / 0x06040041); sub-index 0 may not
  exceed the entries or 64 bits (0x06040042);
- heartbeat consumer (0x1016): a node id may appear only once with a non-zero
  time (0x06040043); monitoring starts with the first heartbeat received and
  a heartbeat missing for the configured time is an EMCY 0x8130 and a call to
  :meth:`on_heartbeat_lost`;
- NMT: SDO is served in PRE-OPERATIONAL and OPERATIONAL, PDOs only in
  OPERATIONAL; in STOPPED only NMT is heard. Reset node / communication
  restores the EDS's values and sends the boot-up message;
- PDOs: a synchronous RPDO (type 0..240) takes effect at the next SYNC,
  event-driven ones (254, 255) at once; an RPDO of the wrong length is not
  processed (EMCY 0x8210 / 0x8220); synchronous TPDOs go out on every n-th
  SYNC (type n), type 0 after a SYNC when their data changed, event-driven
  ones when their data changed or their event timer elapsed;
- the heartbeat producer (0x1017) runs on the device's clock.

Everything happens under ``lock`` and at the clock's time of the call. The
frames a node receives come from the in-process bus (:mod:`.bus`), in the
sender's thread; :meth:`tick` is called after every clock advance.
``events`` records what the device did that a test may check (reactions,
and ``violation`` entries for master behaviour the specification allows the
device to survive but that a correct master never shows).
"""

from __future__ import annotations

import threading

import canopen
from canopen.network import _UNINITIALIZED_NETWORK
from canopen.objectdictionary import NUMBER_TYPES, ODVariable
from canopen.sdo import SdoAbortedError

from ..dictionary import load_dictionary, variable

INITIALISING, STOPPED, OPERATIONAL, PRE_OPERATIONAL = 0x00, 0x04, 0x05, 0x7F
NMT_NAMES = {INITIALISING: "INITIALISING", STOPPED: "STOPPED", OPERATIONAL: "OPERATIONAL",
             PRE_OPERATIONAL: "PRE-OPERATIONAL"}
SYNC_COB_ID = 0x80

ABORT_UNSUPPORTED_ACCESS = 0x06010000
ABORT_NOT_IN_OD = 0x06020000
ABORT_NOT_MAPPABLE = 0x06040041
ABORT_PDO_LENGTH = 0x06040042
ABORT_INCOMPATIBLE = 0x06040043
ABORT_NO_SUBINDEX = 0x06090011
ABORT_INVALID_VALUE = 0x06090030
ABORT_VALUE_TOO_HIGH = 0x06090031
ABORT_VALUE_TOO_LOW = 0x06090032
ABORT_DEVICE_STATE = 0x08000022

EMCY_HEARTBEAT = 0x8130
EMCY_PDO_LENGTH = 0x8210
EMCY_PDO_TOO_LONG = 0x8220

DUMMY_BITS = {0x0001: 1, 0x0002: 8, 0x0003: 16, 0x0004: 32, 0x0005: 8, 0x0006: 16, 0x0007: 32}


def restricted_can_id(can_id: int) -> bool:
    """CAN-IDs a PDO may not use (CiA 301 table 'restricted CAN-IDs'; CANopenNode CO_IS_RESTRICTED_CAN_ID)."""
    return (can_id <= 0x7F or 0x101 <= can_id <= 0x180 or 0x581 <= can_id <= 0x5FF or 0x601 <= can_id <= 0x67F
            or 0x6E0 <= can_id <= 0x6FF or can_id >= 0x701)


def _is_comm(index: int) -> bool:
    return 0x1400 <= index <= 0x15FF or 0x1800 <= index <= 0x19FF


def _is_map(index: int) -> bool:
    return 0x1600 <= index <= 0x17FF or 0x1A00 <= index <= 0x1BFF


class _Pdo:
    """A valid PDO as its communication and mapping objects say now."""

    def __init__(self, can_id: int, kind: int, timer: float, entries: list[tuple[int, int, int]]) -> None:
        self.can_id, self.kind, self.timer, self.entries = can_id, kind, timer, entries


class _Consumer:
    def __init__(self, time_s: float) -> None:
        self.time = time_s
        self.last: float | None = None  # None: no heartbeat yet (not monitored)
        self.lost = False


class StrictNode(canopen.LocalNode):
    """See the module docstring. Subclasses implement :meth:`read_object`, :meth:`check_write`, :meth:`on_written`."""

    def __init__(self, node_id: int, eds, clock, *, device_type: int | None = None) -> None:
        super().__init__(node_id, load_dictionary(eds, node_id))
        self._write_callbacks.remove(self.nmt.on_write)  # the library's heartbeat runs on a wall-clock thread
        self.add_read_callback(self._read_hook)
        self.clock = clock
        self.lock = threading.RLock()
        self.device_type = device_type
        self.muted = False
        self.heartbeat_enabled = True
        self.nmt_state = INITIALISING
        self.events: list[dict] = []
        self._dynamic_subs: list[tuple[int, object]] = []
        self._hb_period = 0.0
        self._hb_next = 0.0
        self._consumers: dict[int, _Consumer] = {}
        self._sync_count = 0
        self._pending_rpdo: dict[int, bytes] = {}
        self._tpdo_sent: dict[int, tuple[bytes, float]] = {}
        self._pdos: dict[int, _Pdo] = {}  # the valid PDOs by communication index, as configured now

    # ------------------------------------------------------------ bus
    def associate_network(self, network) -> None:
        if self.has_network():
            raise RuntimeError("Node is already associated with a network")
        self.network = network
        for part in (self.sdo, self.tpdo, self.rpdo, self.nmt, self.emcy):
            part.network = network
        network.subscribe(self.sdo.rx_cobid, self._on_sdo_request)
        network.subscribe(0, self._on_nmt)
        network.subscribe(SYNC_COB_ID, self._on_sync)

    def remove_network(self) -> None:
        if not self.has_network():
            return
        network = self.network
        for can_id, callback in [(self.sdo.rx_cobid, self._on_sdo_request), (0, self._on_nmt),
                                 (SYNC_COB_ID, self._on_sync)] + self._dynamic_subs:
            if callback in network.subscribers.get(can_id, ()):
                network.unsubscribe(can_id, callback)
        self._dynamic_subs = []
        self.network = _UNINITIALIZED_NETWORK
        for part in (self.sdo, self.tpdo, self.rpdo, self.nmt, self.emcy):
            part.network = _UNINITIALIZED_NETWORK

    def send(self, can_id: int, data: bytes) -> None:
        if not self.muted and self.has_network():
            self.network.send_message(can_id, data)

    # ------------------------------------------------------------ life
    def power_on(self) -> None:
        """Power up: the EDS's values, boot-up message, PRE-OPERATIONAL."""
        with self.lock:
            self._reset(communication_only=False)
            self._boot()

    def _reset(self, communication_only: bool) -> None:
        for index in list(self.data_store):
            if not communication_only or index < 0x2000:
                del self.data_store[index]
        for index, obj in self.object_dictionary.items():
            if communication_only and index >= 0x2000:
                continue
            for var in ([obj] if isinstance(obj, ODVariable) else obj.values()):
                if var.value is None and var.default is None and var.data_type in NUMBER_TYPES:
                    self.data_store.setdefault(var.index, {})[var.subindex] = var.encode_raw(0)
        if self.device_type is not None and 0x1000 in self.object_dictionary:
            self.data_store.setdefault(0x1000, {})[0] = self.object_dictionary[0x1000].encode_raw(self.device_type)
        self._pending_rpdo.clear()
        self._tpdo_sent.clear()
        self.on_reset(communication_only)
        self._reconfigure()

    def _boot(self) -> None:
        self.nmt_state = INITIALISING
        self.send(0x700 + self.id, b"\x00")
        self.nmt_state = PRE_OPERATIONAL
        self._hb_next = self.clock.now() + self._hb_period

    # ------------------------------------------------------------ fault injection
    def mute(self, muted: bool = True) -> None:
        """Answer nothing at all (lost power or cable) until unmuted."""
        self.muted = muted

    def stop_heartbeat(self) -> None:
        """Keep answering SDO and PDO, but send no more heartbeats."""
        self.heartbeat_enabled = False

    # ------------------------------------------------------------ object access
    def value(self, index: int, subindex: int = 0):
        """The object's current value (decoded), as an SDO upload would return it."""
        var = variable(self.object_dictionary, index, subindex)
        return var.decode_raw(self.get_data(index, subindex))

    def has(self, index: int, subindex: int | None = None) -> bool:
        """Does this device's dictionary (its EDS) have the object (and sub-index)?"""
        if index not in self.object_dictionary:
            return False
        obj = self.object_dictionary[index]
        return subindex is None or (subindex == 0 if isinstance(obj, ODVariable) else subindex in obj)

    def _read_hook(self, index, subindex, od):
        return self.read_object(index, subindex)

    def set_data(self, index: int, subindex: int, data: bytes, check_writable: bool = False) -> None:
        """An SDO download (``check_writable``) or an internal write, checked by the rules of the module docstring."""
        with self.lock:
            now = self.clock.now()
            self.advance(now)
            obj = self._find_object(index, subindex)
            if check_writable and not obj.writable:
                raise SdoAbortedError(0x06010002)
            if obj.data_type in NUMBER_TYPES and 8 * len(data) != len(obj):
                raise SdoAbortedError(0x06070010)
            value = obj.decode_raw(data)
            if obj.data_type in NUMBER_TYPES:
                if obj.max is not None and value > obj.max:
                    raise SdoAbortedError(ABORT_VALUE_TOO_HIGH)
                if obj.min is not None and value < obj.min:
                    raise SdoAbortedError(ABORT_VALUE_TOO_LOW)
            if _is_comm(index):
                self._check_pdo_comm(index, subindex, value)
            elif _is_map(index):
                self._check_pdo_map(index, subindex, value)
            elif index == 0x1016 and subindex > 0:
                self._check_consumer(subindex, value)
            self.check_write(index, subindex, value)
            super().set_data(index, subindex, data)
            if index == 0x1017 or index == 0x1016 or _is_comm(index) or _is_map(index):
                self._reconfigure()
            self.on_written(index, subindex, value)

    # ------------------------------------------------------------ PDO rules
    def _cob(self, comm: int) -> int:
        return int(self.value(comm, 1))

    def _valid(self, comm: int) -> bool:
        return self.has(comm, 1) and not self._cob(comm) & 0x80000000

    def _mapping(self, map_index: int) -> list[tuple[int, int, int]]:
        """(index, subindex, bits) of the enabled entries of a mapping object."""
        if not self.has(map_index, 0):
            return []
        out = []
        for sub in range(1, int(self.value(map_index, 0)) + 1):
            raw = int(self.value(map_index, sub))
            out.append((raw >> 16, (raw >> 8) & 0xFF, raw & 0xFF))
        return out

    def _check_pdo_comm(self, index: int, subindex: int, value: int) -> None:
        valid = self._valid(index)
        if subindex == 1:
            can_id, new_valid = value & 0x7FF, not value & 0x80000000
            mapping = index + 0x200
            if (value & 0x3FFFF800 or (new_valid and valid and can_id != self._cob(index) & 0x7FF)
                    or (new_valid and restricted_can_id(can_id))
                    or (new_valid and (not self.has(mapping, 0) or int(self.value(mapping, 0)) == 0))):
                raise SdoAbortedError(ABORT_INVALID_VALUE)
        elif subindex == 2:
            if 241 <= value <= 253:
                raise SdoAbortedError(ABORT_INVALID_VALUE)
        elif subindex == 3 and index >= 0x1800:
            if valid:
                raise SdoAbortedError(ABORT_INVALID_VALUE)
        elif subindex == 6:
            if valid or value > 240:
                raise SdoAbortedError(ABORT_INVALID_VALUE)

    def _entry_ok(self, raw: int, rpdo: bool) -> int:
        """The bit length of a mapping entry, or an SDO abort for an entry that cannot be mapped."""
        index, subindex, bits = raw >> 16, (raw >> 8) & 0xFF, raw & 0xFF
        if raw == 0:
            return 0
        if index in DUMMY_BITS and subindex == 0:
            if bits != DUMMY_BITS[index]:
                raise SdoAbortedError(ABORT_NOT_MAPPABLE)
            return bits
        if index not in self.object_dictionary:
            raise SdoAbortedError(ABORT_NOT_IN_OD)
        var = variable(self.object_dictionary, index, subindex)
        if var is None:
            raise SdoAbortedError(ABORT_NO_SUBINDEX)
        usable = var.writable if rpdo else var.readable
        if not var.pdo_mappable or not usable or bits != len(var):
            raise SdoAbortedError(ABORT_NOT_MAPPABLE)
        return bits

    def _check_pdo_map(self, index: int, subindex: int, value: int) -> None:
        comm = index - 0x200
        count = int(self.value(index, 0))
        if self._valid(comm) or (count != 0 and subindex > 0):
            raise SdoAbortedError(ABORT_UNSUPPORTED_ACCESS)
        rpdo = index < 0x1A00
        if subindex == 0:
            entries = [s for s in self.object_dictionary[index] if s > 0]
            if value > len(entries):
                raise SdoAbortedError(ABORT_PDO_LENGTH)
            bits = sum(self._entry_ok(int(self.value(index, s)), rpdo) for s in range(1, value + 1))
            if bits > 64:
                raise SdoAbortedError(ABORT_PDO_LENGTH)
            if bits == 0 and value > 0:
                raise SdoAbortedError(ABORT_INVALID_VALUE)
        else:
            self._entry_ok(value, rpdo)

    def _check_consumer(self, subindex: int, value: int) -> None:
        node, time_ms = (value >> 16) & 0xFF, value & 0xFFFF
        if not (node and time_ms):
            return
        for sub in self.object_dictionary[0x1016]:
            if sub in (0, subindex):
                continue
            other = int(self.value(0x1016, sub))
            if (other >> 16) & 0xFF == node and other & 0xFFFF:
                raise SdoAbortedError(ABORT_INCOMPATIBLE)

    def _reconfigure(self) -> None:
        """Heartbeat period, consumers and RPDO subscriptions from the dictionary as it is now."""
        self._hb_period = int(self.value(0x1017)) / 1000.0 if self.has(0x1017) else 0.0
        self._hb_next = self.clock.now() + self._hb_period
        consumers = {}
        if self.has(0x1016):
            for sub in self.object_dictionary[0x1016]:
                if sub == 0:
                    continue
                raw = int(self.value(0x1016, sub))
                node, time_ms = (raw >> 16) & 0xFF, raw & 0xFFFF
                if node and time_ms:
                    old = self._consumers.get(node)
                    same = old is not None and old.time == time_ms / 1000.0
                    consumers[node] = old if same else _Consumer(time_ms / 1000.0)
        self._consumers = consumers
        self._pdos = {}
        for comm in self._rpdo_comms() + self._tpdo_comms():
            if self._valid(comm):
                timer = int(self.value(comm, 5)) / 1000.0 if self.has(comm, 5) else 0.0
                self._pdos[comm] = _Pdo(self._cob(comm) & 0x7FF, int(self.value(comm, 2)), timer,
                                        self._mapping(comm + 0x200))
        if not self.has_network():
            return
        for can_id, callback in self._dynamic_subs:
            if callback in self.network.subscribers.get(can_id, ()):
                self.network.unsubscribe(can_id, callback)
        self._dynamic_subs = []
        for comm, pdo in self._pdos.items():
            if comm < 0x1800:
                self._dynamic_subs.append((pdo.can_id, self._on_rpdo))
        for node in self._consumers:
            self._dynamic_subs.append((0x700 + node, self._on_heartbeat))
        for can_id, callback in self._dynamic_subs:
            self.network.subscribe(can_id, callback)

    def _rpdo_comms(self) -> list[int]:
        return [i for i in range(0x1400, 0x1600) if i in self.object_dictionary]

    def _tpdo_comms(self) -> list[int]:
        return [i for i in range(0x1800, 0x1A00) if i in self.object_dictionary]

    # ------------------------------------------------------------ received frames
    def _on_sdo_request(self, can_id, data, timestamp) -> None:
        if self.muted or self.nmt_state in (STOPPED, INITIALISING):
            return
        with self.lock:
            self.advance(self.clock.now())
            self.sdo.on_request(can_id, data, timestamp)

    def _on_nmt(self, can_id, data, timestamp) -> None:
        if self.muted or len(data) < 2:
            return
        command, node = data[0], data[1]
        if node not in (0, self.id):
            return
        with self.lock:
            now = self.clock.now()
            self.advance(now)
            old = self.nmt_state
            if command == 1:
                self.nmt_state = OPERATIONAL
            elif command == 2:
                self.nmt_state = STOPPED
            elif command == 128:
                self.nmt_state = PRE_OPERATIONAL
            elif command in (129, 130):
                self._reset(communication_only=command == 130)
                self._boot()
            if old != self.nmt_state:
                self._pending_rpdo.clear()
                self.on_nmt_state(old, self.nmt_state)

    def _on_heartbeat(self, can_id, data, timestamp) -> None:
        consumer = self._consumers.get(can_id - 0x700)
        if consumer is None or self.muted or not data:
            return
        with self.lock:
            if data[0] == INITIALISING:  # a boot-up message: the producer restarted, not a heartbeat
                consumer.last = None
                return
            consumer.last = self.clock.now()
            consumer.lost = False

    def _on_rpdo(self, can_id, data, timestamp) -> None:
        if self.muted or self.nmt_state != OPERATIONAL:
            return
        with self.lock:
            for comm, pdo in list(self._pdos.items()):
                if comm < 0x1800 and pdo.can_id == can_id:
                    if pdo.kind <= 240:
                        self._pending_rpdo[comm] = bytes(data)  # takes effect at the next SYNC
                    else:
                        self._apply_rpdo(comm, bytes(data))

    def _apply_rpdo(self, comm: int, data: bytes) -> None:
        if comm not in self._pdos:  # made invalid since the frame came
            return
        entries = self._pdos[comm].entries
        length = sum(bits for _, _, bits in entries) // 8
        if len(data) != length:
            self.emergency(EMCY_PDO_LENGTH if len(data) < length else EMCY_PDO_TOO_LONG)
            return
        self.advance(self.clock.now())
        written, offset = [], 0
        for index, subindex, bits in entries:
            chunk, offset = data[offset:offset + bits // 8], offset + bits // 8
            if index in DUMMY_BITS and subindex == 0:
                continue
            canopen.LocalNode.set_data(self, index, subindex, chunk)
            written.append((index, subindex))
        # a device samples a received PDO as a whole in its control cycle: the controlword is acted on
        # after the values it commands (a target mapped behind it)
        written.sort(key=lambda w: w[0] == 0x6040)
        for index, subindex in written:
            self.on_written(index, subindex, self.value(index, subindex))

    def _on_sync(self, can_id, data, timestamp) -> None:
        if self.muted or self.nmt_state != OPERATIONAL:
            return
        with self.lock:
            self.advance(self.clock.now())
            self._sync_count += 1
            pending, self._pending_rpdo = self._pending_rpdo, {}
            for comm, frame in pending.items():
                self._apply_rpdo(comm, frame)
            for comm, pdo in list(self._pdos.items()):
                if comm < 0x1800:
                    continue
                kind = pdo.kind
                if 1 <= kind <= 240 and self._sync_count % kind == 0:
                    self._transmit(comm)
                elif kind == 0 and self._tpdo_data(comm) != self._tpdo_sent.get(comm, (None,))[0]:
                    self._transmit(comm)

    # ------------------------------------------------------------ transmitted frames
    def _tpdo_data(self, comm: int) -> bytes:
        out = b""
        for index, subindex, bits in self._pdos[comm].entries:
            if index in DUMMY_BITS and subindex == 0:
                out += bytes(bits // 8)
            else:
                out += self.get_data(index, subindex)[: bits // 8]
        return out

    def _transmit(self, comm: int) -> None:
        data = self._tpdo_data(comm)
        self._tpdo_sent[comm] = (data, self.clock.now())
        self.send(self._pdos[comm].can_id, data)

    def emergency(self, code: int, register: int = 0x01) -> None:
        self.events.append({"t": self.clock.now(), "event": "emcy", "code": code})
        if not self.muted and self.has_network():
            self.emcy.send(code, register)

    def violation(self, message: str) -> None:
        """Record master behaviour that a correct master never shows (tests assert there is none)."""
        self.events.append({"t": self.clock.now(), "event": "violation", "message": message})

    @property
    def violations(self) -> list[str]:
        return [e["message"] for e in self.events if e["event"] == "violation"]

    # ------------------------------------------------------------ time
    def tick(self, now: float) -> None:
        """After every clock advance: the device's own timers, heartbeat consumers, producer, event TPDOs."""
        with self.lock:
            self.advance(now)
            self.on_tick(now)
            if self.muted:
                return
            for node, consumer in self._consumers.items():
                if consumer.last is not None and not consumer.lost and now - consumer.last > consumer.time + 1e-9:
                    consumer.lost = True
                    self.events.append({"t": now, "event": "heartbeat lost", "node": node})
                    self.emergency(EMCY_HEARTBEAT)
                    self.on_heartbeat_lost(node)
            if self.heartbeat_enabled and self._hb_period > 0 and now + 1e-9 >= self._hb_next:
                self.send(0x700 + self.id, bytes([self.nmt_state]))
                self._hb_next = max(self._hb_next + self._hb_period, now)  # one frame per advance at most
            if self.nmt_state == OPERATIONAL:
                for comm, pdo in list(self._pdos.items()):
                    if comm >= 0x1800 and pdo.kind >= 254:
                        last = self._tpdo_sent.get(comm)
                        timer = pdo.timer
                        if (last is None or self._tpdo_data(comm) != last[0]
                                or (timer > 0 and now - last[1] >= timer - 1e-9)):
                            self._transmit(comm)

    # ------------------------------------------------------------ for subclasses
    def advance(self, now: float) -> None:
        """Bring the device's own state up to ``now`` (called before every access)."""

    def on_tick(self, now: float) -> None:
        """Once per clock advance, after :meth:`advance`."""

    def on_reset(self, communication_only: bool) -> None:
        """After power-on or an NMT reset restored the EDS's values."""

    def read_object(self, index: int, subindex: int):
        """The current value of an object the device computes (statusword, position), or None for stored ones."""
        return None

    def check_write(self, index: int, subindex: int, value) -> None:
        """Raise SdoAbortedError to refuse a write (before it is stored)."""

    def on_written(self, index: int, subindex: int, value) -> None:
        """Act on a stored write (SDO or RPDO)."""

    def on_nmt_state(self, old: int, new: int) -> None:
        """The NMT state changed by a command."""

    def on_heartbeat_lost(self, node: int) -> None:
        """A consumed heartbeat is missing (CiA 301: EMCY sent; the device profile decides the rest)."""
