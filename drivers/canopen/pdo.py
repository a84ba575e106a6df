"""PDOs from the master's side: configured over SDO as CiA 301 prescribes, sent and decoded without the library's maps.

:func:`configure` maps one PDO following CiA 301's procedure for changing a
mapping (7.5.2.36): make the PDO invalid (COB-ID bit 31 set), write the
transmission type, set the mapping's sub-index 0 to 0, write the entries,
set sub-index 0 to their count, make the PDO valid again. It writes only
sub-indices 0..2 of the communication record (COB-ID, transmission type),
which every device has: ``canopen``'s ``PdoMap.save()`` also writes the
inhibit time and event timer its *own* EDS declares (0x1400:3 for an RPDO,
which a Technosoft iPOS lacks: abort 0x06090011, issue 14).

A device that refuses an entry (0x06040041 "cannot be mapped", 0x06020000
"object does not exist", 0x06090011 "sub-index does not exist") raises
:class:`EntryRefused` naming it: the caller maps without it and moves that
object over SDO instead (a SCHUNK PRL 120 maps neither 0x6061 nor 0x607A).

:class:`PdoLayout` packs and unpacks the PDO's data by the master's
dictionary (data types of the mapped objects).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

from canopen.sdo import SdoAbortedError

from .dictionary import variable

PDO_INVALID = 0x80000000
REFUSED_ENTRY = (0x06040041, 0x06020000, 0x06090011)


class EntryRefused(Exception):
    def __init__(self, index: int, subindex: int, code: int) -> None:
        self.index, self.subindex, self.code = index, subindex, code
        super().__init__(f"0x{index:04X}:{subindex} refused for a PDO (abort 0x{code:08X})")


@dataclass(frozen=True)
class PdoLayout:
    """One PDO: its CAN-ID and the objects it carries, in order (index, subindex, ODVariable of the master)."""

    can_id: int
    entries: tuple

    def objects(self) -> tuple[int, ...]:
        return tuple(index for index, _, _ in self.entries)

    def encode(self, values: dict[int, int]) -> bytes:
        return b"".join(var.encode_raw(values[index]) for index, _, var in self.entries)

    def decode(self, data: bytes) -> dict[int, int] | None:
        """Values by index, or None for a frame of the wrong length."""
        if len(data) != sum(len(var) // 8 for _, _, var in self.entries):
            return None
        out, offset = {}, 0
        for index, _, var in self.entries:
            size = len(var) // 8
            out[index] = var.decode_raw(bytes(data[offset:offset + size]))
            offset += size
        return out


def layout(od, can_id: int, objects: list[tuple[int, int]]) -> PdoLayout:
    return PdoLayout(can_id, tuple((index, sub, variable(od, index, sub)) for index, sub in objects))


def configure(sdo, comm: int, can_id: int, transmission_type: int, pdo: PdoLayout) -> None:
    """Map ``pdo`` into the PDO whose communication record is ``comm`` (0x14xx / 0x18xx) and make it valid.

    Raises EntryRefused for a refused entry (the PDO is left invalid), SdoAbortedError for other refusals.
    """
    mapping = comm + 0x200
    sdo.download(comm, 1, struct.pack("<I", can_id | PDO_INVALID))
    sdo.download(comm, 2, struct.pack("<B", transmission_type))
    sdo.download(mapping, 0, b"\x00")
    for number, (index, subindex, var) in enumerate(pdo.entries, start=1):
        try:
            sdo.download(mapping, number, struct.pack("<I", index << 16 | subindex << 8 | len(var)))
        except SdoAbortedError as e:
            if e.code in REFUSED_ENTRY:
                raise EntryRefused(index, subindex, e.code) from None
            raise
    sdo.download(mapping, 0, struct.pack("<B", len(pdo.entries)))
    sdo.download(comm, 1, struct.pack("<I", can_id))


def disable(sdo, comm: int) -> None:
    """Make a PDO invalid (bit 31 of its COB-ID), keeping its CAN-ID; nothing if the device has no such PDO."""
    try:
        cob = int.from_bytes(sdo.upload(comm, 1)[:4], "little")
        if not cob & PDO_INVALID:
            sdo.download(comm, 1, struct.pack("<I", cob | PDO_INVALID))
    except SdoAbortedError as e:
        if e.code not in (0x06020000, 0x06090011):
            raise
