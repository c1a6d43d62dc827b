"""An independent walk over a Nortek AD2CP file's records, and a writer of records.

Per Nortek's Signature Integrator's Guide: a record header is sync ``0xA5``,
header size (10, or 12 with a u32 data size), ID, family ``0x10``, data size,
data checksum, header checksum; a checksum is ``0xB58C`` plus the u16 words
(an odd last byte times 256) modulo 65536.  Burst (``0x15``) and average
(``0x16``) data records hold their time at data offset 8: year - 1900, month
from 0, day, hour, minute, second (bytes), hundreds of microseconds (u16).
Only records whose checksums pass are counted; neither DOLfYN nor cptlogs' own
scan is used.  :func:`dual_profile` splices two real files into a dual-profile
file with velocities in both plans (no real file here has that).
"""

import struct
from collections.abc import Iterator
from datetime import UTC, datetime
from pathlib import Path

PROFILE_IDS = (0x15, 0x16)
BURST, AVERAGE, STRING = 0x15, 0x16, 0xA0


def checksum(data: bytes) -> int:
    """0xB58C plus the 16-bit little-endian words (an odd last byte as its value x 256)."""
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


def records(raw: bytes) -> Iterator[tuple[int, int, bytes]]:
    """(offset, ID, data) of each checksum-valid record of ``raw``, resyncing byte by byte."""
    pos = 0
    while pos + 10 <= len(raw):
        sync, size, rid, family = raw[pos:pos + 4]
        if sync != 0xA5 or size not in (10, 12) or family != 0x10 or pos + size > len(raw):
            pos += 1
            continue
        length = struct.unpack_from("<H" if size == 10 else "<I", raw, pos + 4)[0]
        data_sum_at = pos + 6 if size == 10 else pos + 8
        end = pos + size + length
        header_ok = checksum(raw[pos:pos + size - 2]) == struct.unpack_from(
            "<H", raw, pos + size - 2)[0]
        if not header_ok or end > len(raw):
            pos += 1
            continue
        data = raw[pos + size:end]
        if checksum(data) != struct.unpack_from("<H", raw, data_sum_at)[0]:
            pos += 1
            continue
        yield pos, rid, data
        pos = end


def profile_times(raw: bytes) -> set[int]:
    """Times of the checksum-valid burst and average records of ``raw``."""
    return {t for _, rid, data in records(raw)
            if rid in PROFILE_IDS and len(data) >= 16 and (t := _time_ns(data)) is not None}


def record(rid: int, data: bytes) -> bytes:
    """An AD2CP record with a 10-byte header and both checksums (data under 64 kB)."""
    head = struct.pack("<BBBBHH", 0xA5, 10, rid, 0x10, len(data), checksum(data))
    return head + struct.pack("<H", checksum(head)) + data


def dual_profile(dual_echo: Path, online: Path, out: Path, correlated_average: bool,
                 xf_burst: bytes | None = None) -> Path:
    """A dual-profile Signature 1000 file with velocities in both plans, written to ``out``.

    The configuration and the 3 averaged records (ENU, 29 cells, 1 Hz, in air)
    of ``dual_echo`` (Sig1000_dp_echo, whose burst plan is echo-sounder only),
    with the 59 burst records (beam, 21 cells, 16 Hz, correlated) of
    ``online`` (Sig1000_online) and that instrument's beam-to-XYZ matrix
    (``GETXFBURST``); an averaged record after the 10th, 30th and 50th burst
    one.  With ``correlated_average`` every correlation byte of the averaged
    records (their last 4 beams x 29 cells) is 90 %.  ``xf_burst`` replaces
    that ``GETXFBURST`` line (DOLfYN rotates with ``GETXFAVG``, which here is
    the same matrix).
    """
    dual, burst = list(records(dual_echo.read_bytes())), list(records(online.read_bytes()))
    config = dual[0][2]
    xf = [next(x for x in text.split(b"\r\n") if x.startswith(b"GETXFBURST"))
          for text in (config, burst[0][2])]
    averages = [d for _, rid, d in dual if rid == AVERAGE]
    if correlated_average:
        averages = [d[:-4 * 29] + bytes([90]) * (4 * 29) for d in averages]
    raw = record(STRING, config.replace(xf[0], xf_burst or xf[1]))
    for i, data in enumerate(d for _, rid, d in burst if rid == BURST):
        raw += record(BURST, data) + (record(AVERAGE, averages[i // 20]) if i % 20 == 9 else b"")
    out.write_bytes(raw)
    return out
