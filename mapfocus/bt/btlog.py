"""Groot2 ``.btlog`` files (BT.CPP 4's ``FileLogger2``), written and read.

A ``.btlog`` is what Groot2 replays. Its layout, as BT.CPP 4.8's
``bt_file_logger_v2.cpp`` writes it (all integers little-endian):

==============  =====================================================================
bytes           what
==============  =====================================================================
18              ``BTCPP4-FileLogger2``
1               the format's protocol, 1
4               N, the length of the XML (int32)
N               the tree as BT.CPP XML, a ``_uid`` on every node
8               the start time, microseconds since the epoch (int64)
9 each          transitions: microseconds since the start (the low 6 bytes of a
                uint64), the node's uid (uint16), its new status (uint8: IDLE 0,
                RUNNING 1, SUCCESS 2, FAILURE 3, SKIPPED 4)
==============  =====================================================================

mapfocus writes simulated time: the start time is the simulated start
(``start_us``, 0 by default, so a run writes the same bytes every time) and
each transition the simulated time of the tick that made it. Transitions
are what changed between two ticks (:class:`~mapfocus.bt.groot2.StatusTracker`):
a node that went RUNNING, SUCCESS and IDLE within one tick in BT.CPP is one
change in py_trees, whose statuses are only seen between ticks.

>>> import os, tempfile
>>> with tempfile.TemporaryDirectory() as tmp:
...     path = os.path.join(tmp, "r0.btlog")
...     with BtlogWriter(path, "<root/>") as log:
...         log.record(0.05, [(1, 1), (2, 2)])
...     read_btlog(path)
Btlog(xml='<root/>', start_us=0, transitions=[(50000, 1, 1), (50000, 2, 2)])
"""

from __future__ import annotations

import dataclasses
import os
import struct
from collections.abc import Sequence
from pathlib import Path
from typing import IO

from mapfocus.errors import MapFocusError

__all__ = ["MAGIC", "PROTOCOL", "Btlog", "BtlogError", "BtlogWriter", "read_btlog"]

MAGIC = b"BTCPP4-FileLogger2"
PROTOCOL = 1
_RECORD = 9


class BtlogError(MapFocusError):
    """A file that is not a readable ``.btlog``; the message says where it breaks."""


@dataclasses.dataclass
class Btlog:
    """A ``.btlog`` read back: the tree's XML, the start time and the
    transitions as (microseconds since the start, uid, status)."""

    xml: str
    start_us: int
    transitions: list[tuple[int, int, int]]


class BtlogWriter:
    """Writes one tree's ``.btlog``: the header at once, transitions as they come.

    ``path`` must end in ``.btlog`` (as BT.CPP requires: Groot2 opens only
    those). Times given to :meth:`record` are seconds since the start.
    """

    def __init__(self, path: str | os.PathLike[str], xml: str, *, start_us: int = 0) -> None:
        self.path = Path(path)
        if self.path.suffix != ".btlog":
            raise BtlogError(f"{self.path}: a Groot2 log's name must end in .btlog")
        self._file: IO[bytes] | None = open(self.path, "wb")  # noqa: SIM115 (closed by close())
        data = xml.encode()
        self._file.write(MAGIC + bytes([PROTOCOL]) + struct.pack("<i", len(data)) + data
                         + struct.pack("<q", start_us))
        self.count = 0

    def record(self, t: float, transitions: Sequence[tuple[int, int]]) -> None:
        """Append ``transitions`` ((uid, status) pairs) made at ``t`` seconds."""
        if not transitions or self._file is None:
            return
        head = (round(t * 1e6) & 0xFFFFFFFFFFFF).to_bytes(6, "little")
        self._file.write(b"".join(head + struct.pack("<HB", uid, st) for uid, st in transitions))
        self.count += len(transitions)

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None

    def __enter__(self) -> BtlogWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def read_btlog(path: str | os.PathLike[str]) -> Btlog:
    """Read a ``.btlog`` (mapfocus's or BT.CPP's); :class:`BtlogError` if it is not one."""
    data = Path(path).read_bytes()
    head = len(MAGIC) + 1
    if data[:len(MAGIC)] != MAGIC:
        raise BtlogError(f"{path}: not a Groot2 .btlog (it does not start with "
                         f"{MAGIC.decode()})")
    if len(data) < head + 4 or data[len(MAGIC)] != PROTOCOL:
        raise BtlogError(f"{path}: unknown .btlog protocol (expected {PROTOCOL})")
    (n,) = struct.unpack_from("<i", data, head)
    body = head + 4 + n
    if n < 0 or len(data) < body + 8:
        raise BtlogError(f"{path}: truncated: the XML and start time need {body + 8} bytes, "
                         f"the file has {len(data)}")
    (start,) = struct.unpack_from("<q", data, body)
    rest = data[body + 8:]
    if len(rest) % _RECORD:
        raise BtlogError(f"{path}: truncated: {len(rest)} bytes of transitions is not a "
                         f"whole number of {_RECORD}-byte records")
    transitions = [_record(rest, i) for i in range(0, len(rest), _RECORD)]
    try:
        xml = data[head + 4:body].decode()
    except UnicodeDecodeError as exc:
        raise BtlogError(f"{path}: the tree's XML is not UTF-8 ({exc.reason})") from None
    return Btlog(xml, start, transitions)


def _record(data: bytes, at: int) -> tuple[int, int, int]:
    """The (microseconds, uid, status) record at offset ``at``."""
    uid, status = struct.unpack_from("<HB", data, at + 6)
    return int.from_bytes(data[at:at + 6], "little"), uid, status
