"""An independent walk over an RDI PD0 file's ensembles, to count what a mutation leaves intact.

Per RDI's PD0 format: an ensemble starts with ``0x7F 0x7F``, a u16 byte count
(without the checksum), a spare byte, the number of data types and their u16
offsets; it ends with a u16 checksum, the sum of its bytes modulo 65536.  The
variable leader (ID ``0x0080``) holds the ensemble's real-time clock.  Only
ensembles whose checksum passes are counted; DOLfYN is not used.
"""

import struct
from dataclasses import dataclass

import numpy as np

from fuzzkit.mutate import Mutation

MAGIC = b"\x7f\x7f"
VARIABLE_LEADER = 0x0080


@dataclass(frozen=True)
class Ensemble:
    """One checksum-valid ensemble: byte range ``[start, end)`` and clock time (ns)."""

    start: int
    end: int
    clock_ns: int


def _clock_ns(ensemble: bytes) -> int | None:
    """The variable leader's RTC of one ensemble as ns, or None when it has none readable."""
    try:
        for i in range(ensemble[5]):
            (offset,) = struct.unpack_from("<H", ensemble, 6 + 2 * i)
            if struct.unpack_from("<H", ensemble, offset)[0] == VARIABLE_LEADER:
                yy, mo, dd, hh, mi, ss, hs = ensemble[offset + 4:offset + 11]
                year = 2000 + yy if yy < 80 else 1900 + yy
                stamp = np.datetime64(f"{year:04d}-{mo:02d}-{dd:02d}T{hh:02d}:{mi:02d}:{ss:02d}",
                                      "ns")
                return int(stamp.astype(np.int64)) + hs * 10_000_000
    except (struct.error, ValueError):
        return None
    return None


def ensembles(data: bytes) -> list[Ensemble]:
    """Every ensemble of an intact file whose checksum passes, in file order."""
    out, pos = [], data.find(MAGIC)
    while pos >= 0 and pos + 6 <= len(data):
        (length,) = struct.unpack_from("<H", data, pos + 2)
        end = pos + length + 2
        if length > 6 and end <= len(data):
            (checksum,) = struct.unpack_from("<H", data, pos + length)
            passes = sum(data[pos:pos + length]) & 0xFFFF == checksum
            clock = _clock_ns(data[pos:end]) if passes else None
            if clock is not None:
                out.append(Ensemble(pos, end, clock))
                pos = data.find(MAGIC, end)
                continue
        pos = data.find(MAGIC, pos + 1)
    return out


def kept_clocks(found: list[Ensemble], flow_times_ns: np.ndarray) -> set[int]:
    """Clock times of the ensembles that became flow rows in an ingest of the intact file.

    Flow times are the ensemble clocks plus one constant (the GPS clock
    correction, else 0): the offset is the most common difference.
    """
    clocks = np.array([e.clock_ns for e in found], dtype=np.int64)
    if not len(clocks) or not len(flow_times_ns):
        return set()
    diffs = (flow_times_ns[:, None] - clocks[None, :]).ravel()
    values, counts = np.unique(diffs, return_counts=True)
    offset = values[np.argmax(counts)]
    return set((flow_times_ns - offset).tolist()) & set(clocks.tolist())


def intact_kept(found: list[Ensemble], kept: set[int], mutation: Mutation) -> int:
    """How many ensembles the intact file's ingest kept survive ``mutation`` whole."""
    return sum(1 for e in found if e.clock_ns in kept and mutation.intact(e.start, e.end))
