"""Teledyne RDI PD0 ADCP files: earth-frame water velocity, and GPS nav when the file has it.

The binary is decoded by MHKiT's DOLfYN (extra ``cptlogs[adcp]``) and rotated to
earth coordinates with the instrument's own heading, pitch and roll.  Per
ensemble, the chosen depth cells (``[flow] bins``) that pass the quality screen
are averaged; with bottom track the platform's motion is removed.  Conventions,
the ``bins`` syntax and what was found on real files: ``docs/ingest.md``.
"""

import contextlib
import logging
import struct
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from cptlogs.errors import IngestError
from cptlogs.ingest.adcp import (
    AdcpFlow,
    BinSelection,
    EarthProfile,
    dolfyn,
    dolfyn_read,
    parse_bins,
    quiet,
    round_ms,
    times_ns,
    water_flow,
)
from cptlogs.ingest.pd0scan import (
    MAX_DATA_TYPES,
    Pd0Layout,
    dropping,
    intact_bytes,
    lone_data_types,
    read_layout,
)
from cptlogs.ingest.profile import FlowSpec, Profile
from cptlogs.ingest.source import InputData, Progress, file_provenance

log = logging.getLogger(__name__)

MAGIC = b"\x7f\x7f"
END_BLOCK = b"\x7f\x79\x02\x00"
"""An empty 0x7F79 block: ends the intact copy of a damaged file (see ``_intact_copy``)."""
SENTINEL_MPS = -32.768
"""RDI's bad-velocity value (-32768 mm/s)."""
MIN_PERCENT_GOOD = 50.0
"""A cell is good when at least this percentage of its pings gave a valid velocity."""
MIN_GPS_SPEED_MPS = 0.5
"""GPS fixes slower than this are not used to compare GPS and bottom-track courses."""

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
        return 1 <= n_types <= MAX_DATA_TYPES and first_offset == 6 + 2 * n_types

    def read(self, path: Path, profile: Profile, progress: Progress | None) -> InputData:
        spec: FlowSpec = profile.flow
        selection = parse_bins(spec.bins)
        data, found = read_layout(path)
        if not len(found.ensembles):
            raise IngestError(f"{path}: not a readable RDI PD0 file: no ensemble with a "
                              "consistent header and a matching checksum")
        if len(found.ensembles) < 2:
            raise IngestError(f"{path}: only 1 intact PD0 ensemble in the file; DOLfYN "
                              "decodes files of two or more")
        ds, found = _decode(path, data, found)
        ds = _earth(ds, path)
        notes = _layout_notes(found)
        offset_ns = _gps_clock_offset_ns(ds, notes)
        found_flow = _flow(ds, path, spec, selection, offset_ns, notes)
        streams = {"flow": found_flow.flow}
        if "latitude_gps" in ds:
            streams["nav"] = _nav(ds, offset_ns, notes)
            _compare_gps_bottom_track(ds, streams["nav"], offset_ns, notes)
        n_read = ds.sizes["time"]
        if n_read < len(found.ensembles):
            notes.append(f"DOLfYN decoded {n_read} of the {len(found.ensembles)} intact "
                         "ensembles in the file")
        if progress is not None:
            progress(path.stat().st_size)
        complete = found.cut_at is None and not len(found.damaged)
        return InputData(
            provenance=[file_provenance(path, self.name, complete, n_read)],
            streams=streams,
            notes=[f"{path}: {note}" for note in notes],
            fallback=frozenset({"nav"}),
            flow_profile=found_flow.profile,
        )


def _layout_notes(found: Pd0Layout) -> list[str]:
    """What the scan of the ensembles found: damage, skipped blocks, a cut-short end."""
    notes = []
    if len(found.damaged):
        lost = found.damaged_ensembles
        notes.append(f"{lost} of {lost + len(found.ensembles)} ensembles damaged (checksum or "
                     f"header) and dropped, bytes {found.damage_text()}")
    if found.other_blocks:
        notes.append(f"{found.other_blocks} 0x7F79 blocks between ensembles skipped")
    if found.cut_at is not None:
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
    """``path`` itself when nothing is damaged (unless ``copy``), else a temporary file of
    its intact ensembles.

    A file that has bytes after its last intact ensemble gets a 4-byte 0x7F79
    block after it in the copy: DOLfYN decodes an ensemble only when another
    header (or the cut-short ensemble of the original) follows it.
    """
    if not len(found.damaged) and not copy:
        yield path
        return
    ends_on_last = found.ensembles[-1, 1] == found.size
    with tempfile.TemporaryDirectory(prefix="cptlogs-pd0-") as tmp:
        copy = Path(tmp) / path.name
        copy.write_bytes(intact_bytes(data, found) + (b"" if ends_on_last else END_BLOCK))
        yield copy


def _load(source: Path, path: Path) -> Any:
    """The DOLfYN dataset of ``source`` (``path`` or its intact copy); its output logged."""
    return dolfyn_read(source, path, "RDI PD0", log)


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


def _gps_clock_offset_ns(ds: Any, notes: list[str]) -> int:
    """GPS UTC minus the ADCP clock (ns, median over fixes); 0 when the file cannot tell."""
    if "time_gps" not in ds or "hdwtime_gps" not in ds:
        notes.append("ensemble times are the instrument clock, taken as UTC "
                     "(give time_offset_s if it ran on local time)")
        return 0
    diff = (ds["time_gps"].values.astype("int64") - ds["hdwtime_gps"].values.astype("int64"))
    valid = ~(np.isnat(ds["time_gps"].values) | np.isnat(ds["hdwtime_gps"].values))
    if not valid.any():
        notes.append("no GPS fix has both times: ensemble times are the instrument clock")
        return 0
    offset = int(round_ms(np.median(diff[valid])))
    notes.append(f"GPS UTC minus ADCP clock: {offset / 1e9:+.2f} s (median of {valid.sum()} "
                 "fixes); ensemble times corrected to UTC")
    return offset


def _flow(ds: Any, path: Path, spec: FlowSpec, selection: BinSelection | None,
          offset_ns: int, notes: list[str]) -> AdcpFlow:
    """The earth-frame profile of ``ds`` (after :func:`_earth`), averaged by ``water_flow``."""
    has_bt = "vel_bt" in ds
    prof = EarthProfile(
        time_ns=times_ns(ds["time"]) + offset_ns,
        range_m=ds["range"].values.astype(float),
        vel=ds["vel"].values[:3].astype(float),
        recorded=ds["cpt_good"].values,
        vel_bt=ds["vel_bt"].values[:2].astype(float) if has_bt else None,
        dist_bt=ds["dist_bt"].values.astype(float) if has_bt and "dist_bt" in ds else None,
        beam_angle_deg=float(ds.attrs.get("beam_angle", 0.0)),
        cell_size_m=float(ds.attrs.get("cell_size", 0.0)),
    )
    return water_flow(prof, path, spec, selection, notes)


def _nav(ds: Any, offset_ns: int, notes: list[str]) -> pd.DataFrame:
    """The GPS fixes (WinRiver ``latitude_gps``/``longitude_gps``), on the ensembles' UTC clock."""
    lat = ds["latitude_gps"].values.astype(float)
    lon = ds["longitude_gps"].values.astype(float)
    if "hdwtime_gps" in ds:
        time_ns = times_ns(ds["hdwtime_gps"]) + offset_ns
    else:
        time_ns = times_ns(ds["time_gps"])
    ok = np.isfinite(lat) & np.isfinite(lon) & (np.abs(lat) <= 90) & (np.abs(lon) <= 360)
    if "fix_gps" in ds:
        ok &= ds["fix_gps"].values > 0
    notes.append(f"nav: {int(ok.sum())} GPS fixes, {int((~ok).sum())} without a fix dropped")
    return pd.DataFrame({"time_ns": time_ns[ok], "lat": lat[ok], "lon": lon[ok]})


def _compare_gps_bottom_track(ds: Any, nav: pd.DataFrame, offset_ns: int,
                              notes: list[str]) -> None:
    """Note how the platform velocity from GPS compares with minus the bottom-track velocity.

    Equal speeds confirm the bottom-track sign; the course difference is the
    error of the compass-based earth frame (magnetic declination, deviation).
    """
    if "vel_bt" not in ds or "hdwtime_gps" not in ds or len(nav) < 3:
        return
    t_s = (nav["time_ns"].to_numpy() - nav["time_ns"].iloc[0]) / 1e9
    lat0 = np.radians(nav["lat"].mean())
    x = np.radians(nav["lon"].to_numpy()) * 6371008.8 * np.cos(lat0)
    y = np.radians(nav["lat"].to_numpy()) * 6371008.8
    gps_e, gps_n = np.gradient(x, t_s), np.gradient(y, t_s)
    ens_s = (times_ns(ds["time"]) + offset_ns
             - nav["time_ns"].iloc[0]) / 1e9
    bt = ds["vel_bt"].values.astype(float)
    ok_bt = np.isfinite(bt[0]) & np.isfinite(bt[1])
    bt_e = -np.interp(t_s, ens_s[ok_bt], bt[0][ok_bt])
    bt_n = -np.interp(t_s, ens_s[ok_bt], bt[1][ok_bt])
    moving = np.hypot(gps_e, gps_n) > MIN_GPS_SPEED_MPS
    if moving.sum() < 3:
        return
    turn = np.degrees(np.arctan2(gps_e, gps_n) - np.arctan2(bt_e, bt_n))[moving]
    notes.append(
        f"GPS vs bottom track over {int(moving.sum())} fixes: platform speed "
        f"{np.hypot(gps_e, gps_n)[moving].mean():.2f} m/s (GPS), "
        f"{np.hypot(bt_e, bt_n)[moving].mean():.2f} m/s (-bottom track); GPS course minus "
        f"compass-frame course {np.median((turn + 180) % 360 - 180):+.1f} deg "
        f"(declination in the file: {ds.attrs.get('declination', 0.0)} deg)"
    )
