"""Teledyne RDI PD0 ADCP files: earth-frame water velocity, and GPS nav when the file has it.

Files recorded in earth coordinates with the common data types are decoded by
:mod:`cptlogs.ingest.pd0decode`, any other by MHKiT's DOLfYN (extra ``cptlogs[adcp]``)
and rotated to earth coordinates with the instrument's own heading, pitch and roll.  Per
ensemble, the chosen depth cells (``[flow] bins``) that pass the quality screen
are averaged, and the platform's motion is removed with the reference
``[flow] reference`` chooses (bottom track, GPS from VTG or GGA, or none).
:func:`read_ensembles` gives every stage (earth velocities before the
reference, the kept ensembles, the drops by reason); the reader is built on it.
Conventions, the ``bins`` syntax and what was found on real files:
``docs/ingest.md``.
"""

import contextlib
import dataclasses
import logging
import struct
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from cptlogs.angles import rotate_clockwise
from cptlogs.errors import IngestError
from cptlogs.ingest.adcp import (
    AdcpFlow,
    EarthProfile,
    EnsembleDrops,
    dolfyn,
    dolfyn_read,
    parse_bins,
    quiet,
    round_ms,
    times_ns,
    water_flow,
)
from cptlogs.ingest.pd0decode import (
    SENTINEL_MPS,
    Pd0Decoded,
    Pd0Gps,
    decode,
    good_cells,
    takes_none,
)
from cptlogs.ingest.pd0scan import (
    Pd0Layout,
    cell_counts,
    dropping,
    intact_bytes,
    lone_data_types,
    read_layout,
)
from cptlogs.ingest.profile import FlowSpec, Profile
from cptlogs.ingest.source import InputData, Progress, RecordOrder, file_provenance

log = logging.getLogger(__name__)

MAGIC = b"\x7f\x7f"
END_BLOCK = b"\x7f\x79\x02\x00"
"""An empty 0x7F79 block: ends the intact copy of a damaged file (see ``_intact_copy``)."""
GPS_GAP_S = 30.0
"""GGA fixes further apart than this (s) are not differenced into a velocity."""
LEAD_FIXES = 3
"""The GPS fixes a part of the file needs before a row to give it the whole file's: a
velocity from GGA positions takes the fix before, and DOLfYN's choice of an ensemble's
GPS record the record before (one more for safety)."""
WGS84_A_M, WGS84_E2 = 6378137.0, 6.69437999014e-3
"""The WGS84 ellipsoid (semi-major axis, first eccentricity squared): the local metres
between two nearby GPS fixes."""

class Pd0Reader:
    """The RDI PD0 reader (``format = "pd0"``)."""

    name = "pd0"
    description = "Teledyne RDI PD0 ADCP file: earth-frame flow (+ GPS nav), needs cptlogs[adcp]"
    suffixes = (".000", ".pd0", ".adc")

    def sniff(self, path: Path, head: bytes) -> bool:
        """PD0 content: 0x7F 0x7F, then a header whose first offset follows its offset table."""
        if not head.startswith(MAGIC):
            return False
        if len(head) < 8:
            return path.suffix.lower() in self.suffixes
        n_types = head[5]
        first_offset = struct.unpack_from("<H", head, 6)[0]
        return n_types >= 1 and first_offset == 6 + 2 * n_types

    def read(self, path: Path, profile: Profile, progress: Progress | None) -> InputData:
        found = read_ensembles(path, profile.flow)
        streams = {"flow": found.flow.flow}
        if found.nav is not None:
            streams["nav"] = found.nav
        if progress is not None:
            progress(path.stat().st_size)
        complete = found.layout.cut_at is None and not len(found.layout.damaged)
        return InputData(
            provenance=[file_provenance(path, self.name, complete, len(found.profile.time_ns))],
            streams=streams,
            notes=[f"{path}: {note}" for note in found.notes],
            fallback=frozenset({"nav"}),
            flow_profile=found.flow.profile,
            order=found.order,
        )


@dataclass(frozen=True)
class Pd0Ensembles:
    """Every stage of one PD0 file's ensembles, as :func:`read_ensembles` gives them.

    ``profile`` holds the decoded ensembles: their UTC times (after the GPS
    clock correction) and earth velocities per cell, before any reference is
    subtracted (``profile.vel``, (3, cells, ensembles) east, north, up m/s:
    DOLfYN's ``rotate2(ds, "earth")``), with the bottom-track and GPS
    velocities; ``flow`` what :func:`~cptlogs.ingest.adcp.water_flow` made of
    them (``flow.kept``, ``flow.reference`` per ensemble); ``drops`` every
    ensemble of the file that gave no ``flow`` row, by reason (``drops.total``
    plus the kept ones is the number of ensembles in the file); ``nav`` the
    GPS fixes (or None); ``notes`` what the reader noted; ``order`` how the
    ensembles lie in the file (:func:`_order`).
    """

    layout: Pd0Layout
    profile: EarthProfile
    flow: AdcpFlow
    drops: EnsembleDrops
    nav: pd.DataFrame | None
    notes: tuple[str, ...]
    order: RecordOrder


def read_ensembles(path: Path, spec: FlowSpec | None = None) -> Pd0Ensembles:
    """Scan, decode and rotate the PD0 file ``path``, then screen, reference and average it.

    ``spec`` (default: the default ``[flow]``) gives the bins, the reference and
    the declination.  IngestError for a file with no usable ensemble.
    """
    spec = spec or FlowSpec()
    selection = parse_bins(spec.bins)
    data, found = read_layout(path)
    if not len(found.ensembles):
        raise IngestError(f"{path}: not a readable RDI PD0 file: no ensemble with a "
                          "consistent header and a matching checksum")
    decoded = decode(data, found)
    own = decoded is not None
    if decoded is None:
        if len(found.ensembles) < 2:
            raise IngestError(f"{path}: only 1 intact PD0 ensemble in the file; DOLfYN "
                              "decodes files of two or more")
        ds, found = _decode(path, data, found)
        decoded = _from_dolfyn(_earth(ds, path))
    notes = _layout_notes(found)
    fixes = clock_fixes(decoded.gps)
    offset_ns = _clock_offset(fixes, spec.gps_clock_offset_s, notes)
    prof, differenced = _profile(decoded, offset_ns, spec.declination_deg, notes)
    nav = _nav(decoded.gps, offset_ns, notes) if decoded.gps is not None else None
    flow = water_flow(prof, path, spec, selection, notes)
    n_read = len(prof.time_ns)
    if n_read < len(found.ensembles):
        notes.append(f"DOLfYN decoded {n_read} of the {len(found.ensembles)} intact "
                     "ensembles in the file")
    drops = dataclasses.replace(
        flow.drops, damaged=found.damaged_ensembles, not_decoded=len(found.ensembles) - n_read,
        cut_short=int(found.cut_at is not None and not found.cut_block))
    notes.append(drops.text(int(flow.kept.sum())))
    order = _order(data, found, prof.time_ns, nav, differenced, fixes, own)
    return Pd0Ensembles(found, prof, flow, drops, nav, tuple(notes), order)


def _order(data: np.ndarray, found: Pd0Layout, time_ns: np.ndarray, nav: pd.DataFrame | None,
           differenced: bool, fixes: np.ndarray | None, own: bool) -> RecordOrder:
    """How the ensembles lie in the file, for a watch reading it from a point on.

    Local when nothing is damaged or skipped, every intact ensemble was decoded, every
    fixed leader has the same cell count (DOLfYN reads a file with the last ensemble's
    configuration and sizes the cells by the ensembles it reads:
    docs/notes/2026-12-25-pd0-decoding-locality.md) and a part of the file is decoded
    as the whole was (both by :mod:`~cptlogs.ingest.pd0decode`, or no ensemble one it
    takes, so both by DOLfYN).  A row's velocity from GGA
    positions takes the fix before it (the reach: the longest span of
    ``LEAD_FIXES`` intervals between fixes, so that any stretch longer than it holds
    ``LEAD_FIXES`` fixes, and a part of the file holding them before a row gives it
    the whole file's) and the fix after it (``final_ns``: the last fix's,
    until the ensembles are more than twice ``GPS_GAP_S`` past it, when no fix to come
    is differenced with it).
    """
    times = (nav["time_ns"].to_numpy() if nav is not None else np.empty(0, dtype=np.int64))
    counts = cell_counts(data, found)
    local = (not len(found.damaged) and not found.other_blocks and len(time_ns) == len(counts)
             and counts[0] >= 0 and bool(np.all(counts == counts[0]))
             and (own or takes_none(data, found)))
    return RecordOrder(
        first_ns=int(time_ns[0]), last_ns=int(time_ns.max()),
        ordered=bool(np.all(np.diff(time_ns) >= 0) and np.all(np.diff(times) >= 0)),
        reach_ns=int(np.max(times[LEAD_FIXES:] - times[:-LEAD_FIXES]))
        if len(times) > LEAD_FIXES else 0,
        local=local, final_ns=int(times[-1]) if differenced and len(times) and (
            time_ns.max() - times[-1] <= 2 * GPS_GAP_S * 1e9) else None,
        clock=() if fixes is None else tuple(map(tuple, fixes.tolist())))


def _layout_notes(found: Pd0Layout) -> list[str]:
    """What the scan of the ensembles found: damage, skipped blocks, a cut-short end."""
    notes = []
    if len(found.damaged):
        lost = found.damaged_ensembles
        notes.append(f"{lost} of {lost + len(found.ensembles)} ensembles damaged (checksum or "
                     f"header) and dropped, bytes {found.damage_text()}")
    if found.other_blocks:
        notes.append(f"{found.other_blocks} 0x7F79 blocks between ensembles skipped")
    if found.cut_at is not None and found.cut_block:
        notes.append(f"file ends inside a 0x7F79 block at byte {found.cut_at} (no ensemble "
                     "in it)")
    elif found.cut_at is not None:
        notes.append(f"file ends inside an ensemble at byte {found.cut_at}; the partial "
                     "ensemble is ignored")
    return notes


def _decode(path: Path, data: np.ndarray, found: Pd0Layout) -> tuple[Any, Pd0Layout]:
    """DOLfYN's dataset of the intact ensembles, and the layout it was decoded from.

    When DOLfYN fails on a file that is only cut short, it decodes a copy of the
    intact ensembles instead (it can trip over the cut tail).  When it fails on
    that, a second try leaves out the ensembles that hold a data type no other
    ensemble holds (errors that cancel in the checksum); they then count as damaged.
    """
    try:
        return _decode_intact(path, data, found), found
    except IngestError:
        if not len(found.damaged):
            with contextlib.suppress(IngestError):
                return _decode_intact(path, data, found, copy=True), found
        suspect = lone_data_types(data, found)
        if not suspect.any():
            raise
    found = dropping(found, suspect)
    return _decode_intact(path, data, found), found


def _decode_intact(path: Path, data: np.ndarray, found: Pd0Layout, copy: bool = False) -> Any:
    with _intact_copy(path, data, found, copy) as source:
        return _load(source, path)


@contextlib.contextmanager
def _intact_copy(path: Path, data: np.ndarray, found: Pd0Layout, copy: bool = False
                 ) -> Iterator[Path]:
    """``path`` itself when nothing is damaged and bytes follow its last ensemble (unless
    ``copy``), else a temporary file of its intact ensembles and a 4-byte 0x7F79 block.

    DOLfYN decodes an ensemble only when another header (or the cut-short
    ensemble of the original) follows it: on a file that ends with its last
    ensemble it leaves that one out, the block after it in the copy keeps it.
    """
    ends_on_last = found.ensembles[-1, 1] == found.size
    if not len(found.damaged) and not copy and not ends_on_last:
        yield path
        return
    with tempfile.TemporaryDirectory(prefix="cptlogs-pd0-") as tmp:
        copied = Path(tmp) / path.name
        copied.write_bytes(intact_bytes(data, found) + END_BLOCK)
        yield copied


def _load(source: Path, path: Path) -> Any:
    """The DOLfYN dataset of ``source`` (``path`` or its intact copy); its output logged."""
    return dolfyn_read(source, path, "RDI PD0", log)


def _from_dolfyn(ds: Any) -> Pd0Decoded:
    """The arrays the reader uses of DOLfYN's dataset ``ds`` (after :func:`_earth`)."""
    has_bt = "vel_bt" in ds
    return Pd0Decoded(
        time=ds["time"].values, range_m=ds["range"].values, vel=ds["vel"].values,
        good=ds["cpt_good"].values, vel_bt=ds["vel_bt"].values if has_bt else None,
        dist_bt=ds["dist_bt"].values if has_bt and "dist_bt" in ds else None,
        beam_angle_deg=float(ds.attrs.get("beam_angle", 0.0)),
        cell_size_m=float(ds.attrs.get("cell_size", 0.0)), gps=_dolfyn_gps(ds))


def _dolfyn_gps(ds: Any) -> Pd0Gps | None:
    """The GPS records of DOLfYN's dataset ``ds``; None without times and positions."""
    if not {"time_gps", "hdwtime_gps", "latitude_gps", "longitude_gps"} <= set(ds.variables):
        return None

    def optional(name: str) -> np.ndarray | None:
        return ds[name].values if name in ds else None

    return Pd0Gps(
        time=ds["time_gps"].values, adcp_time=ds["hdwtime_gps"].values,
        lat=ds["latitude_gps"].values, lon=ds["longitude_gps"].values,
        fix=optional("fix_gps"), speed_over_ground_mps=optional("speed_over_grnd_gps"),
        track_deg=optional("dir_over_grnd_gps"),
        speed_made_good_mps=optional("speed_made_good_gps"),
        direction_made_good_deg=optional("dir_made_good_gps"))


def _earth(ds: Any, path: Path) -> Any:
    """``ds`` with ``vel`` (and ``vel_bt``) in earth coordinates; IngestError without a heading.

    The quality mask needs the recorded coordinates, so it is stored first as
    ``cpt_good``; bottom-track sentinels become NaN before the rotation mixes them.
    """
    coord_sys = ds.attrs.get("coord_sys")
    if "vel" not in ds:
        raise IngestError(f"{path}: the file has no water-profile velocities (no 0x0100 data)")
    percent_good = ds["prcnt_gd"].values if "prcnt_gd" in ds else None
    ds["cpt_good"] = (("range", "time"), good_cells(ds["vel"].values, percent_good, coord_sys))
    if "vel_bt" in ds:
        ds["vel_bt"] = ds["vel_bt"].where(np.abs(ds["vel_bt"] - SENTINEL_MPS) > 1e-4)
    if coord_sys == "earth":
        return ds
    if not _has_heading(ds):
        raise IngestError(
            f"{path}: velocities are in {coord_sys} coordinates and the file has no heading "
            "(no compass data), so they cannot be rotated to east/north; "
            "record in earth coordinates or with the heading sensor on"
        )
    try:
        with quiet(log):
            return dolfyn("rotating ADCP velocities").rotate2(ds, "earth", inplace=False)
    except Exception as err:  # the rotation's failure on this file's attitude data
        raise IngestError(f"{path}: cannot rotate {coord_sys} velocities to earth "
                          f"({type(err).__name__}: {err})") from err


def _has_heading(ds: Any) -> bool:
    """Whether the file holds a usable heading: finite, and from a sensor or not all zero."""
    if "heading" not in ds or "orientmat" not in ds:
        return False
    heading = ds["heading"].values.astype(float)
    if not np.isfinite(heading).any():
        return False
    source = str(ds.attrs.get("sensors_src", ""))
    from_sensor = len(source) == 8 and source[3] == "1"
    return from_sensor or bool(np.any(heading[np.isfinite(heading)] != 0.0))


def clock_fixes(gps: Pd0Gps | None) -> np.ndarray | None:
    """Per GPS record with both times, its ADCP clock time and GPS UTC minus the ADCP
    clock ((fixes, 2) int64 ns); None when the file has no GPS records."""
    if gps is None:
        return None
    valid = ~(np.isnat(gps.time) | np.isnat(gps.adcp_time))
    hdw_ns = gps.adcp_time.astype("int64")[valid]
    return np.stack([hdw_ns, gps.time.astype("int64")[valid] - hdw_ns], axis=1)


def clock_offset_ns(diff_ns: np.ndarray) -> int:
    """GPS UTC minus the ADCP clock (ns): the median over fixes, to the millisecond."""
    return int(round_ms(np.median(diff_ns)))


def _clock_offset(fixes: np.ndarray | None, given_s: float | None, notes: list[str]) -> int:
    """GPS UTC minus the ADCP clock (ns): ``given_s`` when given, else the median over
    ``fixes`` (:func:`clock_fixes`); 0 when the file cannot tell."""
    if given_s is not None:
        offset = int(round_ms(round(given_s * 1e9)))
        notes.append(f"GPS UTC minus ADCP clock: {offset / 1e9:+.2f} s (gps_clock_offset_s "
                     "given); ensemble times corrected to UTC")
        return offset
    if fixes is None:
        notes.append("ensemble times are the instrument clock, taken as UTC "
                     "(give time_offset_s if it ran on local time)")
        return 0
    if not len(fixes):
        notes.append("no GPS fix has both times: ensemble times are the instrument clock")
        return 0
    offset = clock_offset_ns(fixes[:, 1])
    notes.append(f"GPS UTC minus ADCP clock: {offset / 1e9:+.2f} s (median of {len(fixes)} "
                 "fixes); ensemble times corrected to UTC")
    return offset


def _profile(dec: Pd0Decoded, offset_ns: int, declination_deg: float, notes: list[str]
             ) -> tuple[EarthProfile, bool]:
    """The earth-frame profile of ``dec``, with its GPS velocity, and whether an
    ensemble's GPS velocity is a difference of GGA positions."""
    vel_gps, differenced = _gps_velocity(dec, declination_deg, notes)
    return EarthProfile(
        time_ns=times_ns(dec.time) + offset_ns,
        range_m=dec.range_m.astype(float),
        vel=dec.vel[:3].astype(float),
        recorded=dec.good,
        vel_bt=dec.vel_bt[:2].astype(float) if dec.vel_bt is not None else None,
        dist_bt=dec.dist_bt.astype(float) if dec.dist_bt is not None else None,
        beam_angle_deg=dec.beam_angle_deg,
        cell_size_m=dec.cell_size_m,
        vel_gps=vel_gps,
    ), differenced


def _has_fix(gps: Pd0Gps) -> np.ndarray:
    """Per GPS record: a position within range, with a fix where the records say."""
    lat, lon = gps.lat.astype(float), gps.lon.astype(float)
    ok = np.isfinite(lat) & np.isfinite(lon) & (np.abs(lat) <= 90) & (np.abs(lon) <= 360)
    return ok if gps.fix is None else ok & (gps.fix > 0)


def _nav(gps: Pd0Gps, offset_ns: int, notes: list[str]) -> pd.DataFrame:
    """The GPS fixes, on the ensembles' UTC clock (each at its ensemble's ADCP time)."""
    ok = _has_fix(gps)
    notes.append(f"nav: {int(ok.sum())} GPS fixes, {int((~ok).sum())} without a fix dropped")
    return pd.DataFrame({"time_ns": (times_ns(gps.adcp_time) + offset_ns)[ok],
                         "lat": gps.lat.astype(float)[ok], "lon": gps.lon.astype(float)[ok]})


def _gps_velocity(dec: Pd0Decoded, declination_deg: float, notes: list[str]
                  ) -> tuple[np.ndarray | None, bool]:
    """Per ensemble, the platform's velocity over ground from GPS (2, ensembles; m/s, NaN
    where none), turned into the compass frame of ``vel`` by ``-declination_deg``; None
    without GPS.  Also whether an ensemble's is a difference of GGA positions.

    An ensemble has a GPS velocity when it holds a GPS record (WinRiver II: DOLfYN's
    choice, its last GGA of a new time; VMDAS: its navigation block), matched by the
    ensemble's own time (``adcp_time``).  It is the record's VTG speed and
    track over ground where present, else a difference of GGA positions: VMDAS's
    own speed and direction made good (from its first and last fix of the
    ensemble, at full resolution) where the file has them, else the difference
    of the fixes before and after the record (``_gga_velocity``).
    """
    gps = dec.gps
    if gps is None:
        return None, False
    n = len(dec.time)
    rows = _gps_rows(dec.time, gps.adcp_time)
    vtg = _track_velocity(gps.speed_over_ground_mps, gps.track_deg, len(gps.time))
    made_good = _track_velocity(gps.speed_made_good_mps, gps.direction_made_good_deg,
                                len(gps.time))
    has_made_good = np.isfinite(made_good).all(axis=0)
    gga = np.where(has_made_good, made_good, _gga_velocity(gps))
    from_vtg = np.isfinite(vtg).all(axis=0)
    chosen = np.where(from_vtg, vtg, gga)
    has = np.isfinite(chosen).all(axis=0) & (rows >= 0)
    vel = np.full((2, n), np.nan)
    vel[:, rows[has]] = rotate_clockwise(chosen[0, has], chosen[1, has], -declination_deg)
    notes.append(f"GPS velocity for {int(has.sum())} of {n} ensembles: "
                 f"{int((has & from_vtg).sum())} from VTG, {int((has & ~from_vtg).sum())} from "
                 f"differences of GGA positions ({_gga_method(gps)})")
    return vel, bool(np.any(has & ~from_vtg & ~has_made_good))


def _gga_method(gps: Pd0Gps) -> str:
    """How this file's GGA differences are made, for the note."""
    if gps.speed_made_good_mps is not None:
        return "VMDAS's speed made good: its first and last fix of each ensemble"
    return (f"the fixes before and after, at most {GPS_GAP_S:g} s apart, over the time "
            "between their GGA UTC times")


def _gps_rows(ens_time: np.ndarray, gps_ens_time: np.ndarray) -> np.ndarray:
    """Per GPS record, the index of the ensemble with its ADCP time (-1 for none)."""
    order = np.argsort(ens_time, kind="stable")
    pos = np.clip(np.searchsorted(ens_time[order], gps_ens_time), 0, len(order) - 1)
    return np.where(ens_time[order][pos] == gps_ens_time, order[pos], -1)


def _track_velocity(speed_mps: np.ndarray | None, track_deg: np.ndarray | None, count: int
                    ) -> np.ndarray:
    """Per GPS record, east and north (m/s) from a speed (m/s) and a true track (degrees).

    NaN where the file has none: a missing or negative value, or exactly 0 m/s
    toward exactly 0 degrees, which VMDAS writes when it had no sentence (a
    platform at rest then gets its velocity from the GGA positions).
    """
    if speed_mps is None or track_deg is None:
        return np.full((2, count), np.nan)
    speed = speed_mps.astype(float)
    degrees = track_deg.astype(float)
    speed = np.where((speed >= 0) & ((speed != 0) | (degrees != 0)), speed, np.nan)
    track = np.radians(degrees)
    return np.array([speed * np.sin(track), speed * np.cos(track)])


def _gga_velocity(gps: Pd0Gps) -> np.ndarray:
    """Per GPS record, east and north (m/s) from the GGA positions of its neighbours.

    The central difference of the valid fixes before and after a record (its
    own position at either end of a run), over the difference of their GGA UTC
    times (``time``); a neighbour more than ``GPS_GAP_S`` away is not used.
    Positions are local metres on the WGS84 ellipsoid about each pair's mean
    latitude (its prime-vertical and meridional radii).
    """
    lat, lon = gps.lat.astype(float), gps.lon.astype(float)
    t_s = gps.time.astype("datetime64[ns]").astype("int64") / 1e9
    vel = np.full((2, len(lat)), np.nan)
    index = np.flatnonzero(_has_fix(gps))
    if len(index) < 2:
        return vel
    t, la, lo = t_s[index], lat[index], lon[index]
    gap = np.diff(t)
    near = (gap > 0) & (gap <= GPS_GAP_S)
    before = np.arange(len(index)) - np.concatenate([[False], near])
    after = np.arange(len(index)) + np.concatenate([near, [False]])
    span = t[after] - t[before]
    moved = after > before
    mid = np.radians((la[after] + la[before]) / 2)
    w = 1.0 - WGS84_E2 * np.sin(mid) ** 2
    east = np.radians(lo[after] - lo[before]) * WGS84_A_M / np.sqrt(w) * np.cos(mid)
    north = np.radians(la[after] - la[before]) * WGS84_A_M * (1.0 - WGS84_E2) / w ** 1.5
    with np.errstate(invalid="ignore", divide="ignore"):
        vel[:, index[moved]] = np.array([east, north])[:, moved] / span[moved]
    return vel
