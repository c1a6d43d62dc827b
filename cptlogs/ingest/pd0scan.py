"""The byte layout of an RDI PD0 file: its intact ensembles, its damage and a cut-short end.

A PD0 ensemble is ``0x7F 0x7F``, a 2-byte little-endian length ``n`` (the bytes
from the first 0x7F up to, not including, the checksum), a spare byte, the number
of data types (one byte, 1-255), their 2-byte offsets (the first one right after
the offset table, each further one past the one before and every one inside the
``n`` bytes), the data, and a 2-byte checksum: the sum of the ``n`` bytes modulo
65536 (RDI "WorkHorse Commands and Output Data Format").  An ensemble is *intact*
when its header is consistent in these terms and its checksum matches, whatever
its data types and however many (WinRiver II ensembles carry one 0x2022 block per
NMEA sentence, 60 and more).  After anything else the scan
resynchronises on the next intact ensemble, so damage costs only the ensembles
it touches.  ``0x7F 0x79`` blocks (written between ensembles by some RDI
software; DOLfYN skips them by their length) are skipped the same way.
"""

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np

from cptlogs.ingest.source import file_bytes

_ENSEMBLE, _OTHER, _DAMAGED, _CUT, _CUT_BLOCK = 0, 1, 2, 3, 4
_NOT_ONE, _RUNS_PAST_END = -1, -2


@dataclass(frozen=True)
class Pd0Layout:
    """Where the intact ensembles, the damaged stretches and a cut-short ensemble lie.

    ``ensembles`` and ``damaged`` are (rows, 2) int64 arrays of [start, end)
    byte ranges, in file order; ``cut_at`` is the byte where an ensemble (or,
    with ``cut_block``, a 0x7F79 block) starts that the end of the file cuts
    short (None when the file ends cleanly).
    """

    size: int
    ensembles: np.ndarray
    damaged: np.ndarray
    other_blocks: int
    cut_at: int | None
    cut_block: bool = False

    @property
    def damaged_ensembles(self) -> int:
        """How many ensembles the damaged stretches held, at the median ensemble length.

        Each stretch counts at least one.  Ensembles of one file have (nearly)
        the same length, so this is exact for damage inside ensembles.
        """
        if not len(self.damaged):
            return 0
        if len(self.ensembles):
            typical = float(np.median(self.ensembles[:, 1] - self.ensembles[:, 0]))
        else:
            typical = float(self.size)
        lengths = self.damaged[:, 1] - self.damaged[:, 0]
        return int(np.maximum(1, np.rint(lengths / typical)).sum())

    def damage_text(self, shown: int = 5) -> str:
        """The first ``shown`` damaged byte ranges as ``"a-b, c-d"`` (ends inclusive)."""
        ranges = [f"{start}-{end - 1}" for start, end in self.damaged[:shown]]
        more = len(self.damaged) - shown
        return ", ".join(ranges) + (f" and {more} more" if more > 0 else "")


def read_layout(path: Path) -> tuple[np.ndarray, Pd0Layout]:
    """The bytes of ``path`` (uint8 array) and their :class:`Pd0Layout`."""
    data = file_bytes(path)
    return data, layout(data)


def layout(data: np.ndarray) -> Pd0Layout:
    """The :class:`Pd0Layout` of PD0 bytes (a uint8 array)."""
    sums = np.zeros(len(data) + 1, dtype=np.uint16)
    np.cumsum(data, dtype=np.uint16, out=sums[1:])  # wraps modulo 65536, as the checksum
    kinds, starts, ends = _walk(data, sums)
    spans = np.stack([starts, ends], axis=1)
    cut = spans[(kinds == _CUT) | (kinds == _CUT_BLOCK)]
    return Pd0Layout(size=len(data), ensembles=spans[kinds == _ENSEMBLE],
                     damaged=spans[kinds == _DAMAGED], other_blocks=int((kinds == _OTHER).sum()),
                     cut_at=int(cut[0, 0]) if len(cut) else None,
                     cut_block=bool((kinds == _CUT_BLOCK).any()))


def lone_data_types(data: np.ndarray, found: Pd0Layout) -> np.ndarray:
    """Per intact ensemble: does it hold a data-type ID that no other ensemble holds?

    A 16-bit sum misses two errors that cancel; when one of them changes an ID,
    that ID is then the only one of its kind in the file (and DOLfYN stops on
    an ID its first ensemble lacks).  A real but rare data type looks the same,
    so this is only a suspicion.  With fewer than 3 ensembles nothing is judged.
    """
    lone = np.zeros(len(found.ensembles), dtype=bool)
    if len(lone) < 3:
        return lone
    rows, ids = data_type_ids(data, found)
    held = np.unique(np.stack([ids, rows], axis=1), axis=0)  # each ID once per ensemble
    values, counts = np.unique(held[:, 0], return_counts=True)
    lone[held[np.isin(held[:, 0], values[counts == 1]), 1]] = True
    return lone


def data_type_ids(data: np.ndarray, found: Pd0Layout) -> tuple[np.ndarray, np.ndarray]:
    """The data-type IDs of the intact ensembles: (ensemble row, ID) int64 arrays, each
    ensemble's in the order of its offset table."""
    return _data_type_ids(data, found.ensembles[:, 0])


def dropping(found: Pd0Layout, drop: np.ndarray) -> Pd0Layout:
    """``found`` with the intact ensembles where ``drop`` is true counted as damaged."""
    damaged = np.concatenate([found.damaged, found.ensembles[drop]])
    return dataclasses.replace(found, ensembles=found.ensembles[~drop],
                               damaged=damaged[np.argsort(damaged[:, 0], kind="stable")])


def cell_counts(data: np.ndarray, found: Pd0Layout) -> np.ndarray:
    """Per intact ensemble, the cell count of its fixed leader (its first data type,
    ID 0x0000: byte 9), or -1 when its first data type is not a fixed leader."""
    return _cell_counts(data, found.ensembles)


def intact_bytes(data: np.ndarray, found: Pd0Layout) -> bytes:
    """The intact ensembles of ``data`` back to back, nothing else."""
    return b"".join(data[start:end].tobytes() for start, end in found.ensembles)


@numba.njit(cache=True)
def _data_type_ids(data, starts):
    """The data-type IDs of the (intact) ensembles at ``starts``: (row, ID) int64 arrays."""
    total = 0
    for pos in starts:
        total += data[pos + 5]
    rows = np.empty(total, dtype=np.int64)
    ids = np.empty(total, dtype=np.int64)
    k = 0
    for row in range(len(starts)):
        pos = starts[row]
        for i in range(data[pos + 5]):
            rows[k], ids[k] = row, _u16(data, pos + _u16(data, pos + 6 + 2 * i))
            k += 1
    return rows, ids


@numba.njit(cache=True)
def _cell_counts(data, spans):
    counts = np.full(len(spans), -1, dtype=np.int64)
    for row in range(len(spans)):
        start, end = spans[row, 0], spans[row, 1]
        leader = start + _u16(data, start + 6)
        if leader + 10 <= end and _u16(data, leader) == 0:
            counts[row] = data[leader + 9]
    return counts


@numba.njit(cache=True)
def _u16(data, pos):
    return np.int64(data[pos]) | (np.int64(data[pos + 1]) << 8)


@numba.njit(cache=True)
def _ensemble_end(data, sums, pos):
    """End of the intact ensemble at ``pos``; -1: none starts there, -2: it runs past the end."""
    n = len(data)
    if pos + 2 > n or data[pos] != 0x7F or data[pos + 1] != 0x7F:
        return _NOT_ONE
    if pos + 6 > n:
        return _RUNS_PAST_END
    length = _u16(data, pos + 2)
    n_types = np.int64(data[pos + 5])
    header = 6 + 2 * n_types
    if n_types < 1 or length < header + 2:
        return _NOT_ONE
    if pos + header > n:
        return _RUNS_PAST_END
    previous = 0
    for i in range(n_types):
        offset = _u16(data, pos + 6 + 2 * i)
        if (i == 0 and offset != header) or offset <= previous or offset + 2 > length:
            return _NOT_ONE
        previous = offset
    if pos + length + 2 > n:
        return _RUNS_PAST_END
    total = (np.int64(sums[pos + length]) - np.int64(sums[pos])) & 0xFFFF
    return pos + length + 2 if total == _u16(data, pos + length) else _NOT_ONE


@numba.njit(cache=True)
def _other_end(data, pos):
    """End of a 0x7F79 block at ``pos`` that is followed by a header or the end; else -1,
    or -2 when its length runs past the end."""
    n = len(data)
    if pos + 2 > n or data[pos] != 0x7F or data[pos + 1] != 0x79:
        return _NOT_ONE
    if pos + 4 > n:
        return _RUNS_PAST_END
    end = pos + _u16(data, pos + 2) + 2
    if end < pos + 4:
        return _NOT_ONE
    if end > n:
        return _RUNS_PAST_END
    if end == n:
        return end
    follows = end + 2 <= n and data[end] == 0x7F
    return end if follows and (data[end + 1] == 0x7F or data[end + 1] == 0x79) else _NOT_ONE


@numba.njit(cache=True)
def _next_start(data, sums, pos):
    """The first byte after ``pos`` where an intact ensemble or a 0x7F79 block starts; or -1."""
    for q in range(pos + 1, len(data) - 1):
        if data[q] == 0x7F and (_ensemble_end(data, sums, q) > 0 or _other_end(data, q) > 0):
            return q
    return -1


@numba.njit(cache=True)
def _walk(data, sums):
    """Segments of the file in order: (kind, start, end) arrays; kinds as the module constants."""
    n = len(data)
    kinds = np.empty(n // 4 + 4, dtype=np.int64)
    starts = np.empty_like(kinds)
    ends = np.empty_like(kinds)
    count = 0
    pos = 0
    while pos < n:
        end = _ensemble_end(data, sums, pos)
        kind = _ENSEMBLE
        if end < 0:
            other = _other_end(data, pos)
            if other > 0:
                end, kind = other, _OTHER
        if end < 0:
            following = _next_start(data, sums, pos)
            if following > 0:
                end, kind = following, _DAMAGED
            else:
                kind = _DAMAGED
                if _ensemble_end(data, sums, pos) == _RUNS_PAST_END:
                    kind = _CUT
                elif _other_end(data, pos) == _RUNS_PAST_END:
                    kind = _CUT_BLOCK
                end = n
        kinds[count], starts[count], ends[count] = kind, pos, end
        count += 1
        pos = end
    return kinds[:count], starts[:count], ends[:count]
