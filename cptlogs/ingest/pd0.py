"""Teledyne RDI PD0 ADCP files: earth-frame water velocity, and GPS nav when the file has it.

The binary is decoded by MHKiT's DOLfYN (extra ``cptlogs[adcp]``) and rotated to
earth coordinates with the instrument's own heading, pitch and roll.  Per
ensemble, the chosen depth cells (``[flow] bins``) that pass the quality screen
are averaged; with bottom track the platform's motion is removed.  Conventions,
the ``bins`` syntax and what was found on real files: ``docs/ingest.md``.
"""

import contextlib
import io
import logging
import re
import struct
import tempfile
import warnings
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from cptlogs.errors import IngestError, MissingExtraError, ProfileError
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
DEFAULT_CELLS = 3
"""Without ``bins``: the first this-many good cells of each ensemble are averaged."""
SPIKE_MPS = 1.5
"""A cell this far (m/s, horizontal) from the median of its neighbours is a spike.

About five times the single-ping horizontal noise of a 300 kHz ADCP in 1 m cells.
"""
SPIKE_WINDOW = 5
"""Cells in the neighbourhood of the spike test (centred on the cell)."""
MIN_GPS_SPEED_MPS = 0.5
"""GPS fixes slower than this are not used to compare GPS and bottom-track courses."""

_CELLS = re.compile(r"^\s*(\d+)\s*(?:-\s*(\d+)\s*)?$")
_METRES = re.compile(r"^\s*(\d+(?:\.\d*)?)\s*m?\s*-\s*(\d+(?:\.\d*)?)\s*m\s*$")


@dataclass(frozen=True)
class BinSelection:
    """The depth cells to average: 1-based cell numbers or cell-centre distances (m).

    Distances are from the transducer to the cell centre along the instrument
    axis (DOLfYN's ``range``); both ends are inclusive.
    """

    text: str
    first_cell: int | None = None
    last_cell: int | None = None
    min_range_m: float | None = None
    max_range_m: float | None = None

    def mask(self, range_m: np.ndarray) -> np.ndarray:
        """Which cells (one per entry of ``range_m``) this selection takes."""
        if self.first_cell is not None and self.last_cell is not None:
            number = np.arange(1, len(range_m) + 1)
            return (number >= self.first_cell) & (number <= self.last_cell)
        return (range_m >= self.min_range_m - 1e-6) & (range_m <= self.max_range_m + 1e-6)


def parse_bins(text: str | None) -> BinSelection | None:
    """Parse ``[flow] bins``: ``"3"``, ``"1-3"`` (cells) or ``"2.0m-4.5m"`` (metres).

    None (no ``bins`` key) means the default, the first good cells.
    """
    if text is None:
        return None
    cells, metres = _CELLS.match(text), _METRES.match(text)
    if cells:
        first = int(cells.group(1))
        last = int(cells.group(2) or first)
        if 1 <= first <= last:
            return BinSelection(text, first_cell=first, last_cell=last)
    elif metres:
        low, high = float(metres.group(1)), float(metres.group(2))
        if low <= high:
            return BinSelection(text, min_range_m=low, max_range_m=high)
    raise ProfileError(
        f"[flow] bins = {text!r}: expected cell numbers from 1 like '1-3' or '4', "
        "or a range in metres from the transducer like '2.0m-4.5m'"
    )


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


def sidelobe_limit_m(dist_bt: np.ndarray, beam_angle_deg: float) -> np.ndarray:
    """Per ensemble, the distance (m) beyond which bottom side-lobe echoes contaminate cells.

    ``dist_bt`` (beams, ensembles) is the bottom-track range per beam, 0 when
    not found; an ensemble without any bottom range has no limit (inf).
    """
    ranges = np.where(dist_bt > 0, dist_bt, np.nan)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        nearest = np.nanmin(ranges, axis=0)
    return np.where(np.isfinite(nearest), nearest * np.cos(np.radians(beam_angle_deg)), np.inf)


def cells_to_use(good: np.ndarray, selection: np.ndarray | None) -> np.ndarray:
    """The (cell, ensemble) entries to average: the selected good ones, or the first good ones."""
    if selection is not None:
        return good & selection[:, None]
    return good & (np.cumsum(good, axis=0) <= DEFAULT_CELLS)


def average_cells(component: np.ndarray, use: np.ndarray) -> np.ndarray:
    """Per ensemble, the mean of ``component`` (cells, ensembles) over used cells; NaN if none."""
    count = use.sum(axis=0)
    total = np.where(use, component, 0.0).sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / np.maximum(count, 1), np.nan)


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
        flow = _flow(ds, path, spec, selection, offset_ns, notes)
        streams = {"flow": flow}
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
    try:
        from mhkit import dolfyn
    except ImportError as err:
        raise MissingExtraError("mhkit", "adcp", "reading RDI PD0 files") from err
    try:
        with _quiet():
            return dolfyn.read(str(source), userdata=False)
    except Exception as err:  # the decoder's failure on these bytes is bad input
        raise IngestError(f"{path}: not a readable RDI PD0 file "
                          f"({type(err).__name__}: {err})") from err


class _Collect(logging.Handler):
    """Keeps the log records it is given."""

    def __init__(self) -> None:
        super().__init__()
        self.records: list[logging.LogRecord] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append(record)


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """Run DOLfYN with its prints, warnings and root-logger lines captured, then log them.

    DOLfYN logs through the root logger (``logging.warning``), which installs a
    stderr handler on first use when the root has none; during the call the
    root's handlers are replaced by a collector.  Repeated lines are logged
    once with their count, through this module's logger.
    """
    root = logging.getLogger()
    collect, saved = _Collect(), root.handlers[:]
    root.handlers[:] = [collect]
    try:
        with (warnings.catch_warnings(record=True) as caught,
              contextlib.redirect_stdout(io.StringIO())):
            warnings.simplefilter("always")
            warnings.simplefilter("ignore", ResourceWarning)
            yield
    finally:
        root.handlers[:] = saved
        lines = [(record.levelno, record.getMessage().strip()) for record in collect.records]
        lines += [(logging.WARNING, str(warning.message)) for warning in caught]
        for (level, message), count in Counter(lines).items():
            log.log(level, "DOLfYN: %s%s", message, f" ({count} times)" if count > 1 else "")


def _earth(ds: Any, path: Path) -> Any:
    """``ds`` with ``vel`` (and ``vel_bt``) in earth coordinates; IngestError without a heading.

    The quality mask needs the recorded coordinates, so it is stored first as
    ``cpt_good``; bottom-track sentinels become NaN before the rotation mixes them.
    """
    from mhkit import dolfyn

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
        with _quiet():
            return dolfyn.rotate2(ds, "earth", inplace=False)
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
    offset = int(_round_ms(np.median(diff[valid])))
    notes.append(f"GPS UTC minus ADCP clock: {offset / 1e9:+.2f} s (median of {valid.sum()} "
                 "fixes); ensemble times corrected to UTC")
    return offset


def _round_ms(t_ns: Any) -> np.ndarray:
    """Integer nanoseconds rounded to the millisecond (PD0 clocks count hundredths of a second)."""
    return (np.asarray(t_ns, dtype="int64") + 500_000) // 1_000_000 * 1_000_000


def _times_ns(times: Any) -> np.ndarray:
    """A DOLfYN time coordinate as int64 ns since the epoch, freed of its float round-off."""
    return _round_ms(times.values.astype("datetime64[ns]").astype("int64"))


def _flow(ds: Any, path: Path, spec: FlowSpec, selection: BinSelection | None,
          offset_ns: int, notes: list[str]) -> pd.DataFrame:
    """Per ensemble: earth-frame water velocity over ground from the used cells.

    IngestError when no ensemble is left: a PD0 file is read for its flow.
    """
    range_m = ds["range"].values.astype(float)
    has_bt = "vel_bt" in ds and bool(np.isfinite(ds["vel_bt"].values[:2]).any())
    vel = ds["vel"].values.astype(float)
    recorded = ds["cpt_good"].values
    rotated = recorded & np.isfinite(vel[0]) & np.isfinite(vel[1])
    good = _screen(ds, vel, rotated, has_bt, notes)
    chosen = None if selection is None else selection.mask(range_m)
    if chosen is not None and not chosen.any():
        raise IngestError(f"{path}: [flow] bins = {selection.text!r} selects no cell; the file "
                          f"has cells 1-{len(range_m)} at {range_m[0]:.2f}-{range_m[-1]:.2f} m")
    use = cells_to_use(good, chosen)
    east, north = average_cells(vel[0], use), average_cells(vel[1], use)
    notes.append(_bins_note(selection, use, range_m))
    no_cell = ~use.any(axis=0)
    drop = no_cell.copy()
    if _bottom_track_mode(spec.bottom_track, has_bt, path):
        bt = ds["vel_bt"].values.astype(float)
        east, north = east - bt[0], north - bt[1]
        no_bt = ~no_cell & ~(np.isfinite(bt[0]) & np.isfinite(bt[1]))
        drop |= no_bt
        notes.append(f"bottom track applied (water = measured - bottom-track velocity); "
                     f"{int(no_bt.sum())} ensembles without bottom track dropped")
    else:
        notes.append("bottom track not applied: velocities are relative to the instrument"
                     if has_bt else "no bottom track in the file: velocities as measured")
    notes.append(_no_cell_note(recorded, rotated, use, chosen))
    keep = ~drop
    if not keep.any():
        raise IngestError(f"{path}: no ensemble gives a usable water velocity; {notes[-1]}"
                          + ("" if no_cell.all() else f"; {notes[-2]}"))
    return pd.DataFrame({"time_ns": (_times_ns(ds["time"]) + offset_ns)[keep],
                         "east_mps": east[keep], "north_mps": north[keep]})


def _no_cell_note(recorded: np.ndarray, rotated: np.ndarray, use: np.ndarray,
                  chosen: np.ndarray | None) -> str:
    """How many ensembles have no cell to average, and at which stage they lost the last one.

    The (cell, ensemble) masks are the cells valid as recorded, those with an
    earth velocity after the rotation, and those used after the screen.
    """
    if chosen is not None:
        recorded, rotated = recorded & chosen[:, None], rotated & chosen[:, None]
    had_recorded, had_rotated = recorded.any(axis=0), rotated.any(axis=0)
    no_cell = ~use.any(axis=0)
    return (f"{int(no_cell.sum())} of {len(no_cell)} ensembles dropped: no good cell "
            f"({int((~had_recorded).sum())} with no valid cell as recorded, "
            f"{int((had_recorded & ~had_rotated).sum())} with no earth velocity after the "
            f"rotation, {int((had_rotated & no_cell).sum())} with every cell screened out)")


def _screen(ds: Any, vel: np.ndarray, rotated: np.ndarray, has_bt: bool,
            notes: list[str]) -> np.ndarray:
    """The good (cell, ensemble) entries among ``rotated``: side-lobe limit, spikes.

    ``rotated`` are the cells valid as recorded that have an earth velocity
    after the rotation (a bad fourth beam in beam coordinates leaves none).
    """
    good = rotated
    lost = int((ds["cpt_good"].values & ~rotated).sum())
    notes.append(f"{lost} cells valid as recorded but without an earth velocity after the "
                 "rotation set missing")
    if has_bt and "dist_bt" in ds:
        limit = sidelobe_limit_m(ds["dist_bt"].values.astype(float), ds.attrs["beam_angle"])
        far_edge = ds["range"].values.astype(float) + ds.attrs["cell_size"] / 2.0
        beyond = good & (far_edge[:, None] > limit[None, :])
        good = good & ~beyond
        notes.append(f"{int(beyond.sum())} cells beyond the side-lobe limit "
                     f"(bottom range x cos {ds.attrs['beam_angle']} deg) set missing")
    spikes = spike_cells(vel[0], vel[1], good)
    notes.append(f"{int(spikes.sum())} spike cells (more than {SPIKE_MPS} m/s from the median "
                 f"of their {SPIKE_WINDOW}-cell neighbourhood) set missing")
    return good & ~spikes


def spike_cells(east: np.ndarray, north: np.ndarray, good: np.ndarray) -> np.ndarray:
    """Good cells whose horizontal velocity is far from the median of their neighbourhood.

    ``east``, ``north`` and ``good`` have shape (cells, ensembles).  The median
    runs over the good cells among the ``SPIKE_WINDOW`` centred on each cell
    (itself included); a cell with fewer than 3 good cells there is not judged.
    """
    half = SPIKE_WINDOW // 2
    pad = ((half, half), (0, 0))
    cells = good.shape[0]
    window_e = np.pad(np.where(good, east, np.nan), pad, constant_values=np.nan)
    window_n = np.pad(np.where(good, north, np.nan), pad, constant_values=np.nan)
    stack_e = np.stack([window_e[i:i + cells] for i in range(SPIKE_WINDOW)])
    stack_n = np.stack([window_n[i:i + cells] for i in range(SPIKE_WINDOW)])
    judged = good & (np.isfinite(stack_e).sum(axis=0) >= 3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        deviation = np.hypot(east - np.nanmedian(stack_e, axis=0),
                             north - np.nanmedian(stack_n, axis=0))
    return judged & (deviation > SPIKE_MPS)


def _bins_note(selection: BinSelection | None, use: np.ndarray, range_m: np.ndarray) -> str:
    used = np.flatnonzero(use.any(axis=1))
    span = (f"cells {used[0] + 1}-{used[-1] + 1} ({range_m[used[0]]:.2f}-"
            f"{range_m[used[-1]]:.2f} m)" if len(used) else "no cell")
    if selection is None:
        return f"bins: default, the first {DEFAULT_CELLS} good cells of each ensemble; used {span}"
    return f"bins: {selection.text!r}; used {span}"


def _bottom_track_mode(mode: str, has_bt: bool, path: Path) -> bool:
    """Whether to remove the platform's motion: ``auto`` when present, ``on`` requires it."""
    if mode == "on" and not has_bt:
        raise IngestError(f"{path}: [flow] bottom_track = 'on' but the file has no bottom-track "
                          "velocity; use 'auto' or 'off'")
    return has_bt and mode != "off"


def _nav(ds: Any, offset_ns: int, notes: list[str]) -> pd.DataFrame:
    """The GPS fixes (WinRiver ``latitude_gps``/``longitude_gps``), on the ensembles' UTC clock."""
    lat = ds["latitude_gps"].values.astype(float)
    lon = ds["longitude_gps"].values.astype(float)
    if "hdwtime_gps" in ds:
        time_ns = _times_ns(ds["hdwtime_gps"]) + offset_ns
    else:
        time_ns = _times_ns(ds["time_gps"])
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
    ens_s = (_times_ns(ds["time"]) + offset_ns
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
