"""The content rules of a mission dataset: what ``validate`` lists and every reader checks first.

:func:`check_mission` looks at an opened mission (its tables and ``mission.json``
records) and returns every problem found, one line each; it never raises on
what a file may hold. It is cheap (vectorised, one pass per column) because
``Mission.open`` runs it before any command uses a dataset.  It reads each table in
its Arrow form (:meth:`Mission.arrow`: the form of its file), so it needs no pandas.
"""

from typing import TYPE_CHECKING

import numpy as np
import pyarrow as pa

from cptlogs.dataset.meta import InputStream, StreamInfo
from cptlogs.dataset.schema import PROFILE, column_array, columns
from cptlogs.errors import CptlogsError
from cptlogs.flowref import REFERENCES
from cptlogs.geo import LocalFrame
from cptlogs.timefmt import PLAUSIBLE_RANGE, iso_utc, parse_iso_ns, plausible

if TYPE_CHECKING:
    from cptlogs.dataset.mission import Mission

POSITION_TOLERANCE_M = 0.01
"""How far stored x/y may be from the projection of stored lat/lon."""


def check_mission(mission: "Mission") -> list[str]:
    """Content problems of an opened mission: rows, times, values, metadata, consistency."""
    problems: list[str] = []
    starts = []
    tables = {stream: mission.arrow(stream) for stream in mission.streams}
    for stream, table in tables.items():
        found, start = _check_stream(mission, stream, table)
        problems += found
        if start is not None:
            starts.append(start)
    if starts and min(starts) != mission.meta.t0_ns:
        problems.append("t0_utc is not the earliest sample of any stream")
    profile = mission.arrow(PROFILE)
    if profile is not None:
        problems += _check_profile(profile)
    frame, found = _frame(mission)
    problems += found
    nav = tables.get("nav")
    if nav is not None and nav.num_rows:
        problems += _check_nav(nav, frame)
    problems += _check_chem_info(mission)
    problems += _check_source(mission, frame)
    problems += _check_ingest(mission, {*tables, *([PROFILE] if profile is not None else [])})
    return problems


def _check_stream(mission: "Mission", stream: str,
                  table: pa.Table) -> tuple[list[str], int | None]:
    """Problems of one table, and its earliest time when its times are readable."""
    if table.num_rows == 0:
        return [f"{stream}: the table has 0 rows (a stream that is present has at least one)"], None
    problems = _check_values(stream, table)
    if stream == "flow":
        problems += _check_references(table)
    found, t = _check_times(stream, table)
    if t is None:
        return [*problems, *found], None
    in_order = not np.any(np.diff(t) < 0)
    if in_order and StreamInfo.of(t) != mission.meta.streams[stream]:
        found.append(f"{stream}: mission.json streams entry does not match the table")
    return [*problems, *found], int(t.min())


def _check_references(table: pa.Table) -> list[str]:
    """``flow.reference`` holds null or one of :data:`REFERENCES`."""
    values = {v for v in table.column("reference").to_pylist() if v is not None}
    bad = sorted(values - set(REFERENCES))
    return [f"flow: reference values {bad} are not one of {list(REFERENCES)}"] if bad else []


def _check_times(name: str, table: pa.Table) -> tuple[list[str], np.ndarray | None]:
    """Problems of a table's times (nulls, implausible, out of order) and the times in ns.

    The times are None when they have nulls.
    """
    if table.column("time").null_count:
        return [f"{name}: time has nulls"], None
    t = column_array(table, "time")
    first, last = int(t.min()), int(t.max())
    problems = []
    if not (plausible(first) and plausible(last)):
        problems.append(f"{name}: times {iso_utc(first)} to {iso_utc(last)} are not all "
                        f"within {PLAUSIBLE_RANGE}")
    if np.any(np.diff(t) < 0):
        problems.append(f"{name}: times are not in order")
    return problems, t


def _check_profile(table: pa.Table) -> list[str]:
    """The optional ADCP profile: rows, values and times as for a stream; cells from 1."""
    if table.num_rows == 0:
        return [f"{PROFILE}: the table has 0 rows (an absent profile has no file)"]
    problems = _check_values(PROFILE, table) + _check_times(PROFILE, table)[0]
    if (column_array(table, "cell") < 1).any():
        problems.append(f"{PROFILE}: cell numbers start at 1")
    return problems


def _check_values(stream: str, table: pa.Table) -> list[str]:
    """Required columns complete and finite; optional float columns null or finite."""
    problems = []
    for spec in columns(stream):
        if spec.name == "time":
            continue
        if not pa.types.is_floating(spec.type) and spec.nullable:
            continue
        if not pa.types.is_floating(spec.type):
            bad = table.column(spec.name).null_count
        elif spec.nullable:
            bad = int(np.isinf(column_array(table, spec.name)).sum())
        else:
            bad = int((~np.isfinite(column_array(table, spec.name))).sum())
        if not bad:
            continue
        if spec.nullable:
            problems.append(f"{stream}: {spec.name} has {bad} infinite values "
                            "(an unknown value is null)")
        else:
            problems.append(f"{stream}: required column {spec.name!r} has {bad} null or "
                            "non-finite values")
    return problems


def _frame(mission: "Mission") -> tuple[LocalFrame | None, list[str]]:
    origin = mission.meta.origin
    if origin is None:
        return None, []
    try:
        return LocalFrame(origin.lat, origin.lon), []
    except CptlogsError as err:
        return None, [f"origin: {err}"]


def _check_nav(table: pa.Table, frame: LocalFrame | None) -> list[str]:
    problems = []
    nav = {name: column_array(table, name)
           for name in ("x_m", "y_m", "lat", "lon", "heading_deg")}
    heading = nav["heading_deg"][~np.isnan(nav["heading_deg"])]
    if ((heading < 0) | (heading >= 360)).any():
        problems.append("nav: heading_deg outside [0, 360)")
    if (np.abs(nav["lat"]) > 90).any() or (np.abs(nav["lon"]) > 180).any():
        problems.append("nav: lat/lon outside [-90, 90] / [-180, 180]")
        return problems
    both = (np.isfinite(nav["lat"]) & np.isfinite(nav["lon"]) & np.isfinite(nav["x_m"])
            & np.isfinite(nav["y_m"]))
    if both.any() and frame is None:
        problems.append("nav has lat/lon but mission.json has no valid origin")
    elif frame is not None and both.any():
        x, y = frame.to_xy(nav["lat"][both], nav["lon"][both])
        worst = float(np.max(np.hypot(x - nav["x_m"][both], y - nav["y_m"][both])))
        if not worst <= POSITION_TOLERANCE_M:
            problems.append(f"nav: x_m/y_m differ from the projected lat/lon by up to "
                            f"{worst:.3f} m")
    return problems


def _check_chem_info(mission: "Mission") -> list[str]:
    chem = mission.meta.chem
    if not np.isfinite(chem.full_scale) or chem.full_scale <= 0:
        return [f"chem: full_scale {chem.full_scale} must be a finite number above 0"]
    if not 0 < chem.threshold <= chem.full_scale:
        return [f"chem: threshold {chem.threshold} must be in (0, full_scale "
                f"{chem.full_scale}]"]
    return []


def _check_source(mission: "Mission", frame: LocalFrame | None) -> list[str]:
    source = mission.meta.source
    if source is None:
        return []
    given = {k: v for k, v in vars(source).items() if v is not None}
    if not np.isfinite(list(given.values())).all():
        return [f"source: values must be finite, got {given}"]
    if source.lat is not None and not -90 <= source.lat <= 90:
        return [f"source: lat {source.lat} outside [-90, 90]"]
    if source.lon is not None and not -180 <= source.lon <= 180:
        return [f"source: lon {source.lon} outside [-180, 180]"]
    if (source.x_m is None or source.y_m is None) and (source.lat is None or source.lon is None):
        return ["source: neither x_m/y_m nor lat/lon given"]
    if (source.x_m is None or source.y_m is None or source.lat is None or source.lon is None
            or frame is None):
        return []
    x, y = frame.to_xy(source.lat, source.lon)
    if not np.hypot(x - source.x_m, y - source.y_m) <= POSITION_TOLERANCE_M:
        return ["source: x_m/y_m do not match lat/lon in the mission's frame"]
    return []


def _check_ingest(mission: "Mission", present: set[str]) -> list[str]:
    """The ingest record: finite offsets and profile numbers, each input's streams present
    in the mission (its tables ``present``) with rows and a plausible, ordered span."""
    record = mission.meta.ingest
    if record is None:
        return []
    problems = [f"ingest.profile.{table}.{key}: {value!r} is not finite"
                for table, values in record.profile.items() for key, value in values.items()
                if isinstance(value, float) and not np.isfinite(value)]
    for n, entry in enumerate(record.inputs):
        where = f"ingest.inputs[{n}] ({entry.path})"
        if not np.isfinite(entry.time_offset_s):
            problems.append(f"{where}: time_offset_s {entry.time_offset_s!r} is not finite")
        for name, stream in entry.streams.items():
            if name not in present:
                problems.append(f"{where}: gave {name}, which the mission does not have")
            problems += _check_input_stream(f"{where} {name}", stream)
    return problems


def _check_input_stream(where: str, stream: InputStream) -> list[str]:
    """One stream of one input: rows, a finite offset, a plausible span in order."""
    problems = []
    if stream.rows < 1:
        problems.append(f"{where}: rows must be at least 1, got {stream.rows}")
    if not np.isfinite(stream.time_offset_s):
        problems.append(f"{where}: time_offset_s {stream.time_offset_s!r} is not finite")
    try:
        start = parse_iso_ns(stream.start_utc, f"{where} start_utc")
        end = parse_iso_ns(stream.end_utc, f"{where} end_utc")
    except CptlogsError as err:
        return [*problems, str(err)]
    if not (plausible(start) and plausible(end)):
        problems.append(f"{where}: span {stream.start_utc} .. {stream.end_utc} is not within "
                        f"{PLAUSIBLE_RANGE}")
    elif end < start:
        problems.append(f"{where}: end_utc {stream.end_utc} is before start_utc "
                        f"{stream.start_utc}")
    return problems
