"""Reading a device's EDS (CiA 306) into a ``canopen`` object dictionary, and asking it what the device has.

The drivers and the simulated devices both read EDS files through
:func:`load_dictionary`: vendor files are not always what ``canopen``'s
parser expects. Known deviations it accepts (each seen in a public vendor or
example file):

- keys of the ``[Comments]`` section written in another case (``line5=``
  for ``Line5=``, CANopenNode's example I/O device): INI keys are
  case-insensitive, ``canopen`` 2.4.1 reads them case-sensitively and
  rejects the file. Only that section is normalised.

Anything else the parser rejects is a :class:`EdsError` naming the file.

:func:`has` and :func:`pdo_mappable` answer from the dictionary; the drive on
the bus may still disagree with its EDS (a file of another firmware), so the
drivers treat an SDO abort "object / sub-index does not exist" on an
optional object as "absent" too.
"""

from __future__ import annotations

import copy
import io
import re
from functools import lru_cache
from pathlib import Path

import canopen
from canopen.objectdictionary import ODArray, ODRecord, ODVariable

_SECTION = re.compile(r"^\s*\[([^\]]+)\]\s*$")
_COMMENT_KEY = re.compile(r"^(\s*)(lines|line(\d+))(\s*=)", re.IGNORECASE)


class EdsError(Exception):
    """An EDS file that cannot be read; the message names the file."""


def _normalise(text: str) -> str:
    out, section = [], ""
    for line in text.splitlines():
        m = _SECTION.match(line)
        if m:
            section = m.group(1).strip().lower()
        elif section == "comments":
            line = _COMMENT_KEY.sub(lambda k: k.group(1) + ("Lines" if k.group(3) is None
                                                             else f"Line{k.group(3)}") + k.group(4), line)
        out.append(line)
    return "\n".join(out) + "\n"


@lru_cache(maxsize=64)
def _parsed(path: str, mtime: float, node_id: int | None) -> canopen.ObjectDictionary:
    try:
        raw = Path(path).read_bytes()
    except OSError as e:
        raise EdsError(f"EDS {path}: cannot be read: {e.strerror or e}") from None
    source = io.StringIO(_normalise(raw.decode("latin-1")))  # EDS files are ASCII; vendor comments may not be
    source.name = path if path.lower().endswith((".eds", ".dcf")) else path + ".eds"
    try:
        return canopen.import_od(source, node_id)
    except Exception as e:  # configparser and canopen raise many kinds for a malformed file
        raise EdsError(f"EDS {path}: not a readable EDS ({type(e).__name__}: {e})") from None


def load_dictionary(path: str | Path, node_id: int | None = None) -> canopen.ObjectDictionary:
    """A fresh object dictionary from the EDS at ``path`` (see the module docstring); EdsError if unreadable.

    Parsed once per file version and node id, then copied: every node gets a dictionary of its own.
    """
    path = str(path)
    try:
        mtime = Path(path).stat().st_mtime
    except OSError as e:
        raise EdsError(f"EDS {path}: cannot be read: {e.strerror or e}") from None
    return copy.deepcopy(_parsed(path, mtime, node_id))


def has(od: canopen.ObjectDictionary, index: int, subindex: int | None = None) -> bool:
    """Does the dictionary declare ``index`` (and ``subindex`` of a record or array)?"""
    if index not in od:
        return False
    if subindex is None:
        return True
    obj = od[index]
    if isinstance(obj, ODVariable):
        return subindex == 0
    return subindex in obj


def variable(od: canopen.ObjectDictionary, index: int, subindex: int = 0) -> ODVariable | None:
    """The ODVariable at ``index:subindex`` (a plain variable for subindex 0), or None."""
    if index not in od:
        return None
    obj = od[index]
    if isinstance(obj, ODVariable):
        return obj if subindex == 0 else None
    if isinstance(obj, (ODRecord, ODArray)) and subindex in obj:
        return obj[subindex]
    return None


def pdo_mappable(od: canopen.ObjectDictionary, index: int, subindex: int = 0) -> bool:
    var = variable(od, index, subindex)
    return bool(var is not None and var.pdo_mappable)


def declared_value(od: canopen.ObjectDictionary, index: int, subindex: int = 0):
    """The EDS's ParameterValue or DefaultValue of an object, or None if it gives neither."""
    var = variable(od, index, subindex)
    if var is None:
        return None
    return var.value if var.value is not None else var.default
