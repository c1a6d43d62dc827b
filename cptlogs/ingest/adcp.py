"""What the ADCP readers (RDI PD0, Nortek AD2CP) share once velocities are in earth coordinates.

The ``[flow] bins`` selection, the quality screens applied after the rotation
(side-lobe limit, spikes), the per-ensemble average of the chosen cells, the
velocity reference (``[flow] reference``: bottom track, GPS or none) and the
count of dropped ensembles by reason, the per-cell profile table
(``flow_profile``), the capture of DOLfYN's output and its time coordinate.  Each reader turns its
file into an :class:`EarthProfile` and calls :func:`water_flow`; conventions
and what was found on real files: ``docs/ingest.md``.
"""

import contextlib
import io
import logging
import re
import warnings
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from cptlogs.errors import IngestError, ProfileError
from cptlogs.flowref import AUTO, BOTTOM_TRACK, GPS, NONE
from cptlogs.imports import optional_module
from cptlogs.ingest.profile import FlowSpec

log = logging.getLogger(__name__)

DEFAULT_CELLS = 3
"""Without ``bins``: the first this-many good cells of each ensemble are averaged."""
SPIKE_MPS = 1.5
"""A cell this far (m/s, horizontal) from the median of its neighbours is a spike.

About five times the single-ping horizontal noise of a 300 kHz ADCP in 1 m cells.
"""
SPIKE_WINDOW = 5
"""Cells in the neighbourhood of the spike test (centred on the cell)."""

MIN_GPS_SPEED_MPS = 0.5
"""Ensembles slower than this (GPS) are not used to compare GPS and bottom-track courses."""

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
        if self.min_range_m is None or self.max_range_m is None:
            raise ValueError(f"bin selection {self.text!r} has neither cells nor distances")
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


@dataclass(frozen=True)
class EarthProfile:
    """One ADCP file's water profile in earth coordinates, as plain arrays.

    ``time_ns`` (ensembles,) int64 UTC; ``range_m`` (cells,) cell-centre
    distance from the transducer (m); ``vel`` (3, cells, ensembles) east,
    north, up (m/s, NaN where none); ``recorded`` (cells, ensembles) the cells
    valid as recorded (the reader's own quality test, before the rotation);
    ``vel_bt`` (2, ensembles) bottom-track east, north (m/s, NaN where none)
    or None; ``dist_bt`` (beams, ensembles) bottom range per beam (m, 0 where
    not found) or None; ``beam_angle_deg`` and ``cell_size_m`` for the
    side-lobe limit; ``vel_gps`` (2, ensembles) the platform's velocity over
    ground from GPS, east, north (m/s, in the frame of ``vel``; NaN where none)
    or None when the file has no GPS.
    """

    time_ns: np.ndarray
    range_m: np.ndarray
    vel: np.ndarray
    recorded: np.ndarray
    vel_bt: np.ndarray | None
    dist_bt: np.ndarray | None
    beam_angle_deg: float
    cell_size_m: float
    vel_gps: np.ndarray | None = None

    @property
    def has_bottom_track(self) -> bool:
        """Whether any ensemble has a bottom-track velocity."""
        return self.vel_bt is not None and bool(np.isfinite(self.vel_bt[:2]).any())

    @property
    def has_gps(self) -> bool:
        """Whether any ensemble has a GPS velocity."""
        return self.vel_gps is not None and bool(np.isfinite(self.vel_gps).all(axis=0).any())


@dataclass(frozen=True)
class EnsembleDrops:
    """How many ensembles of a file gave no ``flow`` row, by reason.

    ``damaged``: failed the checksum or header test (counted from the damaged
    bytes at the typical ensemble length); ``cut_short``: the partial ensemble
    at the end of a cut file; ``not_decoded``: intact but not decoded;
    ``no_good_cell``: no cell left after the quality screens; ``no_reference``:
    a good cell but none of the velocity references the ``reference`` mode
    allows.
    """

    damaged: int = 0
    cut_short: int = 0
    not_decoded: int = 0
    no_good_cell: int = 0
    no_reference: int = 0

    @property
    def total(self) -> int:
        """Every dropped ensemble."""
        return sum(getattr(self, f.name) for f in fields(self))

    def text(self, kept: int) -> str:
        """The drop note: the file's ensembles, the kept ones and each reason's count."""
        reasons = ", ".join(f"{getattr(self, f.name)} {f.name.replace('_', ' ')}"
                            for f in fields(self))
        return (f"ensembles: {kept + self.total} in the file, {kept} kept, {self.total} "
                f"dropped ({reasons})")


@dataclass(frozen=True)
class AdcpFlow:
    """What :func:`water_flow` gives: the ``flow`` rows and the per-cell profile (raw streams).

    Per ensemble of the profile: ``reference`` what its platform motion was
    taken from (``""`` where dropped) and ``screen`` the :class:`EnsembleDrops`
    reason that dropped it (``no_good_cell``, ``no_reference``; ``""`` where
    kept); ``drops`` counts them.
    """

    flow: pd.DataFrame
    profile: pd.DataFrame
    reference: np.ndarray
    screen: np.ndarray
    drops: EnsembleDrops

    @property
    def kept(self) -> np.ndarray:
        """Which ensembles of the profile gave a ``flow`` row."""
        return self.screen == ""


def water_flow(prof: EarthProfile, path: Path, spec: FlowSpec,
               selection: BinSelection | None, notes: list[str],
               required: bool = True) -> AdcpFlow:
    """Per ensemble: earth-frame water velocity over ground from the used cells, and the profile.

    IngestError when no ensemble is left and ``required``: an ADCP file is
    read for its flow (a second profile of the same file that only fills
    ``flow_profile`` is not required to give one).
    """
    vel, range_m = prof.vel, prof.range_m
    rotated = prof.recorded & np.isfinite(vel[0]) & np.isfinite(vel[1])
    good = _screen(prof, rotated, notes)
    chosen = None if selection is None else selection.mask(range_m)
    if selection is not None and chosen is not None and not chosen.any():
        raise IngestError(f"{path}: [flow] bins = {selection.text!r} selects no cell; the file "
                          f"has cells 1-{len(range_m)} at {range_m[0]:.2f}-{range_m[-1]:.2f} m")
    use = cells_to_use(good, chosen)
    notes.append(_bins_note(selection, use, range_m))
    reference, platform = references(prof, spec.reference, path)
    over_ground = vel[:3].copy()
    over_ground[:2] -= platform[:, None, :]
    no_cell = ~use.any(axis=0)
    no_reference = ~no_cell & (reference == "")
    referenced = _reference_note(spec.reference, reference[~no_cell], prof)
    unused = _no_cell_note(prof.recorded, rotated, use, chosen)
    notes += [referenced, *filter(None, [compare_references(prof)]), unused]
    keep = ~no_cell & ~no_reference
    if required and not keep.any():
        raise IngestError(f"{path}: no ensemble gives a usable water velocity; {unused}"
                          + ("" if no_cell.all() else f"; {referenced}"))
    east, north = average_cells(over_ground[0], use), average_cells(over_ground[1], use)
    flow = pd.DataFrame({"time_ns": prof.time_ns[keep], "east_mps": east[keep],
                         "north_mps": north[keep], "reference": reference[keep]})
    screen = np.where(no_cell, "no_good_cell", np.where(no_reference, "no_reference", ""))
    drops = EnsembleDrops(no_good_cell=int(no_cell.sum()), no_reference=int(no_reference.sum()))
    return AdcpFlow(flow, _profile_rows(prof, over_ground, prof.recorded, good, use & keep),
                    np.where(keep, reference, ""), screen, drops)


def references(prof: EarthProfile, mode: str, path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Per ensemble, the reference ``mode`` gives it and the platform's motion to remove.

    Returns the reference names (``bottom-track``, ``gps``, ``none``, or ``""``
    where the mode allows none that the ensemble has) and the (2, ensembles)
    velocity (m/s) subtracted from every cell: the bottom-track velocity
    (the bottom's motion seen from the instrument, minus the platform's), minus
    the GPS velocity, or 0 (NaN where the ensemble has no reference, so its
    cells are null in the profile).  ``auto`` is bottom track where valid, else GPS,
    and ``none`` throughout for a file with neither.  IngestError when the mode
    names a reference the file does not have at all.
    """
    count = len(prof.time_ns)
    reference = np.full(count, "", dtype=object)
    platform = np.full((2, count), np.nan)
    if mode == NONE or (mode == AUTO and not (prof.has_bottom_track or prof.has_gps)):
        reference[:] = NONE
        return reference, np.zeros((2, count))
    for name, has, given in ((BOTTOM_TRACK, prof.has_bottom_track, prof.vel_bt),
                             (GPS, prof.has_gps, prof.vel_gps)):
        if mode == name and not has:
            raise IngestError(f"{path}: [flow] reference = {mode!r} but the file has no "
                              f"{'bottom-track' if name == BOTTOM_TRACK else 'GPS'} "
                              "velocity; use 'auto' or 'none'", option="reference")
        if mode not in (name, AUTO) or not has or given is None:
            continue
        valid = (reference == "") & np.isfinite(given[:2]).all(axis=0)
        reference[valid] = name
        platform[:, valid] = given[:2, valid] if name == BOTTOM_TRACK else -given[:2, valid]
    return reference, platform


def _reference_note(mode: str, reference: np.ndarray, prof: EarthProfile) -> str:
    """How the ensembles with a good cell were referenced, and how many had no reference."""
    counts = {name: int((reference == name).sum()) for name in (BOTTOM_TRACK, GPS, NONE)}
    used = ", ".join(f"{n} {name}" for name, n in counts.items() if n)
    missing = int((reference == "").sum())
    has = [name for name, present in ((BOTTOM_TRACK, prof.has_bottom_track),
                                      (GPS, prof.has_gps)) if present]
    return (f"reference {mode!r} (water = measured - bottom-track velocity, or measured + "
            f"GPS velocity; the file has {' and '.join(has) or 'neither'}): ensembles "
            f"{used or 'none'}; {missing} without a reference dropped")


def compare_references(prof: EarthProfile) -> str | None:
    """The note comparing the platform velocity from GPS with minus the bottom-track velocity.

    Over the ensembles that have both and move at least ``MIN_GPS_SPEED_MPS``:
    equal speeds confirm the bottom-track sign; the course difference is the
    error of the compass-based earth frame (declination, deviation).  None
    when fewer than 3 ensembles have both.
    """
    if prof.vel_bt is None or prof.vel_gps is None:
        return None
    gps, bt = prof.vel_gps, -prof.vel_bt[:2]
    speed = np.hypot(gps[0], gps[1])
    both = np.isfinite(gps).all(axis=0) & np.isfinite(bt).all(axis=0)
    moving = both & (speed > MIN_GPS_SPEED_MPS)
    if moving.sum() < 3:
        return None
    turn = np.degrees(np.arctan2(gps[0], gps[1]) - np.arctan2(bt[0], bt[1]))[moving]
    return (f"GPS vs bottom track over {int(moving.sum())} ensembles that have both: platform "
            f"speed {speed[moving].mean():.2f} m/s (GPS), "
            f"{np.hypot(bt[0], bt[1])[moving].mean():.2f} m/s (-bottom track); GPS course "
            f"minus compass-frame course {np.median((turn + 180) % 360 - 180):+.1f} deg")


def _profile_rows(prof: EarthProfile, vel: np.ndarray, recorded: np.ndarray,
                  good: np.ndarray, used: np.ndarray) -> pd.DataFrame:
    """One row per (ensemble, cell), ensemble-major: the raw ``flow_profile`` stream.

    Velocities are null where the cell had no valid value as recorded (or its
    ensemble no velocity reference); ``good`` says it passed every screen,
    ``used`` that it is in its ensemble's ``flow`` row.
    """
    cells, ensembles = len(prof.range_m), len(prof.time_ns)
    valid = recorded & np.isfinite(vel).all(axis=0)

    def flat(values: np.ndarray) -> np.ndarray:
        return values.T.reshape(-1)

    return pd.DataFrame({
        "time_ns": np.repeat(prof.time_ns, cells),
        "cell": np.tile(np.arange(1, cells + 1, dtype=np.int32), ensembles),
        "range_m": np.tile(prof.range_m.astype(float), ensembles),
        "east_mps": flat(np.where(valid, vel[0], np.nan)),
        "north_mps": flat(np.where(valid, vel[1], np.nan)),
        "up_mps": flat(np.where(valid, vel[2], np.nan)),
        "good": flat(good & valid),
        "used": flat(used),
    })


def _screen(prof: EarthProfile, rotated: np.ndarray, notes: list[str]) -> np.ndarray:
    """The good (cell, ensemble) entries among ``rotated``: side-lobe limit, spikes.

    ``rotated`` are the cells valid as recorded that have an earth velocity
    after the rotation (a bad fourth beam in beam coordinates leaves none).
    """
    good = rotated
    lost = int((prof.recorded & ~rotated).sum())
    notes.append(f"{lost} cells valid as recorded but without an earth velocity after the "
                 "rotation set missing")
    if prof.has_bottom_track and prof.dist_bt is not None:
        limit = sidelobe_limit_m(prof.dist_bt, prof.beam_angle_deg)
        far_edge = prof.range_m + prof.cell_size_m / 2.0
        beyond = good & (far_edge[:, None] > limit[None, :])
        good = good & ~beyond
        notes.append(f"{int(beyond.sum())} cells beyond the side-lobe limit "
                     f"(bottom range x cos {prof.beam_angle_deg:g} deg) set missing")
    spikes = spike_cells(prof.vel[0], prof.vel[1], good)
    notes.append(f"{int(spikes.sum())} spike cells (more than {SPIKE_MPS} m/s from the median "
                 f"of their {SPIKE_WINDOW}-cell neighbourhood) set missing")
    return good & ~spikes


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
    return (f"{int(no_cell.sum())} of {no_cell.size} ensembles dropped: no good cell "
            f"({int((~had_recorded).sum())} with no valid cell as recorded, "
            f"{int((had_recorded & ~had_rotated).sum())} with no earth velocity after the "
            f"rotation, {int((had_rotated & no_cell).sum())} with every cell screened out)")


def _bins_note(selection: BinSelection | None, use: np.ndarray, range_m: np.ndarray) -> str:
    used = np.flatnonzero(use.any(axis=1))
    span = (f"cells {used[0] + 1}-{used[-1] + 1} ({range_m[used[0]]:.2f}-"
            f"{range_m[used[-1]]:.2f} m)" if len(used) else "no cell")
    if selection is None:
        return f"bins: default, the first {DEFAULT_CELLS} good cells of each ensemble; used {span}"
    return f"bins: {selection.text!r}; used {span}"


def dolfyn(purpose: str) -> Any:
    """MHKiT's ``dolfyn`` module; MissingExtraError naming the ``adcp`` extra without it."""
    return optional_module("mhkit.dolfyn", "mhkit", "adcp", purpose)


def dolfyn_read(source: Path, path: Path, kind: str, logger: logging.Logger) -> Any:
    """DOLfYN's dataset of ``source`` (``path`` or a stand-in for it), its output logged.

    Any failure of the decoder on these bytes is bad input: an IngestError
    saying ``path`` is not a readable ``kind`` file.  Lines DOLfYN logs name
    ``path``, not the stand-in.
    """
    module = dolfyn(f"reading {kind} files")
    try:
        with quiet(logger, {str(source): str(path)}):
            return module.read(str(source), userdata=False)
    except Exception as err:  # the decoder's failure on these bytes is bad input
        raise IngestError(f"{path}: not a readable {kind} file "
                          f"({type(err).__name__}: {err})") from err


def round_ms(t_ns: Any) -> np.ndarray:
    """Integer nanoseconds rounded to the millisecond (ADCP clocks count at most 0.1 ms)."""
    return (np.asarray(t_ns, dtype="int64") + 500_000) // 1_000_000 * 1_000_000


def times_ns(times: np.ndarray) -> np.ndarray:
    """DOLfYN's times (a datetime64 array) as int64 ns since the epoch, freed of their
    float round-off."""
    return round_ms(times.astype("datetime64[ns]").astype("int64"))


class _Collect(logging.Handler):
    """Keeps the log records it is given."""

    def __init__(self) -> None:
        super().__init__()
        self.records: list[logging.LogRecord] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append(record)


@contextlib.contextmanager
def quiet(logger: logging.Logger, rename: dict[str, str] | None = None) -> Iterator[None]:
    """Run DOLfYN with its prints, warnings and root-logger lines captured, then log them.

    DOLfYN logs through the root logger (``logging.warning``), which installs a
    stderr handler on first use when the root has none; during the call the
    root's handlers are replaced by a collector.  Repeated lines are logged
    once with their count, through ``logger`` (the reader's); each key of
    ``rename`` in a line (a temporary path) is replaced by its value.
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
        for old, new in (rename or {}).items():
            lines = [(level, message.replace(old, new)) for level, message in lines]
        for (level, message), count in Counter(lines).items():
            logger.log(level, "DOLfYN: %s%s", message, f" ({count} times)" if count > 1 else "")
