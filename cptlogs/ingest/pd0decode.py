"""The PD0 reader's own decoding of ensembles recorded in earth coordinates.

A decoding that depends on each ensemble's bytes alone, so that a part of a file
decodes to the rows the whole file gives (``cptlogs watch`` reads a PD0 file being
written from a point on), and 30 times cheaper than DOLfYN on a few ensembles, a
hundred on a whole file.  It gives the values DOLfYN gives (the same scalings, the same float32
storage, the same time arithmetic and the same choice of GPS records: checked on the
real files by ``tests/realfiles/test_pd0_decode.py``) for the files it takes:

- every ensemble holds the same data types, in the same order, all of them among the
  fixed and variable leaders, velocity, correlation, echo intensity, percent good,
  status, bottom track (0x0000, 0x0080, 0x0100 to 0x0500, 0x0600) and VMDAS's navigation
  (0x2000), each block long enough for the fields read;
- every fixed leader gives the same firmware, cell count, cell size, bin-1 distance
  and beam angle, and earth coordinates (no rotation to reproduce);
- an instrument that is neither a BroadBand nor an Ocean Surveyor (their variable
  leaders differ) with firmware below 56, and valid clocks and dates.

:func:`decode` gives None for any other file, which DOLfYN decodes
(:mod:`cptlogs.ingest.pd0`).  Field positions follow RDI's "WorkHorse Commands and
Output Data Format" and "VmDas User's Guide"; byte offsets below count from a block's
two-byte ID.
"""

from dataclasses import dataclass

import numpy as np

from cptlogs.ingest.pd0scan import Pd0Layout, data_type_ids

FIXED, VARIABLE, VELOCITY, PERCENT_GOOD, BOTTOM, VMDAS_NAV = (
    0x0000, 0x0080, 0x0100, 0x0400, 0x0600, 0x2000)
KNOWN_TYPES = frozenset({FIXED, VARIABLE, VELOCITY, 0x0200, 0x0300, PERCENT_GOOD, 0x0500,
                         BOTTOM, VMDAS_NAV})
"""The data types :func:`decode` takes (correlation, echo and status are not read)."""
_MIN_BYTES = {FIXED: 42, VARIABLE: 42, BOTTOM: 70, VMDAS_NAV: 78}
"""The bytes each block must hold for the fields read at the oldest layout (the newer
fields are checked where they are read)."""
_BEAM_ANGLES = (15, 20, 30, 0)
"""The beam angle (degrees) by bits 0-1 of the system configuration's second byte; 0:
25 for an H-ADCP or a Sentinel V, else given in byte 58 (firmware 9.68 on)."""
_ANGLE_25 = frozenset({11, 47, 66})
_COORD_EARTH = 3
_CFAC32 = np.float32(180 / 2**31)
_CFAC16 = np.float32(180 / 2**15)
SENTINEL_MPS = -32.768
"""RDI's bad-velocity value (-32768 mm/s)."""
MIN_PERCENT_GOOD = 50.0
"""A cell is good when at least this percentage of its pings gave a valid velocity."""
_Y2K_FIRMWARE, _RANGE_MSB_FIRMWARE, _LAST_FIRMWARE = 16.05, 5.3, 56
_BROADBAND_OR_SURVEYOR = frozenset({4, 5, 14, 23})
"""Firmware versions (the fixed leader's byte 2) of BroadBand and Ocean Surveyor
instruments, whose variable leaders lay out differently."""


@dataclass(frozen=True)
class Pd0Gps:
    """The GPS records of a PD0 file, one per distinct GPS time, in time order.

    ``time`` the GPS UTC time and ``adcp_time`` the ADCP clock time of the ensemble
    that holds the record (datetime64[ns], DOLfYN's ``time_gps`` and ``hdwtime_gps``);
    ``lat``, ``lon`` degrees; ``fix`` the fix quality (None: the records have none);
    ``speed_over_ground_mps``, ``track_deg`` (true, from VTG) and
    ``speed_made_good_mps``, ``direction_made_good_deg`` (VMDAS's, from its first and
    last fix of the ensemble), each None when the records have none.
    """

    time: np.ndarray
    adcp_time: np.ndarray
    lat: np.ndarray
    lon: np.ndarray
    fix: np.ndarray | None = None
    speed_over_ground_mps: np.ndarray | None = None
    track_deg: np.ndarray | None = None
    speed_made_good_mps: np.ndarray | None = None
    direction_made_good_deg: np.ndarray | None = None


@dataclass(frozen=True)
class Pd0Decoded:
    """The decoded ensembles of a PD0 file, earth coordinates, as the reader uses them.

    ``time`` (ensembles,) datetime64[ns], the ADCP clock; ``range_m`` (cells,) the cell
    centres' distance from the transducer; ``vel`` (4, cells, ensembles) east, north,
    up, error (m/s; NaN for RDI's bad-velocity value); ``good`` (cells, ensembles)
    :func:`good_cells` of the data as recorded (before any rotation); ``vel_bt`` and
    ``dist_bt`` (4, ensembles) bottom-track velocity (m/s, earth; NaN where bad) and
    range per beam (m), or None; ``gps`` or None.
    """

    time: np.ndarray
    range_m: np.ndarray
    vel: np.ndarray
    good: np.ndarray
    vel_bt: np.ndarray | None
    dist_bt: np.ndarray | None
    beam_angle_deg: float
    cell_size_m: float
    gps: Pd0Gps | None


def good_cells(vel: np.ndarray, percent_good: np.ndarray | None, coord_sys: str) -> np.ndarray:
    """Which (cell, ensemble) velocities are valid, from the data as recorded.

    ``vel`` and ``percent_good`` have shape (4, cells, ensembles) in the recorded
    coordinates.  In beam coordinates every beam must be good; otherwise the
    percent-good fields are RDI's transformation statistics and the good share
    is 3-beam plus 4-beam solutions (fields 1 and 4).  ``None``: the file has
    no percent-good data, only sentinels and missing values count.
    """
    finite = np.isfinite(vel[:3]).all(axis=0) & (np.abs(vel[:3] - SENTINEL_MPS) > 1e-4).all(axis=0)
    if percent_good is None:
        return finite
    pg = percent_good.astype(float)
    if coord_sys == "beam":
        enough = (pg >= MIN_PERCENT_GOOD).all(axis=0)
    else:
        enough = pg[0] + pg[3] >= MIN_PERCENT_GOOD
    return finite & enough


def decode(data: np.ndarray, found: Pd0Layout) -> Pd0Decoded | None:
    """The intact ensembles of ``found`` (in the bytes ``data``) decoded, or None when
    the file is not one this module takes (the module's docstring)."""
    taken = _taken(data, found)
    if taken is None:
        return None
    blocks, (firmware, n_cells, cell_size, bin1_m, beam_angle), time = taken
    vel = _cells(data, blocks[VELOCITY], n_cells, "<i2")
    vel = (vel * 0.001).astype(np.float32)
    vel[vel == np.float32(SENTINEL_MPS)] = np.nan
    percent_good = (_cells(data, blocks[PERCENT_GOOD], n_cells, "u1")
                    if PERCENT_GOOD in blocks else None)
    vel_bt, dist_bt = _bottom(data, blocks[BOTTOM], firmware) if BOTTOM in blocks else (
        None, None)
    gps = _vmdas(data, blocks[VMDAS_NAV], time) if VMDAS_NAV in blocks else None
    if VMDAS_NAV in blocks and gps is None:
        return None
    cs = round(np.float32(cell_size), 3)
    return Pd0Decoded(
        time=_datetime64(time), range_m=(bin1_m + np.arange(n_cells) * cs).astype(np.float32),
        vel=vel, good=good_cells(vel, percent_good, "earth"), vel_bt=vel_bt, dist_bt=dist_bt,
        beam_angle_deg=float(beam_angle), cell_size_m=float(cs), gps=gps)


def _taken(data: np.ndarray, found: Pd0Layout
           ) -> tuple[dict[int, np.ndarray], tuple[float, int, float, float, int],
                      np.ndarray] | None:
    """Where each block lies, the fixed leaders' configuration and the ensembles' clock
    (microseconds since the epoch), when every block holds the fields read; else None."""
    if not len(found.ensembles):
        return None
    found_blocks = _blocks(data, found.ensembles)
    if found_blocks is None:
        return None
    blocks, room = found_blocks
    fixed = _fixed(data, blocks[FIXED], room[FIXED])
    if fixed is None:
        return None
    firmware, n_cells = fixed[0], fixed[1]
    time = _clock(data, blocks[VARIABLE], room[VARIABLE], firmware)
    if time is None or any(np.any(room[kind] < 2 + 4 * n_cells * width) for kind, width in
                           ((VELOCITY, 2), (PERCENT_GOOD, 1)) if kind in blocks):
        return None
    if BOTTOM in blocks and firmware >= _RANGE_MSB_FIRMWARE and np.any(room[BOTTOM] < 81):
        return None
    return blocks, fixed, time


def takes_none(data: np.ndarray, found: Pd0Layout) -> bool:
    """Whether no intact ensemble of ``found`` is one :func:`decode` could take alone (its
    fixed leader's coordinates, instrument and firmware, its data types), so that no
    part of the file is decoded here either."""
    if not len(found.ensembles):
        return True
    rows, ids = data_type_ids(data, found)
    known = np.isin(ids, list(KNOWN_TYPES))
    unknown = np.bincount(rows[~known], minlength=len(found.ensembles)) > 0
    at = found.ensembles[:, 0] + _u16(data, found.ensembles[:, 0] + 6)
    at = at[~unknown & (at + 26 <= found.ensembles[:, 1])]
    at = at[_u16(data, at) == FIXED]
    return not _leader_taken(data, at).any()


def _leader_taken(data: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Per fixed leader at ``at``: in earth coordinates, from an instrument that is
    neither a BroadBand nor an Ocean Surveyor, with firmware below 56."""
    version = data[at + 2].astype(np.int64)
    firmware = version + data[at + 3] * 0.01
    return (((data[at + 25] >> 3) & 3 == _COORD_EARTH)
            & ~np.isin(version, list(_BROADBAND_OR_SURVEYOR)) & (firmware < _LAST_FIRMWARE))


def _u16(data: np.ndarray, pos: np.ndarray) -> np.ndarray:
    return data[pos].astype(np.int64) | (data[pos + 1].astype(np.int64) << 8)


def _blocks(data: np.ndarray, spans: np.ndarray
            ) -> tuple[dict[int, np.ndarray], dict[int, np.ndarray]] | None:
    """Per data type, the byte where its block starts in each ensemble and the bytes up
    to the next block (or the checksum); None unless every ensemble holds the same known
    types, in the same order, each block at least as long as its oldest layout."""
    starts, ends = spans[:, 0], spans[:, 1]
    n_types = data[starts + 5]
    if np.any(n_types != n_types[0]):
        return None
    offsets = np.stack([_u16(data, starts + 6 + 2 * i) for i in range(int(n_types[0]))], axis=1)
    positions = starts[:, None] + offsets
    ids = _u16(data, positions)
    if np.any(ids != ids[0]) or len(set(ids[0].tolist())) != len(ids[0]):
        return None
    types = ids[0].tolist()
    if not set(types) <= KNOWN_TYPES or not {FIXED, VARIABLE, VELOCITY} <= set(types):
        return None
    room = np.concatenate([positions[:, 1:], (ends - 2)[:, None]], axis=1) - positions
    for column, kind in enumerate(types):
        if np.any(room[:, column] < _MIN_BYTES.get(kind, 2)):
            return None
    return ({kind: positions[:, column] for column, kind in enumerate(types)},
            {kind: room[:, column] for column, kind in enumerate(types)})


def _fixed(data: np.ndarray, at: np.ndarray, room: np.ndarray
           ) -> tuple[float, int, float, float, int] | None:
    """Firmware, cell count, cell size (m), bin-1 distance (m) and beam angle (degrees),
    the same in every fixed leader and in earth coordinates; None otherwise."""
    fields = np.stack([data[at + 2], data[at + 3], data[at + 5] & 3, data[at + 9],
                       _u16(data, at + 12), _u16(data, at + 32), (data[at + 25] >> 3) & 3],
                      axis=1)
    if np.any(fields != fields[0]) or not _leader_taken(data, at[:1])[0]:
        return None
    version, revision, angle_bits, n_cells, cell_cm, bin1_cm, _ = (int(v) for v in fields[0])
    firmware = float(version + revision * 0.01)
    if n_cells == 0:
        return None
    beam_angle = _BEAM_ANGLES[angle_bits] or (25 if version in _ANGLE_25 else 0)
    if not beam_angle and firmware >= 9.68:
        if np.any(room < 59) or np.any(data[at + 58] != data[at[0] + 58]):
            return None
        beam_angle = int(data[at[0] + 58])
    return (firmware, n_cells, float(cell_cm * 0.01), round(float(bin1_cm * 0.01), 4),
            beam_angle)


def _clock(data: np.ndarray, at: np.ndarray, room: np.ndarray, firmware: float
           ) -> np.ndarray | None:
    """Each ensemble's ADCP clock (int64 microseconds since the epoch); None when one is
    not a valid time.  The Y2K clock (bytes 57-64) from firmware 16.05 on, else the
    two-digit year of bytes 4-10 in the 2000s."""
    if firmware >= _Y2K_FIRMWARE:
        if np.any(room < 65):
            return None
        rtc = np.stack([data[at + 58 + i].astype(np.int64) for i in range(7)])
        rtc[0] += data[at + 57].astype(np.int64) * 100
    else:
        rtc = np.stack([data[at + 4 + i].astype(np.int64) for i in range(7)])
    rtc[0] = np.where(rtc[0] < 100, rtc[0] + 2000, rtc[0])
    return _epoch_us(rtc[0], rtc[1], rtc[2],
                     ((rtc[3] * 60 + rtc[4]) * 60 + rtc[5]) * 1_000_000 + rtc[6] * 10_000,
                     valid=(rtc[3] < 24) & (rtc[4] < 60) & (rtc[5] < 60) & (rtc[6] < 100))


def _epoch_us(year: np.ndarray, month: np.ndarray, day: np.ndarray, of_day_us: np.ndarray,
              valid: np.ndarray) -> np.ndarray | None:
    """Microseconds since the epoch of dates and times of day; None when a date is not
    one (Python's ``datetime`` range, months 1-12, days of the month) or not ``valid``."""
    ok = valid & (year >= 1) & (year <= 9999) & (month >= 1) & (month <= 12) & (day >= 1)
    if not ok.all():
        return None
    months = (year - 1970) * 12 + month - 1
    first = months.astype("datetime64[M]").astype("datetime64[D]")
    following = (months + 1).astype("datetime64[M]").astype("datetime64[D]")
    days = first + (day - 1)
    if np.any(days >= following):
        return None
    return days.astype(np.int64) * 86_400_000_000 + of_day_us


def _datetime64(us: np.ndarray) -> np.ndarray:
    """Microseconds since the epoch as DOLfYN makes its times: float seconds (what
    ``datetime.timestamp`` gives), whole seconds plus the fraction truncated to the ns."""
    seconds = us / 1e6
    whole = seconds.astype(np.int64).astype("datetime64[s]")
    return whole + ((seconds % 1) * 1e9).astype("timedelta64[ns]")


def _cells(data: np.ndarray, at: np.ndarray, n_cells: int, dtype: str) -> np.ndarray:
    """A profile block's values per beam, cell and ensemble: (4, cells, ensembles)."""
    width = np.dtype(dtype).itemsize
    index = at[:, None] + 2 + np.arange(4 * n_cells * width)
    raw = np.ascontiguousarray(data[index]).view(dtype)
    return raw.reshape(len(at), n_cells, 4).transpose(2, 1, 0)


def _bottom(data: np.ndarray, at: np.ndarray, firmware: float) -> tuple[np.ndarray, np.ndarray]:
    """Bottom-track velocity (4, ensembles; m/s, NaN for the bad-velocity value) and range
    per beam (m: bytes 16-23 in cm, from firmware 5.3 on with bytes 77-80 above them)."""
    index = at[:, None] + np.arange(8)
    ranges = np.ascontiguousarray(data[index + 16]).view("<u2").T
    dist = (ranges * 0.01).astype(np.float32)
    if firmware >= _RANGE_MSB_FIRMWARE:
        dist = (dist + data[at[:, None] + 77 + np.arange(4)].T * 655.36).astype(np.float32)
    vel = (np.ascontiguousarray(data[index + 24]).view("<i2").T * 0.001).astype(np.float32)
    vel[np.abs(vel - SENTINEL_MPS) <= 1e-4] = np.nan
    return vel, dist


def _vmdas(data: np.ndarray, at: np.ndarray, adcp_us: np.ndarray) -> Pd0Gps | None:
    """VMDAS's navigation blocks as GPS records: the last fix before each ping (its UTC
    date, bytes 2-5, and time, bytes 22-25 in 0.1 ms, truncated to the millisecond as
    DOLfYN does), its position (bytes 26-33), the VTG speed and track (34-37) and the
    speed and direction made good (40-43); one record per distinct time, in order."""
    date = [data[at + i].astype(np.int64) for i in range(2, 6)]
    ms = (_u32(data, at + 22) * 0.1).astype(np.int64)
    utc_us = _epoch_us(date[2] + date[3] * 256, date[1], date[0], ms * 1000,
                       valid=np.ones(len(at), dtype=bool))
    if utc_us is None:
        return None
    seconds = utc_us / 1e6
    if np.any(np.diff(seconds) < -(23.9 * 3600)):
        return None  # a day skipped: DOLfYN's correction of it is not reproduced
    first = np.unique(seconds, return_index=True)[1]

    def degrees(raw: np.ndarray, scale: np.float32) -> np.ndarray:
        return (raw.astype(np.float32) * scale)[first]

    def speed(pos: np.ndarray) -> np.ndarray:
        return (_u16(data, pos) * 0.001).astype(np.float32)[first]

    def signed32(pos: np.ndarray) -> np.ndarray:
        return _u32(data, pos).astype(np.uint32).view(np.int32)

    return Pd0Gps(
        time=_datetime64(utc_us[first]), adcp_time=_datetime64(adcp_us[first]),
        lat=degrees(signed32(at + 26), _CFAC32), lon=degrees(signed32(at + 30), _CFAC32),
        speed_over_ground_mps=speed(at + 34), track_deg=degrees(_u16(data, at + 36), _CFAC16),
        speed_made_good_mps=speed(at + 40),
        direction_made_good_deg=degrees(_u16(data, at + 42), _CFAC16))


def _u32(data: np.ndarray, pos: np.ndarray) -> np.ndarray:
    return _u16(data, pos) | (_u16(data, pos + 2) << 16)
