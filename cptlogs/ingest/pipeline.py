"""``ingest``: read inputs, merge their streams by time, project nav, write a mission."""

import logging
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from os import PathLike
from pathlib import Path

import numpy as np
import pandas as pd

from cptlogs.angles import rotate_clockwise, wrap360
from cptlogs.dataset.checks import check_mission
from cptlogs.dataset.meta import (
    ChemInfo,
    IngestRecord,
    InputRecord,
    Origin,
    OriginLike,
    Source,
    as_origin,
)
from cptlogs.dataset.mission import MISSION_OUTPUT, Mission, summary_line
from cptlogs.dataset.summary import SAMPLED
from cptlogs.errors import IngestError
from cptlogs.files.outputs import check_output
from cptlogs.geo import LocalFrame
from cptlogs.humanfmt import duration
from cptlogs.ingest.clean import CleanReport, clean_stream, shifted_times
from cptlogs.ingest.clock import check_distinct, check_overlap, input_offsets, shift_input
from cptlogs.ingest.formats import detect
from cptlogs.ingest.profile import (
    MISSION_KEYS,
    FlowSpec,
    Profile,
    ProfileLike,
    as_profile,
    mission_values,
    profile_tables,
    with_declination,
    with_reference,
)
from cptlogs.ingest.provenance import captured_warnings, input_record, new_notes, used_inputs
from cptlogs.ingest.source import InputData, Progress, Reader, RecordOrder
from cptlogs.rosdistro import check_ros_distro
from cptlogs.timefmt import NS_PER_S, iso_utc, to_utc_series

log = logging.getLogger(__name__)
FAR_APART_S = 60.0
"""A stream starting or ending this much later/earlier than the others gets a warning."""


@dataclass(frozen=True)
class InputReport:
    """What was read from one input: its format and, per stream, rows and time span (ns).

    ``columns`` are the dataset columns each stream got from this input; ``fields``
    the field mapping of the streams a profile named; ``order`` how its records lie in
    the file, when its reader says (:class:`~cptlogs.ingest.source.RecordOrder`);
    ``times`` the time of every row read, per stream (int64 ns, as in ``streams``).
    """

    path: Path
    format: str
    streams: dict[str, tuple[int, int, int]]
    columns: dict[str, tuple[str, ...]]
    fields: dict[str, dict[str, str]]
    order: RecordOrder | None = None
    times: dict[str, np.ndarray] = field(default_factory=dict)


@dataclass
class IngestResult:
    """The mission built and what the ingest did: inputs read, per-stream cleaning, notes."""

    mission: Mission
    path: Path | None
    streams: list[CleanReport]
    notes: list[str] = field(default_factory=list)
    inputs: list[InputReport] = field(default_factory=list)


def ingest(
    inputs: Path | str | Sequence[Path | str],
    output: Path | str | None,
    *,
    profile: ProfileLike | Sequence[ProfileLike] | None = None,
    origin: OriginLike | None = None,
    mission_id: str | None = None,
    time_offsets: Mapping[str | Path, float] | None = None,
    declination_deg: float | None = None,
    ros_distro: str | None = None,
    reference: str | None = None,
    allow_disjoint: bool = False,
    force: bool = False,
    strict: bool = False,
    progress: Progress | None = None,
) -> IngestResult:
    """Ingest ``inputs`` (MCAP files, CSV folders or files, ...) into a mission dataset.

    ``inputs`` is one path (``str`` or :class:`~pathlib.Path`) or a sequence of them.

    The mission is written atomically to ``output`` (never over an existing one
    unless ``force``); with ``output=None`` nothing is written.  ``profile`` is a
    :class:`Profile`, a TOML file's path, a shipped profile's name or a list of those
    (later ones win per stream; :func:`~cptlogs.ingest.profile.as_profile`).  ``origin``
    (an :class:`Origin`, ``(lat, lon)`` degrees or ``"LAT,LON"``) is used when the logs
    carry none; ``strict`` turns a damaged input into an error.
    ``time_offsets`` maps inputs (path or file name) to seconds added to all their
    times; ``declination_deg`` (east positive) replaces the profile's for nav and
    flow.  ``ros_distro`` names the ROS 2 distribution whose standard message types
    decode a bag that stores no definitions (``cptlogs.rosdistro``; default: the
    current LTS).  ``reference`` (``auto``, ``bottom-track``, ``gps``, ``none``) replaces
    the flow's velocity reference for ADCP files.  Inputs whose spans do not overlap are a
    :class:`~cptlogs.errors.DisjointInputsError` unless ``allow_disjoint``
    (``cptlogs.ingest.clock``).
    ``mission.json`` keeps what was done (``cptlogs.ingest.provenance``).
    """
    paths = as_input_paths(inputs)
    profile, origin = as_profile(profile), as_origin(origin)
    check_distinct(paths)
    if output is not None:
        check_output(output, MISSION_OUTPUT, force, inputs=paths)
    profile = with_reference(with_declination(profile, declination_deg), reference)
    if ros_distro is not None:
        profile = replace(profile, ros_distro=check_ros_distro(ros_distro))
    offsets = input_offsets(paths, time_offsets or {})
    readers = [detect(p) for p in paths]
    read = [_read(r, p, profile, progress, off)
            for r, p, off in zip(readers, paths, offsets, strict=True)]
    datas = [data for data, _ in read]
    reports = [_input_report(p, r.name, d, profile)
               for p, r, d in zip(paths, readers, datas, strict=True)]
    records = [input_record(p, r.name, d, datas, off, profile, logged)
               for p, r, (d, logged), off in zip(paths, readers, read, offsets, strict=True)]
    check_overlap([span for _, span in records if span is not None], allow_disjoint)
    result = assemble(datas, profile, origin=origin, mission_id=mission_id,
                      default_id=paths[0].stem, strict=strict,
                      inputs=tuple(record for record, _ in records))
    result.inputs = reports
    if output is not None:
        result.path = result.mission.write(output, force=force, checked=True)  # by assemble
    return result


def as_input_paths(inputs: object) -> list[Path]:
    """``inputs`` as a list of paths: one ``str``/``Path``, or a non-empty sequence of them.

    Raises :class:`IngestError` naming the argument for anything else.
    """
    if isinstance(inputs, str | PathLike):
        return [Path(inputs)]
    if not isinstance(inputs, Sequence) or not all(isinstance(p, str | PathLike) for p in inputs):
        raise IngestError(f"inputs {inputs!r}: expected a path (str or Path) or a list of paths")
    if not inputs:
        raise IngestError("no input given")
    return [Path(p) for p in inputs]


def _read(reader: Reader, path: Path, profile: Profile, progress: Progress | None,
          offset_s: float) -> tuple[InputData, list[str]]:
    """One input read, its times shifted, and the warnings its reader logged (printed
    already, so not among its notes)."""
    with captured_warnings() as logged:
        data = reader.read(path, profile, progress)
    shift_input(data, offset_s, path)
    return data, new_notes(data.notes, logged)


def assemble(datas: list[InputData], profile: Profile, *, origin: Origin | None,
             mission_id: str | None, default_id: str, strict: bool,
             inputs: tuple[InputRecord, ...] = ()) -> IngestResult:
    """Merge what the inputs read into one mission (nothing written).

    The mission id is ``mission_id``, else the logs' own, else ``default_id``;
    ``inputs`` are the inputs' provenance records, kept with the notes on the merge.
    """
    input_notes = [note for d in datas for note in d.notes]
    damaged = [p.file for d in datas for p in d.provenance if not p.complete]
    if damaged and strict:
        raise IngestError(f"{damaged[0]} is damaged or cut short, and strict reading refuses "
                          "damaged inputs", option="strict")
    _check_named_files(datas, profile)
    merge_notes: list[str] = []
    with captured_warnings() as logged:
        meta = _merge_metadata(datas, profile, merge_notes)
        tables, reports = _clean_streams(datas, profile)
        if "nav" in tables:
            _check_latlon(tables["nav"])
        lost = next((d.frame_lost for d in datas if d.frame_lost), None)
        frame = _frame(meta, origin, tables.get("nav"), merge_notes, lost)
        if "nav" in tables:
            tables["nav"] = _project_nav(tables["nav"], frame)
        merge_notes.extend(span_notes({k: (int(t["time_ns"].iloc[0]), int(t["time_ns"].iloc[-1]))
                                       for k, t in tables.items()}))
    cells = _merged_profile(datas, profile.flow)
    mission = Mission.build(
        mission_id or str(meta.get("mission_id", default_id)),
        **{name: _dataset_table(t) for name, t in tables.items()},
        flow_profile=None if cells is None else _dataset_table(cells),
        origin=Origin(frame.lat0, frame.lon0) if frame else None,
        chem_info=_chem_info(meta, profile),
        source=_source(meta, frame),
        provenance=tuple(p for d in datas for p in d.provenance),
        ingest=IngestRecord(profile_name=profile.name, profile=profile_tables(profile),
                            inputs=inputs,
                            notes=(*merge_notes, *new_notes(merge_notes, logged))),
    )
    problems = check_mission(mission)
    if problems:
        raise IngestError(f"the mission built from the inputs would not validate: "
                          f"{summary_line(problems)}")
    return IngestResult(mission=mission, path=None, streams=reports,
                        notes=input_notes + merge_notes)


def _clean_streams(datas: list[InputData], profile: Profile
                   ) -> tuple[dict[str, pd.DataFrame], list[CleanReport]]:
    """Each stream merged from the inputs, turned to true north and cleaned."""
    tables, reports = {}, []
    for spec in profile.specs():
        raw = _merged_stream(datas, spec.stream)
        if raw is not None:
            raw = _true_north(raw, getattr(spec, "declination_deg", 0.0))
            tables[spec.stream], report = clean_stream(spec.stream, raw, spec.time_offset_s,
                                                       spec.time_from())
            reports.append(report)
    if not tables:
        raise IngestError("no stream found in the inputs: they follow none of the default "
                          "layouts (docs/ingest.md); give a profile", option="profile")
    return tables, reports


def _input_report(path: Path, fmt: str, data: InputData, profile: Profile) -> InputReport:
    times = {name: t["time_ns"].to_numpy() for name, t in data.streams.items() if len(t)}
    spans = {name: (len(t), int(t.min()), int(t.max())) for name, t in times.items()}
    columns = {name: tuple(c for c in t.columns if c != "time_ns")
               for name, t in data.streams.items() if name in spans}
    fields = {s.stream: dict(s.fields) for s in profile.specs()
              if s.stream in spans and s.from_profile}
    return InputReport(path=path, format=fmt, streams=spans, columns=columns, fields=fields,
                       order=data.order, times=times)


def _true_north(raw: pd.DataFrame, declination_deg: float) -> pd.DataFrame:
    """Headings and velocities referred to magnetic north turned to true north."""
    if not declination_deg:
        return raw
    raw = raw.copy()
    if "heading_deg" in raw:
        raw["heading_deg"] = wrap360(raw["heading_deg"] + declination_deg)
    if "east_mps" in raw:
        raw["east_mps"], raw["north_mps"] = rotate_clockwise(raw["east_mps"], raw["north_mps"],
                                                             declination_deg)
    return raw


def _check_named_files(datas: list[InputData], profile: Profile) -> None:
    found = {s for d in datas for s in d.streams}
    for spec in profile.specs():
        if spec.from_profile and spec.file and not spec.topic and spec.stream not in found:
            raise IngestError(f"[{spec.stream}] file = {spec.file!r} matches no input; give it "
                              "on the command line (paths are relative to the profile)")


def _merged_stream(datas: list[InputData], stream: str) -> pd.DataFrame | None:
    """The stream from every input that has it (fallbacks only if no other has it).

    The inputs' tables are handed over (removed from ``datas``) to keep one copy.
    """
    parts = [d.streams.pop(stream) for d in used_inputs(datas, stream)]
    return pd.concat(parts, ignore_index=True) if parts else None


def _merged_profile(datas: list[InputData], spec: FlowSpec) -> pd.DataFrame | None:
    """The ADCP cells of every input that has them, on the flow's clock and north.

    The flow's ``time_offset_s`` and ``declination_deg`` apply, as to ``flow``;
    rows are sorted by time, then cell.
    """
    parts = [d.flow_profile for d in datas if d.flow_profile is not None and len(d.flow_profile)]
    if not parts:
        return None
    raw = _true_north(pd.concat(parts, ignore_index=True), spec.declination_deg)
    raw["time_ns"] = shifted_times(raw["time_ns"].to_numpy(), spec.time_offset_s,
                                   "flow_profile", "the ADCP ensembles")
    return raw.sort_values(["time_ns", "cell"], kind="stable").reset_index(drop=True)


def _merge_metadata(datas: list[InputData], profile: Profile, notes: list[str]) -> dict:
    """The ``[mission]`` values of the inputs' metadata and the profile, checked and typed.

    The profile's win (checked again: a ``Profile`` may be built in Python); an
    input's ``cpt`` keys that are not ``[mission]`` keys are ignored.
    """
    merged: dict[str, object] = {}
    for data in datas:
        where = f"{data.provenance[0].file} metadata" if data.provenance else "metadata"
        known = {k: v for k, v in data.metadata.items() if k in MISSION_KEYS}
        for key, value in mission_values(known, where, IngestError, text_ok=True).items():
            if key in merged and merged[key] != value:
                notes.append(f"metadata {key}: inputs disagree ({merged[key]} vs {value}); "
                             f"using {merged[key]}")
                continue
            merged.setdefault(key, value)
    merged.update(mission_values(profile.mission, f"profile {profile.name} [mission]"))
    return merged


def _frame(meta: dict, origin: Origin | None, nav: pd.DataFrame | None,
           notes: list[str], lost: str | None = None) -> LocalFrame | None:
    """The local frame: the logs' origin, else ``origin``, else the first fix.

    ``lost`` (why an input's own origin is unknown) forbids the first fix.
    """
    lat, lon = meta.get("origin_lat"), meta.get("origin_lon")
    if (lat is None) != (lon is None):
        raise IngestError("mission metadata gives only one of origin_lat and origin_lon")
    if lost and lat is None and origin is None:
        raise IngestError(f"{lost}; give the origin explicitly (the ingest origin, or "
                          "origin_lat and origin_lon in the profile's [mission] table)")
    if lat is not None and lon is not None:
        if origin and (origin.lat, origin.lon) != (lat, lon):
            notes.append(f"the given origin is ignored: the log's metadata defines origin "
                         f"{lat}, {lon}")
        return LocalFrame(lat, lon)
    if origin is not None:
        return LocalFrame(origin.lat, origin.lon)
    fixes = _fixes(nav)
    if fixes is not None and len(fixes):
        return LocalFrame(float(fixes["lat"].iloc[0]), float(fixes["lon"].iloc[0]))
    return None


def _fixes(nav: pd.DataFrame | None) -> pd.DataFrame | None:
    """The nav rows with both lat and lon, or None when the nav has no lat/lon columns."""
    if nav is None or not {"lat", "lon"} <= set(nav.columns):
        return None
    return nav.loc[nav["lat"].notna() & nav["lon"].notna()]


def _check_latlon(nav: pd.DataFrame) -> None:
    """An IngestError naming the first nav latitude or longitude out of range."""
    for column, limit in (("lat", 90.0), ("lon", 180.0)):
        if column not in nav:
            continue
        bad = np.abs(nav[column].to_numpy()) > limit
        if bad.any():
            row = int(np.argmax(bad))
            raise IngestError(f"nav: {column} = {float(nav[column].iloc[row])!r} at "
                              f"{iso_utc(int(nav['time_ns'].iloc[row]))} is outside "
                              f"[-{limit:g}, {limit:g}] degrees ({int(bad.sum())} rows); "
                              "check the [nav] field mapping and units")


def _project_nav(nav: pd.DataFrame, frame: LocalFrame | None) -> pd.DataFrame:
    """Nav with x/y and lat/lon filled from each other where the frame allows."""
    nav = nav.copy()
    if frame is not None:
        _fill(nav, ("x_m", "y_m"), ("lat", "lon"), frame.to_xy)
        _fill(nav, ("lat", "lon"), ("x_m", "y_m"), frame.to_latlon)
    if "x_m" not in nav:
        raise IngestError("nav has lat/lon but no origin could be set")
    return nav[nav["x_m"].notna() & nav["y_m"].notna()].reset_index(drop=True)


def _fill(nav: pd.DataFrame, targets: tuple[str, str], sources: tuple[str, str],
          transform: Callable) -> None:
    """Set ``targets`` from ``transform(*sources)`` in the rows where they are missing."""
    if not set(sources) <= set(nav.columns):
        return
    filled = [nav[name].to_numpy(dtype=float, copy=True) if name in nav
              else np.full(len(nav), np.nan) for name in targets]
    given = [nav[name].to_numpy() for name in sources]
    rows = (np.isnan(filled[0]) | np.isnan(filled[1])) & pd.notna(given[0]) & pd.notna(given[1])
    if rows.any():
        values = transform(given[0][rows], given[1][rows])
        for column, value in zip(filled, values, strict=True):
            column[rows] = value
    for name, column in zip(targets, filled, strict=True):
        nav[name] = column


def _dataset_table(raw: pd.DataFrame) -> pd.DataFrame:
    """``raw`` with ``time`` (UTC) first in place of ``time_ns``."""
    times = to_utc_series(raw["time_ns"].to_numpy()).array
    return pd.DataFrame({"time": times, **{c: raw[c].array for c in raw.columns
                                           if c != "time_ns"}}, index=raw.index)


def _chem_info(meta: dict, profile: Profile) -> ChemInfo:
    """Units, full scale and threshold from the profile's [chem], else the mission's, else defaults.

    A threshold above the full scale is an error naming where each came from.
    """
    spec, default = profile.chem, ChemInfo()
    full_scale, full_from = _first(("[chem]", spec.full_scale),
                                   ("mission metadata", meta.get("full_scale")),
                                   ("default", default.full_scale))
    threshold, threshold_from = _first(("[chem]", spec.threshold),
                                       ("mission metadata", meta.get("threshold")),
                                       ("default", default.threshold))
    if threshold > full_scale:
        raise IngestError(f"chem threshold {threshold:g} ({threshold_from}) is above full_scale "
                          f"{full_scale:g} ({full_from}); set both in the profile's [chem] "
                          "or the mission metadata")
    return ChemInfo(units=str(spec.units or meta.get("units") or default.units),
                    full_scale=full_scale, threshold=threshold)


def _first(*values: tuple[str, float | None]) -> tuple[float, str]:
    """The first value given and where it came from."""
    return next((float(v), where) for where, v in values if v is not None)


def _source(meta: dict, frame: LocalFrame | None) -> Source | None:
    lat, lon = meta.get("source_lat"), meta.get("source_lon")
    x, y = meta.get("source_x"), meta.get("source_y")
    if lat is not None and lon is not None:
        if frame is not None:
            sx, sy = frame.to_xy(lat, lon)
            x, y = float(sx), float(sy)
        return Source(lat=lat, lon=lon, x_m=x, y_m=y)
    if x is not None and y is not None:
        if frame is not None:
            slat, slon = frame.to_latlon(x, y)
            lat, lon = float(slat), float(slon)
        return Source(lat=lat, lon=lon, x_m=x, y_m=y)
    if any(v is not None for v in (lat, lon, x, y)):
        raise IngestError("mission metadata gives only part of the source: "
                          "give source_lat and source_lon, or source_x and source_y")
    return None


def span_notes(streams: Mapping[str, tuple[int, int]]) -> list[str]:
    """The overlap of the sampled streams, and warnings (logged) for one far from the
    others, given each stream's first and last time (ns since the epoch).

    The behaviour log is left out: it records changes, not samples, so its span
    says nothing about when the instruments were logging.
    """
    spans = {k: span for k, span in streams.items() if k in SAMPLED}
    if len(spans) < 2:
        return []
    start = max(s for s, _ in spans.values())
    end = min(e for _, e in spans.values())
    first, last = min(s for s, _ in spans.values()), max(e for _, e in spans.values())
    for name, (s, e) in spans.items():
        late, early = (s - first) / NS_PER_S, (last - e) / NS_PER_S
        if late > FAR_APART_S or early > FAR_APART_S:
            log.warning("%s starts %s after the first stream and ends %s before the last; "
                        "check the clocks (time_offset_s)", name, duration(late),
                        duration(early))
    if end > start:
        return [f"streams overlap for {duration((end - start) / NS_PER_S)}"]
    return ["streams do not overlap in time"]
