"""Nortek AD2CP files (Signature ADCPs, DVL-class instruments): earth-frame water velocity.

The record layout is checked first (``ad2cpscan``: header and data checksums);
the binary is decoded by MHKiT's DOLfYN (extra ``cptlogs[adcp]``) and rotated
to earth coordinates with the instrument's own heading, pitch and roll.  A
file holds burst and/or averaged profiles (two *plans*; DOLfYN returns a
dual-profile file as two datasets): one plan feeds ``flow`` (``[flow] plan``,
by default the one with correlated cells at the higher ensemble rate), every
cell of both goes to ``flow_profile``.  Bins, screens, averaging and bottom
track are shared with the PD0 reader (``cptlogs.ingest.adcp``).  What real
files taught us: ``docs/ingest.md``.
"""

import contextlib
import dataclasses
import json
import logging
import os
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cptlogs.errors import IngestError
from cptlogs.ingest.ad2cpplan import (
    FILLED,
    RECORD_IDS,
    SUFFIXES,
    PlanProfile,
    choose_plan,
    drops_note,
    with_other_plan,
)
from cptlogs.ingest.ad2cpscan import Ad2cpLayout, header_ok, read_layout
from cptlogs.ingest.adcp import (
    AdcpFlow,
    EarthProfile,
    dolfyn,
    dolfyn_read,
    parse_bins,
    quiet,
    times_ns,
    water_flow,
)
from cptlogs.ingest.profile import FlowSpec, Profile
from cptlogs.ingest.source import InputData, Progress, file_provenance

log = logging.getLogger(__name__)

MIN_CORRELATION_PCT = 50.0
"""A cell is good when every beam's correlation is at least this (Nortek's usual threshold)."""
NO_DATA_COUNT = -32768
"""The 16-bit velocity count a Signature writes where it has no value (the lowest one).

Sig100_avg.ad2cp holds it in all four components of 4950 cells, 691 of them
with every beam's correlation above 50 %.
"""
BOTTOM_TRACK_GAP_S = 1.0
"""A bottom-track sample this far (s) from an ensemble is not used for it."""
STRING_ID = 0xA0
"""The record ID of the instrument's text (its configuration at the start of a file)."""
_PRINTABLE = frozenset(range(0x20, 0x7F)) | {9, 10, 13}
_TEXT = _PRINTABLE | {0}


@dataclass(frozen=True)
class Ad2cpEnsembles:
    """The ensembles of the plan that feeds ``flow``, as :class:`Ad2cpReader` reads them.

    ``time_ns`` (ensembles,) int64 UTC (DOLfYN's times rounded to the
    millisecond) and ``vel`` (3, cells, ensembles) east, north, up in m/s,
    rotated to earth by DOLfYN, before any velocity reference (bottom track) is
    subtracted, of every ensemble DOLfYN decoded from a record; ``kept``
    (ensembles,) those that give a ``flow`` row; ``dropped`` the ensembles
    that give none, by reason, including those DOLfYN made up (``FILLED``,
    absent from ``time_ns``): ``kept.sum() + sum(dropped.values())`` is the
    number of ensembles DOLfYN returns for the plan.
    """

    plan: str
    time_ns: np.ndarray
    vel: np.ndarray
    kept: np.ndarray
    dropped: dict[str, int]


@dataclass(frozen=True)
class _Reading:
    """Everything :class:`Ad2cpReader` makes of one file."""

    ensembles: Ad2cpEnsembles
    found: AdcpFlow
    notes: list[str]
    complete: bool


class Ad2cpReader:
    """The Nortek AD2CP reader (``format = "ad2cp"``)."""

    name = "ad2cp"
    description = "Nortek AD2CP (Signature) ADCP file: earth-frame flow, needs cptlogs[adcp]"
    suffixes = (".ad2cp",)

    def sniff(self, path: Path, head: bytes) -> bool:
        """AD2CP content: a record header (sync 0xA5, size, ID, family 0x10) with its checksum."""
        return header_ok(head)

    def read(self, path: Path, profile: Profile, progress: Progress | None) -> InputData:
        reading = _read(path, profile.flow)
        if progress is not None:
            progress(path.stat().st_size)
        return InputData(
            provenance=[file_provenance(path, self.name, reading.complete,
                                        len(reading.ensembles.time_ns))],
            streams={"flow": reading.found.flow},
            notes=[f"{path}: {note}" for note in reading.notes],
            flow_profile=reading.found.profile,
        )


def earth_ensembles(path: Path, spec: FlowSpec | None = None) -> Ad2cpEnsembles:
    """The earth velocities, times and drops of the plan of ``path`` that feeds ``flow``.

    Exactly what :class:`Ad2cpReader` reads (``spec`` is the profile's
    ``[flow]``, default keys without it), before any reference is
    subtracted: compare it with ``dolfyn.rotate2(ds, "earth")``.  The same
    IngestError as the reader when the file is refused.
    """
    return _read(path, spec or FlowSpec()).ensembles


def _read(path: Path, spec: FlowSpec) -> _Reading:
    """The checked layout, DOLfYN's decoding, both plans, and the flow of the chosen one."""
    data, found = read_layout(path)
    if not len(found.records):
        raise IngestError(f"{path}: not a readable Nortek AD2CP file: no record with "
                          "matching header and data checksums")
    if found.records[0, 0] != 0 or data[2] != STRING_ID:
        raise IngestError(f"{path}: the AD2CP file does not start with an intact "
                          "configuration record (ID 0xA0), which decoding needs")
    if _count(data, found, STRING_ID) == len(found.records):
        raise IngestError(f"{path}: the AD2CP file holds no data record, only the "
                          "instrument's configuration text")
    notes = _layout_notes(data, found)
    datasets = _plans(_decode(path, data, found), path)
    intact = {plan: _count(data, found, RECORD_IDS[plan]) for plan in datasets}
    used, other = choose_plan({plan: _try_plan(ds, plan, path, intact[plan])
                               for plan, ds in datasets.items()}, spec.plan, path, notes)
    notes.extend(used.notes)
    flow = water_flow(used.profile, path, spec, parse_bins(spec.bins), notes)
    profile = with_other_plan(flow.profile, other, path, spec, notes)
    dropped = {FILLED: used.filled, "no good cell": flow.drops.no_good_cell,
               "no reference": flow.drops.no_reference}
    notes.append(drops_note(used, int(flow.kept.sum()), dropped))
    ensembles = Ad2cpEnsembles(used.plan, used.profile.time_ns, used.profile.vel, flow.kept,
                               dropped)
    return _Reading(ensembles, dataclasses.replace(flow, profile=profile), notes,
                    found.cut_at is None and not _damage(data, found))


def _dim(name: str, suffix: str) -> str:
    return f"{name}{suffix}"


def _count(data: np.ndarray, found: Ad2cpLayout, record_id: int) -> int:
    """How many intact records of ``record_id`` the file holds."""
    return int((data[found.records[:, 0] + 2] == record_id).sum())


def _is_text(stretch: np.ndarray) -> bool:
    """Whether a stretch between records is the instrument's command-interface text.

    Printable ASCII and line ends, with NUL bytes allowed but not the majority
    (a zeroed sector is damage, not text).
    """
    values, counts = np.unique(stretch, return_counts=True)
    if not set(values.tolist()) <= _TEXT:
        return False
    printable = counts[np.isin(values, list(_PRINTABLE))].sum()
    return bool(printable * 2 > len(stretch))


def _damage(data: np.ndarray, found: Ad2cpLayout) -> list[tuple[int, int]]:
    """The stretches between records that are not text: damaged or foreign bytes."""
    return [(int(a), int(b)) for a, b in found.damaged if not _is_text(data[a:b])]


def _layout_notes(data: np.ndarray, found: Ad2cpLayout) -> list[str]:
    """What the scan of the records found: text, damage, a cut-short end."""
    notes = []
    damage = _damage(data, found)
    text = len(found.damaged) - len(damage)
    if text:
        notes.append(f"{text} stretches of instrument text between records skipped")
    if damage:
        shown = ", ".join(f"{a}-{b - 1}" for a, b in damage[:5])
        notes.append(f"{len(damage)} damaged stretches (checksum or header) dropped, bytes "
                     f"{shown}{' and more' if len(damage) > 5 else ''}")
    if found.cut_at is not None:
        notes.append(f"file ends inside a record at byte {found.cut_at}; the partial record "
                     "is ignored")
    return notes


def _decode(path: Path, data: np.ndarray, found: Ad2cpLayout) -> Any:
    """DOLfYN's dataset of the file (of its intact records when something is damaged)."""
    with _source(path, data, found) as source:
        return dolfyn_read(source, path, "Nortek AD2CP", log)


@contextlib.contextmanager
def _source(path: Path, data: np.ndarray, found: Ad2cpLayout) -> Iterator[Path]:
    """A path to give DOLfYN, in a temporary folder: it writes a ``.index`` beside its input.

    The file itself (a link to it) when nothing is damaged, else a copy of its
    intact records.  A stale index beside the user's file is never read.
    """
    with tempfile.TemporaryDirectory(prefix="cptlogs-ad2cp-") as tmp:
        copy = Path(tmp) / (path.stem + ".ad2cp")
        if _damage(data, found):
            copy.write_bytes(found.intact_bytes(data))
        else:
            try:
                os.symlink(path.resolve(), copy)
            except OSError:
                copy.write_bytes(data.tobytes())
        yield copy


def _plans(decoded: Any, path: Path) -> dict[str, Any]:
    """Each plan with velocity profiles and DOLfYN's dataset holding it (burst first).

    DOLfYN returns a dual-profile file (average records with burst or
    echo-sounder ones) as a tuple of two datasets, any other file as one.
    """
    datasets = decoded if isinstance(decoded, tuple | list) else (decoded,)
    plans = {plan: ds for plan, suffix in SUFFIXES.items()
             for ds in datasets if f"vel{suffix}" in ds}
    if not plans:
        raise IngestError(f"{path}: the file has no averaged or burst velocity profiles "
                          "(no 0x15 or 0x16 records)")
    return plans


def _plan_profile(ds: Any, plan: str, path: Path, intact: int) -> PlanProfile:
    """One plan of the file in earth coordinates (IngestError when it cannot be rotated)."""
    suffix = SUFFIXES[plan]
    notes: list[str] = []
    ds = _earth(_own_matrix(ds, plan, notes), path, suffix, notes)
    decoded = ds.sizes[_dim("time", suffix)]
    ds, filled = _recorded_ensembles(ds, suffix)
    notes.append(_screen_note(ds, suffix))
    found = PlanProfile(plan, _profile(ds, suffix, notes), decoded, filled, intact, ())
    return dataclasses.replace(found, notes=tuple(notes + [found.decoded_note] * bool(
        found.decoded_note)))


def _try_plan(ds: Any, plan: str, path: Path, intact: int) -> PlanProfile | IngestError:
    """The plan read to earth, or the IngestError saying why it cannot be."""
    try:
        return _plan_profile(ds, plan, path, intact)
    except IngestError as err:
        return err


def _own_matrix(ds: Any, plan: str, notes: list[str]) -> Any:
    """``ds`` with its plan's own beam-to-XYZ matrix from the configuration text.

    DOLfYN gives every dataset of a file with averaged profiles the averaged
    plan's matrix (``GETXFAVG``), also the burst one of a dual-profile file,
    and its split of such a file moves the matrix to the averaged dataset
    when it has as many ensembles as the matrix has columns; a burst plan
    recorded in beam coordinates is rotated with ``GETXFBURST``, as the
    instrument wrote it.  Only a matrix of one row and column per beam is
    taken (a burst plan of one vertical beam has 1 x 1).
    """
    own = _burst_matrix(ds) if plan == "burst" and ds.attrs.get("coord_sys") == "beam" else None
    if own is None:
        return ds
    if "beam2inst_orientmat" not in ds:
        notes.append("burst velocities rotated with the burst plan's beam-to-XYZ matrix "
                     "(GETXFBURST; DOLfYN's dataset lacks it)")
    elif np.array_equal(own, ds["beam2inst_orientmat"].values.astype(float)):
        return ds
    else:
        notes.append("burst velocities rotated with the burst plan's own beam-to-XYZ matrix "
                     "(GETXFBURST; DOLfYN gives them the averaged plan's)")
    return ds.assign(beam2inst_orientmat=(("x1", "x2"), own.astype(np.float32)))


def _burst_matrix(ds: Any) -> np.ndarray | None:
    """``GETXFBURST`` of the configuration DOLfYN keeps, when it is one row per beam."""
    try:
        xf = json.loads(ds.attrs["filehead_config"])["XFBURST"]
        own = np.array([[float(xf[f"M{r}{c}"]) for c in range(1, xf["COLS"] + 1)]
                        for r in range(1, xf["ROWS"] + 1)])
    except (TypeError, ValueError, KeyError):
        return None
    beams = ds["vel"].shape[0]
    return own if own.shape == (beams, beams) else None


def _recorded_ensembles(ds: Any, suffix: str) -> tuple[Any, int]:
    """``ds`` without the ensembles DOLfYN made up for skipped pings, and how many they were.

    DOLfYN gives a ping missing from the sequence of ensemble numbers an
    interpolated time, a status word of 0 and zero (or NaN) velocities; a
    record's status word always has bits set, so those are not data.
    """
    time = _dim("time", suffix)
    vel = ds[f"vel{suffix}"].values
    empty = (np.nan_to_num(vel) == 0).all(axis=(0, 1))
    status = f"status{suffix}"
    recorded = ~(empty & (ds[status].values == 0)) if status in ds else ~empty
    if recorded.all():
        return ds, 0
    return ds.isel({time: np.flatnonzero(recorded)}), int((~recorded).sum())


def _screen_note(ds: Any, suffix: str) -> str:
    """How many cells the recorded-quality screen (``cpt_good``) set missing."""
    good = ds[f"cpt_good{suffix}"].values
    no_data = int(ds[f"cpt_no_data{suffix}"].values.sum())
    held = f"{no_data} of them holding the no-data value {NO_DATA_COUNT}"
    if f"corr{suffix}" not in ds:
        return (f"no correlation data: only non-finite velocities and the no-data value are "
                f"screened out ({int((~good).sum())} cells, {held})")
    return (f"{int((~good).sum())} of {good.size} cells below {MIN_CORRELATION_PCT:g} % "
            f"correlation in some beam, not finite or with no data set missing ({held})")


def no_data(vel: np.ndarray) -> np.ndarray:
    """Where DOLfYN's velocities (float32, as decoded) hold :data:`NO_DATA_COUNT`.

    DOLfYN scales the recorded 16-bit counts by the record's power of ten and
    keeps no record of it, so the count is looked for at every scaling: only
    the count -32768 itself gives one of these values.
    """
    markers = [np.float32(NO_DATA_COUNT * 10.0 ** power) for power in range(-6, 1)]
    return np.isin(vel, markers)


def _earth(ds: Any, path: Path, suffix: str, notes: list[str]) -> Any:
    """``ds`` with the plan's velocities in earth coordinates; IngestError without a heading.

    The quality mask needs the recorded coordinates, so it is stored first as
    ``cpt_good`` (with the plan's suffix): finite in every beam, no beam at the
    no-data value (:func:`no_data`, also stored, as ``cpt_no_data``) and
    correlation of every beam at least :data:`MIN_CORRELATION_PCT`.
    """
    vel = ds[f"vel{suffix}"].values
    empty = no_data(vel).any(axis=0)
    good = np.isfinite(vel).all(axis=0) & ~empty
    corr = f"corr{suffix}"
    if corr in ds:
        good &= (ds[corr].values >= MIN_CORRELATION_PCT).all(axis=0)
    dims = (_dim("range", suffix), _dim("time", suffix))
    ds[f"cpt_good{suffix}"] = (dims, good)
    ds[f"cpt_no_data{suffix}"] = (dims, empty)
    coord_sys = ds.attrs.get("coord_sys")
    if coord_sys == "earth":
        notes.append("velocities recorded in earth coordinates")
        return ds
    if not _has_heading(ds, suffix):
        raise IngestError(
            f"{path}: velocities are in {coord_sys} coordinates and the file has no heading "
            "(no orientation data), so they cannot be rotated to east/north; "
            "record in earth coordinates or with the compass on"
        )
    try:
        with quiet(log):
            ds = dolfyn("rotating ADCP velocities").rotate2(ds, "earth", inplace=False)
    except Exception as err:  # the rotation's failure on this file's attitude data
        raise IngestError(f"{path}: cannot rotate {coord_sys} velocities to earth "
                          f"({type(err).__name__}: {err})") from err
    notes.append(f"velocities rotated from {coord_sys} to earth coordinates with the "
                 "instrument's heading, pitch and roll")
    return ds


def _has_heading(ds: Any, suffix: str) -> bool:
    """Whether the plan has a usable orientation: finite headings the records call valid.

    Each record's configuration says whether its compass (heading) value is
    valid; DOLfYN keeps it as ``burst_config`` (``burst_config_avg``), JSON.
    """
    heading = f"heading{suffix}"
    if heading not in ds or f"orientmat{suffix}" not in ds:
        return False
    if not np.isfinite(ds[heading].values.astype(float)).any():
        return False
    try:
        config = json.loads(ds.attrs.get(f"burst_config{suffix}", "{}"))
    except (TypeError, ValueError):
        config = {}
    return bool(config.get("compass_valid", True))


def _profile(ds: Any, suffix: str, notes: list[str]) -> EarthProfile:
    """The plan's earth-frame profile, with bottom track matched to its ensembles."""
    time_ns = times_ns(ds[_dim("time", suffix)].values)
    vel_bt = _bottom_track(ds, time_ns, notes) if "vel_bt" in ds else None
    dist_bt = None
    if vel_bt is not None and "dist_bt" in ds:
        dist_bt = np.stack([_nearest(ds["time_bt"], ds["dist_bt"].values[beam], time_ns)
                            for beam in range(ds["dist_bt"].shape[0])])
        dist_bt = np.nan_to_num(dist_bt, nan=0.0)
    return EarthProfile(
        time_ns=time_ns,
        range_m=ds[_dim("range", suffix)].values.astype(float),
        vel=ds[f"vel{suffix}"].values[:3].astype(float),
        recorded=ds[f"cpt_good{suffix}"].values,
        vel_bt=vel_bt,
        dist_bt=dist_bt,
        beam_angle_deg=float(ds.attrs.get("beam_angle", 0.0)),
        cell_size_m=float(ds.attrs.get(f"cell_size{suffix}") or 0.0),
    )


def _bottom_track(ds: Any, time_ns: np.ndarray, notes: list[str]) -> np.ndarray:
    """Bottom-track east/north (2, ensembles): the nearest sample within BOTTOM_TRACK_GAP_S."""
    bt = ds["vel_bt"].values.astype(float)
    matched = np.stack([_nearest(ds["time_bt"], bt[i], time_ns) for i in range(2)])
    notes.append(f"bottom track: {len(ds['time_bt'])} samples, matched to "
                 f"{int(np.isfinite(matched[0]).sum())} of {len(time_ns)} ensembles")
    return matched


def _nearest(times: Any, values: np.ndarray, time_ns: np.ndarray) -> np.ndarray:
    """``values`` (at ``times``) at the nearest of ``time_ns`` no further than the gap; else NaN."""
    return nearest_within(times_ns(times.values), values, time_ns, int(BOTTOM_TRACK_GAP_S * 1e9))


def nearest_within(t_ns: np.ndarray, values: np.ndarray, at_ns: np.ndarray,
                   gap_ns: int) -> np.ndarray:
    """At each ``at_ns``, the value at the nearest ``t_ns`` (sorted) within ``gap_ns``; else NaN."""
    if not len(t_ns):
        return np.full(len(at_ns), np.nan)
    right = np.clip(np.searchsorted(t_ns, at_ns), 0, len(t_ns) - 1)
    left = np.clip(right - 1, 0, None)
    pick = np.where(np.abs(t_ns[left] - at_ns) <= np.abs(t_ns[right] - at_ns), left, right)
    return np.where(np.abs(t_ns[pick] - at_ns) <= gap_ns, values[pick].astype(float), np.nan)
