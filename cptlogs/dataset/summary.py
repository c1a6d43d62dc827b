"""``cptlogs info``: a mission's duration, rates, extents, gaps, chemical hits and how
ingest made it (inputs, time offsets, notes); and the short ``repr`` and notebook HTML of
a :class:`~cptlogs.dataset.Mission`."""

import html
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from cptlogs.dataset.meta import IngestRecord, InputRecord
from cptlogs.dataset.mission import Mission
from cptlogs.humanfmt import count, duration, number, offset_s, rate_hz
from cptlogs.timefmt import iso_utc

GAP_S = 5.0
"""A pause between two samples of a stream longer than this is reported as a gap."""
SAMPLED = ("nav", "flow", "chem")
"""Streams sampled at a rate; ``behavior`` is a log of events and has no gaps."""


@dataclass(frozen=True)
class StreamSummary:
    """One stream: rows, span (s since t0), median rate (Hz) and gaps longer than GAP_S."""

    name: str
    rows: int
    start_s: float
    end_s: float
    rate_hz: float | None
    gaps: int
    longest_gap_s: float


@dataclass(frozen=True)
class ProfileSummary:
    """The optional ADCP profile: times, cells, cell ranges (m) and the share of good cells."""

    times: int
    cells: int
    min_range_m: float
    max_range_m: float
    good_fraction: float
    used_fraction: float

    def to_text(self) -> str:
        """One line: ``profile    261 times x 132 cells, 2.27-133.27 m, 35 % good, 2 % used``."""
        return (f"{'profile':<10} {self.times} times x {self.cells} cells, "
                f"{self.min_range_m:.2f}-{self.max_range_m:.2f} m, "
                f"{100 * self.good_fraction:.0f} % good, {100 * self.used_fraction:.0f} % used")


@dataclass(frozen=True)
class MissionSummary:
    """What ``cptlogs info`` prints."""

    mission_id: str
    t0_utc: str
    duration_s: float
    streams: tuple[StreamSummary, ...]
    x_range_m: tuple[float, float] | None
    y_range_m: tuple[float, float] | None
    depth_range_m: tuple[float, float] | None
    flow_speed_range_mps: tuple[float, float] | None
    hits: int | None
    threshold: float
    units: str
    ignored: tuple[str, ...]
    has_origin: bool
    has_source: bool
    profile: ProfileSummary | None = None
    ingest: IngestRecord | None = None

    def to_text(self, provenance: bool = True) -> str:
        """A few aligned lines for a terminal (numbers and durations by ``humanfmt``);
        ``provenance`` adds what ingest did (:func:`ingest_lines`)."""
        lines = [f"mission    {self.mission_id}",
                 f"t0         {self.t0_utc}",
                 f"duration   {duration(self.duration_s)}"]
        for s in self.streams:
            span = _span_text(s.start_s, s.end_s)
            if s.name not in SAMPLED:
                lines.append(f"{s.name:<10} {count(s.rows, 'change')}, {span}")
                continue
            gaps = (f", {count(s.gaps, 'gap')} > {duration(GAP_S)} (longest "
                    f"{duration(s.longest_gap_s)})") if s.gaps else ""
            lines.append(f"{s.name:<10} {count(s.rows, 'row')}, {rate_hz(s.rate_hz)}, "
                         f"{span}{gaps}")
        for label, rng, unit in (("x", self.x_range_m, "m"), ("y", self.y_range_m, "m"),
                                 ("depth", self.depth_range_m, "m"),
                                 ("current", self.flow_speed_range_mps, "m/s")):
            if rng is not None:
                lines.append(f"{label:<10} {rng[0]:.2f} .. {rng[1]:.2f} {unit}")
        if self.profile is not None:
            lines.append(self.profile.to_text())
        if self.hits is not None:
            lines.append(f"hits       {count(self.hits, 'sample')} > {number(self.threshold)} "
                         f"{self.units}")
        lines.append(f"origin     {'yes' if self.has_origin else 'none (local x/y only)'}")
        lines.append(f"source     {'known' if self.has_source else 'unknown'}")
        if self.ignored:
            lines.append(f"ignored    {', '.join(self.ignored)}")
        if provenance and self.ingest is not None:
            lines += ingest_lines(self.ingest)
        return "\n".join(lines)


def _span_text(start_s: float, end_s: float) -> str:
    """``3 min 35 s from t0`` or ``3 min 35 s from t0 + 8.7 years``."""
    start = f" + {duration(start_s)}" if start_s else ""
    return f"{duration(end_s - start_s)} from t0{start}"


INDENT = " " * 11
"""Continuation lines of ``info`` start under the values."""
SHOWN_OPTIONS = ("time_offset_s", "declination_deg")
"""Profile options ``info`` names when they are not zero (the rest is in mission.json)."""


def profile_options(record: IngestRecord) -> list[str]:
    """The profile's non-zero :data:`SHOWN_OPTIONS`: ``[flow] declination_deg = -21.4``."""
    return [f"[{table}] {key} = {number(value, 15)}"
            for table, values in record.profile.items() for key, value in values.items()
            if key in SHOWN_OPTIONS and value]


def input_notes(entry: InputRecord) -> list[str]:
    """An input's notes without the input's own path in front of them."""
    prefix = f"{entry.path}: "
    return [n.removeprefix(prefix) for n in entry.notes]


def ingest_lines(record: IngestRecord) -> list[str]:
    """What ingest did, for ``info`` and the report: each input with its streams, offset
    and notes; the profile's offsets and declinations; the notes on the merge."""
    lines = []
    for entry in record.inputs:
        offset = f", time offset {offset_s(entry.time_offset_s)}" if entry.time_offset_s else ""
        lines.append(f"input      {entry.path} ({entry.format}){offset}")
        for name, stream in entry.streams.items():
            shift = f" (shifted {offset_s(stream.time_offset_s)})" if stream.time_offset_s else ""
            lines.append(f"{INDENT}{name}: {count(stream.rows, 'row')}, {stream.start_utc} .. "
                         f"{stream.end_utc}{shift}")
        lines += [f"{INDENT}note: {n}" for n in input_notes(entry)]
    options = profile_options(record)
    lines.append(f"ingest     profile {record.profile_name}"
                 + (f": {', '.join(options)}" if options else ""))
    lines += [f"merge      {n}" if i == 0 else f"{INDENT}{n}" for i, n in enumerate(record.notes)]
    return lines


def summarize(mission: Mission) -> MissionSummary:
    """The summary of ``mission``."""
    streams = tuple(_stream(mission, s) for s in mission.streams)
    nav, flow, chem = mission.nav, mission.flow, mission.chem
    meta = mission.meta
    return MissionSummary(
        mission_id=meta.mission_id,
        t0_utc=iso_utc(meta.t0_ns),
        duration_s=max(s.end_s for s in streams),
        streams=streams,
        x_range_m=_range(nav["x_m"]) if nav is not None else None,
        y_range_m=_range(nav["y_m"]) if nav is not None else None,
        depth_range_m=_range(nav["depth_m"]) if nav is not None else None,
        flow_speed_range_mps=_range(mission.flow_polar()["speed_mps"]) if flow is not None
        else None,
        hits=int((chem["value"] > meta.chem.threshold).sum()) if chem is not None else None,
        threshold=meta.chem.threshold,
        units=meta.chem.units,
        ignored=tuple(sorted({t for p in meta.provenance for t in p.ignored})),
        has_origin=meta.origin is not None,
        has_source=meta.source is not None,
        profile=profile_summary(mission),
        ingest=meta.ingest,
    )


def profile_summary(mission: Mission) -> ProfileSummary | None:
    """The summary of the mission's ``flow_profile`` table; None when it has none."""
    table = mission.flow_profile
    if table is None:
        return None
    return ProfileSummary(
        times=int(table["time"].nunique()), cells=int(table["cell"].nunique()),
        min_range_m=float(table["range_m"].min()), max_range_m=float(table["range_m"].max()),
        good_fraction=float(table["good"].mean()), used_fraction=float(table["used"].mean()),
    )


def _stream(mission: Mission, name: str) -> StreamSummary:
    t = mission.t_s(name)
    steps = np.diff(t) if name in SAMPLED else np.array([])
    long = steps[steps > GAP_S]
    return StreamSummary(
        name=name, rows=len(t), start_s=float(t[0]), end_s=float(t[-1]),
        rate_hz=mission.meta.streams[name].median_rate_hz,
        gaps=len(long), longest_gap_s=float(long.max()) if len(long) else 0.0,
    )


def _range(values: npt.ArrayLike) -> tuple[float, float] | None:
    finite = np.asarray(values, dtype=float)
    finite = finite[np.isfinite(finite)]
    return (float(finite.min()), float(finite.max())) if len(finite) else None


def _rate(s: StreamSummary) -> str:
    if s.name not in SAMPLED:
        return f"{s.rows} changes"
    return f"{s.rows} rows" + (f" at {rate_hz(s.rate_hz)}" if s.rate_hz else "")


def _where(mission: Mission) -> tuple[str, str]:
    """The origin and the true source as short text."""
    meta = mission.meta
    origin = "none" if meta.origin is None else f"{meta.origin.lat:.5f}, {meta.origin.lon:.5f}"
    src = meta.source
    if src is None:
        return origin, "unknown"
    if src.x_m is not None and src.y_m is not None:
        return origin, f"x {src.x_m:.2f} m, y {src.y_m:.2f} m"
    return origin, f"lat {src.lat:.5f}, lon {src.lon:.5f}"


def mission_repr(mission: Mission) -> str:
    """One line: id, duration, start, each stream's rows and rate, origin and source."""
    summary = summarize(mission)
    origin, source = _where(mission)
    streams = ", ".join(f"{s.name} {_rate(s)}" for s in summary.streams)
    return (f"<Mission {summary.mission_id!r}: {duration(summary.duration_s)} from "
            f"{summary.t0_utc}; {streams}; origin {origin}; source {source}>")


def mission_html(mission: Mission) -> str:
    """A small HTML table of :func:`mission_repr`'s facts with one row per stream."""
    summary = summarize(mission)
    origin, source = _where(mission)
    head = [("duration", duration(summary.duration_s)), ("t0", summary.t0_utc),
            ("origin", origin), ("source", source)]
    cells = "".join(f"<tr><th style='text-align:left'>{k}</th><td colspan='3'>{html.escape(v)}"
                    "</td></tr>" for k, v in head)
    rows = "".join(
        f"<tr><td>{s.name}</td><td>{_rate(s)}</td><td>{s.start_s:.1f}-{s.end_s:.1f} s</td>"
        f"<td>{s.gaps if s.name in SAMPLED else ''}</td></tr>" for s in summary.streams)
    return (f"<table><caption>Mission {html.escape(summary.mission_id)}</caption>{cells}"
            f"<tr><th>stream</th><th>samples</th><th>span</th><th>gaps &gt; {GAP_S:g} s</th>"
            f"</tr>{rows}</table>")
