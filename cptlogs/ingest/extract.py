"""Turn decoded records into a raw stream table in dataset units and conventions.

Shared by every reader that decodes records into an Arrow table (MCAP JSON,
ROS 2, CSV): the profile's field paths are looked up, angles converted to
compass degrees, flow directions to east/north components, chem to volts.
"""

import numpy as np
import pandas as pd
import pyarrow as pa

from cptlogs.angles import flow_components, heading_from_quaternion, to_compass_deg
from cptlogs.errors import IngestError
from cptlogs.flowref import REFERENCES
from cptlogs.ingest.fields import first_keys, has_field, numbers, texts, times_ns
from cptlogs.ingest.profile import ChemSpec, FlowSpec, NavSpec, StreamSpec

ROLE_COLUMNS = {
    "lat": "lat", "lon": "lon", "x": "x_m", "y": "y_m", "depth": "depth_m",
    "altitude": "altitude_m", "speed": "speed_mps",
}


def extract_stream(
    spec: StreamSpec,
    table: pa.Table,
    where: str,
    clock_ns: dict[str, np.ndarray] | None = None,
    default_time: str = "log_time",
) -> pd.DataFrame:
    """The raw stream of ``spec`` from decoded ``table`` (one row per record).

    ``clock_ns`` holds the reader's own per-record clocks (``log_time``,
    ``publish_time``); ``default_time`` is used when the spec names no time.
    """
    out = {"time_ns": row_times_ns(spec, table, where, clock_ns, default_time)}
    if isinstance(spec, NavSpec):
        out.update(_nav(spec, table, where))
    elif isinstance(spec, FlowSpec):
        out.update(_flow(spec, table, where))
    elif isinstance(spec, ChemSpec):
        out["value"] = _num(spec, table, "value", where) * spec.scale + spec.offset
    else:
        out["mode"] = texts(table, _path(spec, "mode", table, where), where)
    return pd.DataFrame(out)


def row_times_ns(spec: StreamSpec, table: pa.Table, where: str,
                 clock_ns: dict[str, np.ndarray] | None = None,
                 default_time: str = "log_time") -> np.ndarray:
    """The ``time_ns`` column :func:`extract_stream` gives (int64 ns since the epoch),
    alone: only the time field of ``table`` is read."""
    name = spec.time or default_time
    clock_ns = clock_ns or {}
    if name in ("log_time", "publish_time"):
        if name not in clock_ns:
            raise IngestError(f"{where}: time = {name!r} exists only in MCAP files; "
                              "name the time field or column instead")
        return clock_ns[name]
    return times_ns(table, name, spec.time_scale_ns(), f"{where} time")


def _path(spec: StreamSpec, role: str, table: pa.Table, where: str) -> str:
    path = spec.fields.get(role)
    if path is None or (role not in spec.required and not has_field(table, path)):
        raise IngestError(f"{where}: no field for {role!r}")
    return path


def _present(spec: StreamSpec, role: str, table: pa.Table) -> bool:
    path = spec.fields.get(role)
    return path is not None and (role in spec.required or has_field(table, path))


def _num(spec: StreamSpec, table: pa.Table, role: str, where: str) -> np.ndarray:
    return numbers(table, spec.fields.get(role, role), where)


def _nav(spec: NavSpec, table: pa.Table, where: str) -> dict[str, np.ndarray]:
    have = {role for role in spec.fields if _present(spec, role, table)}
    if not ({"lat", "lon"} <= have or {"x", "y"} <= have):
        raise _missing(spec, table, where, "lat and lon, or x and y")
    cols = {ROLE_COLUMNS[r]: _num(spec, table, r, where) for r in sorted(have) if r != "heading"}
    if "heading" in have:
        raw = _num(spec, table, "heading", where)
        cols["heading_deg"] = to_compass_deg(raw, spec.heading_units, spec.heading_ref)
    elif spec.heading_quaternion:
        q = [numbers(table, f"{spec.heading_quaternion}.{c}", where) for c in "xyzw"]
        cols["heading_deg"] = heading_from_quaternion(*q)
    return cols


def _flow(spec: FlowSpec, table: pa.Table, where: str) -> dict[str, np.ndarray]:
    cols = _velocity(spec, table, where)
    if _present(spec, "velocity_reference", table):
        cols["reference"] = _references(spec, table, where)
    return cols


def _velocity(spec: FlowSpec, table: pa.Table, where: str) -> dict[str, np.ndarray]:
    if _present(spec, "east", table) and _present(spec, "north", table):
        return {"east_mps": _num(spec, table, "east", where),
                "north_mps": _num(spec, table, "north", where)}
    if _present(spec, "direction", table) and _present(spec, "speed", table):
        direction = to_compass_deg(_num(spec, table, "direction", where),
                                   spec.direction_units, spec.direction_ref)
        east, north = flow_components(direction, _num(spec, table, "speed", where),
                                      spec.direction_sense)
        return {"east_mps": east, "north_mps": north}
    raise _missing(spec, table, where, "east and north, or direction and speed")


def _references(spec: FlowSpec, table: pa.Table, where: str) -> np.ndarray:
    """The per-row velocity references, each null (also for empty text, as a CSV
    cell writes it) or one of :data:`REFERENCES`."""
    values = texts(table, _path(spec, "velocity_reference", table, where), where)
    values[values == ""] = None
    bad = sorted({v for v in values if v is not None} - set(REFERENCES))
    if bad:
        raise IngestError(f"{where}: velocity_reference values {bad[:3]} are not one of "
                          f"{list(REFERENCES)}")
    return values


def _missing(spec: StreamSpec, table: pa.Table, where: str, wanted: str) -> IngestError:
    names = {r: spec.fields[r] for r in spec.fields}
    return IngestError(f"{where}: needs fields for {wanted} (mapped as {names}); "
                       f"the first message has keys {first_keys(table)}")
