"""The record layout of a Nortek AD2CP file: its intact records, its damage and a cut-short end.

An AD2CP record is a header and its data (Nortek "Signature Integrator's
Guide"): sync byte ``0xA5``, header size (10, or 12 with a 4-byte data size),
record ID, family (``0x10``), data size (2 bytes, or 4 in a 12-byte header),
data checksum, header checksum, all little-endian.  A checksum is ``0xB58C``
plus the sum of the bytes' 16-bit little-endian words (an odd last byte counts
as its value times 256) modulo 65536; the header checksum covers the header
before it.  A record is *intact* when both checksums match.  After anything
else the scan resynchronises on the next intact record, so damage costs only
the records it touches.
"""

from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np

from cptlogs.ingest.source import file_bytes

SYNC = 0xA5
FAMILY = 0x10
CHECKSUM_START = 0xB58C
HEADER_SIZES = (10, 12)


@dataclass(frozen=True)
class Ad2cpLayout:
    """Where the intact records and the damaged stretches lie, and where the file is cut.

    ``records`` and ``damaged`` are (rows, 2) int64 arrays of [start, end)
    byte ranges in file order; ``cut_at`` is the byte where a record starts
    whose header is intact but whose data the end of the file cuts short
    (None when the file ends cleanly).
    """

    size: int
    records: np.ndarray
    damaged: np.ndarray
    cut_at: int | None

    @property
    def clean(self) -> bool:
        """Whether every byte belongs to an intact record."""
        return not len(self.damaged) and self.cut_at is None

    def damage_text(self, shown: int = 5) -> str:
        """The first ``shown`` damaged byte ranges as ``"a-b, c-d"`` (ends inclusive)."""
        ranges = [f"{start}-{end - 1}" for start, end in self.damaged[:shown]]
        more = len(self.damaged) - shown
        return ", ".join(ranges) + (f" and {more} more" if more > 0 else "")

    def intact_bytes(self, data: np.ndarray) -> bytes:
        """The intact records of ``data``, in order (what a damaged file should have held)."""
        return b"".join(data[start:end].tobytes() for start, end in self.records)


def header_ok(head: bytes) -> bool:
    """Whether ``head`` starts with an AD2CP record header whose checksum matches."""
    if len(head) < 10 or head[0] != SYNC or head[1] not in HEADER_SIZES or head[3] != FAMILY:
        return False
    size = head[1]
    if len(head) < size:
        return False
    words = np.frombuffer(head[:size - 2], dtype="<u2")
    expected = int.from_bytes(head[size - 2:size], "little")
    return (CHECKSUM_START + int(words.sum())) % 65536 == expected


def read_layout(path: Path) -> tuple[np.ndarray, Ad2cpLayout]:
    """The bytes of ``path`` (uint8 array) and their :class:`Ad2cpLayout`."""
    data = file_bytes(path)
    return data, layout(data)


def layout(data: np.ndarray) -> Ad2cpLayout:
    """The :class:`Ad2cpLayout` of AD2CP bytes (a uint8 array)."""
    spans, kinds = _walk(data)
    records = spans[kinds == _RECORD]
    damaged = spans[kinds == _DAMAGED]
    cut = spans[kinds == _CUT]
    return Ad2cpLayout(size=len(data), records=records, damaged=damaged,
                       cut_at=int(cut[0, 0]) if len(cut) else None)


_RECORD, _DAMAGED, _CUT = 0, 1, 2


@numba.njit(cache=True)
def _u16(data: np.ndarray, at: int | np.integer) -> np.int64:
    return np.int64(data[at]) | (np.int64(data[at + 1]) << 8)


@numba.njit(cache=True)
def _checksum(data: np.ndarray, start: int | np.integer, end: int | np.integer) -> np.int64:
    total = np.int64(CHECKSUM_START)
    i = start
    while i + 1 < end:
        total += _u16(data, i)
        i += 2
    if i < end:
        total += np.int64(data[i]) << 8
    return total % 65536


@numba.njit(cache=True)
def _record_end(data: np.ndarray, pos: int | np.integer) -> int | np.int64:
    """The end of the intact record at ``pos``; -1 if none starts there, -2 if cut short."""
    n = len(data)
    if pos + 10 > n or data[pos] != SYNC or data[pos + 3] != FAMILY:
        return -1
    size = np.int64(data[pos + 1])
    if (size != 10 and size != 12) or pos + size > n:
        return -1
    if _checksum(data, pos, pos + size - 2) != _u16(data, pos + size - 2):
        return -1
    if size == 10:
        length, sum_at = _u16(data, pos + 4), pos + 6
    else:
        length, sum_at = _u16(data, pos + 4) | (_u16(data, pos + 6) << 16), pos + 8
    end = pos + size + length
    if end > n:
        return -2
    if _checksum(data, pos + size, end) != _u16(data, sum_at):
        return -1
    return end


@numba.njit(cache=True)
def _walk(data: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """[start, end) spans and their kinds (record, damaged, cut), in file order."""
    n = len(data)
    spans = np.empty((n // 10 + 2, 2), dtype=np.int64)
    kinds = np.empty(n // 10 + 2, dtype=np.int64)
    count = 0
    pos: int | np.integer = 0
    bad_from: int | np.integer = -1
    while pos < n:
        end = _record_end(data, pos)
        if end == -1:
            if bad_from < 0:
                bad_from = pos
            pos += 1
            continue
        if bad_from >= 0:
            spans[count, 0], spans[count, 1], kinds[count] = bad_from, pos, _DAMAGED
            count += 1
            bad_from = -1
        if end == -2:
            spans[count, 0], spans[count, 1], kinds[count] = pos, n, _CUT
            count += 1
            pos = n
            break
        spans[count, 0], spans[count, 1], kinds[count] = pos, end, _RECORD
        count += 1
        pos = end
    if bad_from >= 0:
        spans[count, 0], spans[count, 1], kinds[count] = bad_from, n, _DAMAGED
        count += 1
    return spans[:count], kinds[:count]
