"""An independent walk over a Nortek AD2CP file's records, to see what a mutation leaves intact.

Per Nortek's Signature Integrator's Guide: a record header is sync ``0xA5``,
header size (10, or 12 with a u32 data size), ID, family ``0x10``, data size,
data checksum, header checksum; a checksum is ``0xB58C`` plus the u16 words
(an odd last byte times 256) modulo 65536.  Burst (``0x15``) and average
(``0x16``) data records hold their time at data offset 8: year - 1900, month
from 0, day, hour, minute, second (bytes), hundreds of microseconds (u16).
Only records whose checksums pass are counted; neither DOLfYN nor cptlogs' own
scan is used.
"""

import struct
from datetime import UTC, datetime

PROFILE_IDS = (0x15, 0x16)


def _checksum(data: bytes) -> int:
    words = sum(struct.unpack_from(f"<{len(data) // 2}H", data))
    return (0xB58C + words + (data[-1] << 8 if len(data) % 2 else 0)) % 65536


def _time_ns(data: bytes) -> int | None:
    """The record's time (ns, rounded to the millisecond as cptlogs stores it)."""
    year, month, day, hour, minute, second, hus = struct.unpack_from("<6BH", data, 8)
    try:
        t = datetime(1900 + year, month + 1, day, hour, minute, second, tzinfo=UTC)
    except ValueError:
        return None
    t_ns = int(t.timestamp()) * 10**9 + hus * 100_000
    return (t_ns + 500_000) // 10**6 * 10**6


def profile_times(raw: bytes) -> set[int]:
    """Times of the checksum-valid burst and average records of ``raw``."""
    times, pos = set(), 0
    while pos + 10 <= len(raw):
        sync, size, rid, family = raw[pos:pos + 4]
        if sync != 0xA5 or size not in (10, 12) or family != 0x10 or pos + size > len(raw):
            pos += 1
            continue
        length = struct.unpack_from("<H" if size == 10 else "<I", raw, pos + 4)[0]
        data_sum_at = pos + 6 if size == 10 else pos + 8
        end = pos + size + length
        header_ok = _checksum(raw[pos:pos + size - 2]) == struct.unpack_from(
            "<H", raw, pos + size - 2)[0]
        if not header_ok or end > len(raw) or length < 16:
            pos += 1
            continue
        data = raw[pos + size:end]
        if _checksum(data) != struct.unpack_from("<H", raw, data_sum_at)[0]:
            pos += 1
            continue
        if rid in PROFILE_IDS and (t := _time_ns(data)) is not None:
            times.add(t)
        pos = end
    return times
