"""The mission as a NetCDF-4 file following CF-1.10 (``featureType = "trajectory"``), via xarray.

Each stream keeps its own samples on its own dimension (``time`` for nav,
``flow_time``, ``chem_time``, ``behavior_time``), so every value is the dataset's
own, unresampled; times are int64 ``nanoseconds since 1970-01-01`` (UTC),
exact.  ``flow_profile`` becomes (``profile_time``, ``cell``) variables; a
declaration adds the group ``lcdps``: the ``lcdp`` dimension and the scalar
``declaration``.  Global
attributes carry everything in ``mission.json`` (``mission_*``).  The variables, their
names and standard names are listed in ``docs/export.md``; the global attribute
``cptlogs_writer = "cptlogs"`` is the stamp by which ``force`` knows the file.
"""

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from cptlogs import __version__
from cptlogs.angles import flow_direction_speed
from cptlogs.dataset.mission import Mission
from cptlogs.export.replayed import declaration_for, has_lcdps
from cptlogs.files.atomic import atomic_file
from cptlogs.files.outputs import GENERATOR, FileOutput
from cptlogs.imports import optional_module
from cptlogs.timefmt import series_ns

if TYPE_CHECKING:
    from cptlogs.replay.declare import Declaration

CONVENTIONS = "CF-1.10"
STAMP_ATTR = "cptlogs_writer"
"""The global attribute holding :data:`~cptlogs.files.outputs.GENERATOR`."""
TIME_UNITS = "nanoseconds since 1970-01-01"
"""CF time units (UTC, the CF default; xarray writes the reference time in this short form)."""
EXTRA = "export"
LCDP_GROUP = "lcdps"
"""The group holding the LCDPs and the declaration (not trajectory samples: not in the root)."""


def _netcdf4():
    return optional_module("netCDF4", "netCDF4", EXTRA, "the NetCDF export")


def _stamped(path: Path) -> bool:
    netcdf4 = _netcdf4()
    try:
        with netcdf4.Dataset(path) as nc:
            return getattr(nc, STAMP_ATTR, None) == GENERATOR
    except OSError:
        return False


NETCDF = FileOutput("a NetCDF file", _stamped)
"""A NetCDF output: recognised by its global attribute :data:`STAMP_ATTR`."""

# dataset column -> (variable, attributes), per stream; a nav column all null is left out
NAV = {
    "lat": ("lat", {"standard_name": "latitude", "units": "degrees_north",
                    "long_name": "latitude (WGS84)"}),
    "lon": ("lon", {"standard_name": "longitude", "units": "degrees_east",
                    "long_name": "longitude (WGS84)"}),
    "x_m": ("x", {"units": "m", "long_name": "metres east of the mission origin "
                  "(azimuthal equidistant, WGS84)"}),
    "y_m": ("y", {"units": "m", "long_name": "metres north of the mission origin "
                  "(azimuthal equidistant, WGS84)"}),
    "depth_m": ("depth", {"standard_name": "depth", "units": "m", "positive": "down",
                          "axis": "Z", "long_name": "depth below the surface"}),
    "altitude_m": ("altitude", {"standard_name": "height_above_sea_floor", "units": "m",
                                "long_name": "altitude above the bottom"}),
    "heading_deg": ("heading", {"standard_name": "platform_orientation", "units": "degree",
                                "long_name": "heading, clockwise from true north"}),
    "speed_mps": ("speed", {"units": "m s-1", "long_name": "vehicle speed as the log "
                            "reports it (through water or over ground)"}),
}
VELOCITY = {
    "east_mps": ("eastward_sea_water_velocity", "earth-frame water velocity toward east"),
    "north_mps": ("northward_sea_water_velocity", "earth-frame water velocity toward north"),
    "up_mps": ("upward_sea_water_velocity", "earth-frame water velocity up"),
}
FLAGS = {"good": "screened_out good", "used": "not_used used", "declared": "no yes"}
"""Boolean columns as byte flags (0, 1) and their CF ``flag_meanings``."""
PROFILE_FLAGS = {"good": "the cell passed every quality screen",
                 "used": "the cell is in this time's current (flow) sample"}
SUFFIX_UNITS = {"_s": "s", "_mps": "m s-1", "_deg": "degree", "_m": "m"}
"""Units of a replay column by its name's suffix (``docs/algorithm.md``)."""


def _time(name: str, t_ns: np.ndarray, what: str) -> tuple[dict, dict]:
    """A time variable (values, attributes) and its encoding: exact int64 nanoseconds."""
    attrs = {"standard_name": "time", "long_name": f"time of {what} (UTC)", "axis": "T"}
    values = np.asarray(t_ns, dtype=np.int64).astype("datetime64[ns]")
    encoding = {"units": TIME_UNITS, "calendar": "proleptic_gregorian", "dtype": "int64",
                "_FillValue": None}
    return {name: ((name,), values, attrs)}, {name: encoding}


def _flag(values: Any, name: str) -> tuple[np.ndarray, dict]:
    attrs = {"flag_values": np.array([0, 1], dtype=np.int8), "flag_meanings": FLAGS[name]}
    return np.asarray(values, dtype=np.int8), attrs


def _nav(mission: Mission) -> tuple[dict, dict]:
    nav = mission.table("nav")
    variables, encoding = _time("time", series_ns(nav["time"]), "the nav fix")
    coords = "time lat lon" if nav["lat"].notna().any() else "time"
    for column, (name, attrs) in NAV.items():
        if nav[column].notna().any():
            extra = {} if name in ("lat", "lon") else {"coordinates": coords}
            variables[name] = (("time",), nav[column].to_numpy(float), {**attrs, **extra})
    return variables, encoding


def _flow(mission: Mission) -> tuple[dict, dict]:
    flow = mission.table("flow")
    variables, encoding = _time("flow_time", series_ns(flow["time"]), "the current sample")
    for column, name in (("east_mps", "current_east"), ("north_mps", "current_north")):
        standard, long_name = VELOCITY[column]
        variables[name] = (("flow_time",), flow[column].to_numpy(float),
                           {"standard_name": standard, "units": "m s-1",
                            "long_name": f"{long_name} at the vehicle"})
    direction, speed = flow_direction_speed(flow["east_mps"], flow["north_mps"])
    variables["current_speed"] = (("flow_time",), speed, {
        "standard_name": "sea_water_speed", "units": "m s-1",
        "long_name": "water speed at the vehicle, hypot(current_east, current_north)"})
    variables["current_to_direction"] = (("flow_time",), direction, {
        "standard_name": "sea_water_velocity_to_direction", "units": "degree",
        "long_name": "direction the water flows toward, clockwise from true north"})
    return variables, encoding


def _chem(mission: Mission) -> tuple[dict, dict]:
    chem, info = mission.table("chem"), mission.meta.chem
    variables, encoding = _time("chem_time", series_ns(chem["time"]), "the chemical sample")
    variables["chem"] = (("chem_time",), chem["value"].to_numpy(float), {
        "units": info.units, "long_name": "chemical sensor (fluorometer) output",
        "hit_threshold": info.threshold, "full_scale": info.full_scale,
        "comment": f"a hit is a value above hit_threshold ({info.threshold:g} {info.units})"})
    return variables, encoding


def _behavior(mission: Mission) -> tuple[dict, dict]:
    behavior = mission.table("behavior")
    variables, encoding = _time("behavior_time", series_ns(behavior["time"]),
                                "the behaviour change")
    variables["behavior"] = (("behavior_time",), behavior["mode"].to_numpy(dtype=str).astype(
        object), {"long_name": "behaviour that starts at behavior_time and lasts until the "
                  "next one"})
    return variables, encoding


def _profile(table: pd.DataFrame) -> tuple[dict, dict]:
    t_ns, row = np.unique(series_ns(table["time"]), return_inverse=True)
    cells = np.arange(1, int(table["cell"].max()) + 1, dtype=np.int32)
    col = table["cell"].to_numpy(int) - 1
    variables, encoding = _time("profile_time", t_ns, "the ADCP ensemble")
    variables["cell"] = (("cell",), cells, {"long_name": "ADCP depth cell, 1 nearest the "
                                            "transducer"})
    dims = ("profile_time", "cell")

    def grid(column: str, fill: Any, dtype: Any) -> np.ndarray:
        out = np.full((len(t_ns), len(cells)), fill, dtype=dtype)
        out[row, col] = table[column].to_numpy(dtype)
        return out

    variables["profile_range"] = (dims, grid("range_m", np.nan, float), {
        "units": "m", "long_name": "distance from the transducer to the cell centre along "
        "the instrument axis"})
    for column, (standard, long_name) in VELOCITY.items():
        variables[f"profile_{column.removesuffix('_mps')}"] = (dims, grid(column, np.nan, float),
                                                               {"standard_name": standard,
                                                                "units": "m s-1",
                                                                "long_name": long_name})
    for column in ("good", "used"):
        values, attrs = _flag(grid(column, -1, np.int8), column)
        encoding[f"profile_{column}"] = {"_FillValue": np.int8(-1)}
        variables[f"profile_{column}"] = (dims, values, {**attrs, "long_name": PROFILE_FLAGS[
            column]})
    return variables, encoding


def _column_attrs(name: str) -> dict[str, Any]:
    if name == "lat":
        return {"units": "degrees_north"}
    if name == "lon":
        return {"units": "degrees_east"}
    unit = next((u for s, u in SUFFIX_UNITS.items() if name.endswith(s)), None)
    return {} if unit is None else {"units": unit}


def _lcdps(mission: Mission, declaration: "Declaration") -> tuple[dict, dict]:
    variables, encoding = _lcdp_table(mission, declaration) if has_lcdps(declaration) \
        else ({}, {})
    doc = {k: v for k, v in declaration.to_json().items()
           if v is not None and k not in ("params", "method")}
    attrs = {**_flag([0], "declared")[1],
             "long_name": f"the first {declaration.method.name} declaration",
             "method": declaration.method.name,
             **{k: v for k, v in doc.items() if not isinstance(v, bool)},
             **{f"param_{k}": v for k, v in declaration.params_json().items() if v is not None}}
    variables["declaration"] = ((), np.int8(declaration.declared), attrs)
    return variables, encoding


def _lcdp_table(mission: Mission, declaration: "Declaration") -> tuple[dict, dict]:
    """The ``lcdp`` dimension: one entry per LCDP with its evaluation (times exact, from
    the table's int64 ns columns; ``box_members`` as a (lcdp, member) grid)."""
    table = declaration.lcdps
    variables: dict[str, Any] = {}
    encoding: dict[str, Any] = {}
    for column, what in (("t_last", "the last hit (LCDP)"), ("t_eval", "the evaluation")):
        offset = table[f"{column}_ns"].to_numpy(np.int64)
        name = f"lcdp_{column}"
        var, enc = _time(name, np.int64(mission.meta.t0_ns) + offset, what)
        variables[name] = (("lcdp",), *var[name][1:])
        encoding |= enc
    variables["lcdp"] = (("lcdp",), np.arange(1, len(table) + 1, dtype=np.int32),
                         {"long_name": "LCDP number, in time order"})
    skipped = {"t_last_s", "t_eval_s", "t_last_ns", "t_eval_ns"}
    for column in table.columns:
        if column in skipped:
            continue
        if column == "declared":
            values, attrs = _flag(table[column].to_numpy(bool), column)
            variables["lcdp_declared"] = (("lcdp",), values,
                                          {**attrs, "long_name": "this evaluation declared"})
        elif column == "box_members":
            variables["lcdp_box_members"] = _members(table[column])
        else:
            units = {"units": mission.meta.chem.units} if column == "value" else {}
            variables[f"lcdp_{column}"] = (("lcdp",), table[column].to_numpy(float),
                                           {**_column_attrs(column), **units,
                                            "long_name": f"LCDP {column} (docs/algorithm.md)"})
    return variables, encoding


def _members(column: pd.Series) -> tuple:
    """The SIZ box's LCDPs of each evaluation: LCDP numbers (1-based), -1 past the last."""
    width = max((len(m) for m in column), default=0)
    grid = np.full((len(column), width), -1, dtype=np.int32)
    for i, members in enumerate(column):
        grid[i, :len(members)] = np.asarray(members, dtype=np.int32) + 1
    return (("lcdp", "box_member"), grid,
            {"long_name": "LCDP numbers of the SIZ box of this evaluation",
             "comment": "-1 past the box's last member"})


def _attr_value(value: Any) -> Any:
    """A global attribute value: text and numbers as they are, anything else as JSON."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, str | int | float):
        return value
    return json.dumps(value, allow_nan=False)


def global_attributes(mission: Mission) -> dict[str, Any]:
    """CF/ACDD global attributes and every key of ``mission.json`` as ``mission_KEY``
    (an object's scalar members as ``mission_KEY_MEMBER``; lists and nested objects as
    JSON text; null values left out)."""
    meta = mission.meta
    sources = "; ".join(f"{p.format} {p.file}" for p in meta.provenance)
    attrs = {"Conventions": CONVENTIONS, "featureType": "trajectory",
             "title": f"cptlogs mission {meta.mission_id}", "id": meta.mission_id,
             "source": f"cptlogs mission dataset from {sources}" if sources
             else "cptlogs mission dataset (no input file: simulated or built)",
             "history": f"{meta.created_by}: mission dataset; cptlogs {__version__}: export",
             "references": "docs/dataset.md and docs/export.md of cptlogs",
             STAMP_ATTR: GENERATOR}
    for key, value in meta.to_json().items():
        name = key if key.startswith("mission_") else f"mission_{key}"
        if isinstance(value, dict) and all(isinstance(v, str | int | float | None)
                                           for v in value.values()):
            attrs |= {f"{name}_{k}": _attr_value(v) for k, v in value.items() if v is not None}
        elif value is not None:
            attrs[name] = _attr_value(value)
    starts = [info.start_utc for info in meta.streams.values()]
    ends = [info.end_utc for info in meta.streams.values()]
    attrs |= {"time_coverage_start": min(starts), "time_coverage_end": max(ends)}
    return attrs


def _xarray():
    return optional_module("xarray", "xarray", EXTRA, "the NetCDF export")


def _fill_nan(ds, encoding: dict) -> dict:
    """``encoding`` with NaN as the fill value of every float variable not given one."""
    for name, var in ds.variables.items():
        if var.dtype.kind == "f":
            encoding.setdefault(name, {"_FillValue": np.nan})
    return encoding


def lcdp_dataset(mission: Mission, declaration: "Declaration"):
    """The ``lcdps`` group (an ``xarray.Dataset``) of ``declaration`` and its encoding."""
    xr = _xarray()
    variables, encoding = _lcdps(mission, declaration)
    ds = xr.Dataset({k: xr.Variable(*v) for k, v in variables.items()},
                    attrs={"title": f"LCDPs and SIZ_M declaration of {mission.meta.mission_id}"})
    return ds, _fill_nan(ds, encoding)


def netcdf_dataset(mission: Mission):
    """The root ``xarray.Dataset`` of ``mission`` (its streams) and its encoding."""
    xr = _xarray()
    parts = {"nav": _nav, "flow": _flow, "chem": _chem, "behavior": _behavior}
    variables: dict[str, Any] = {}
    encoding: dict[str, Any] = {}
    for stream in mission.streams:
        var, enc = parts[stream](mission)
        variables |= var
        encoding |= enc
    if mission.flow_profile is not None and len(mission.flow_profile):
        var, enc = _profile(mission.flow_profile)
        variables |= var
        encoding |= enc
    variables["trajectory"] = ((), mission.meta.mission_id, {
        "cf_role": "trajectory_id", "long_name": "mission id"})
    ds = xr.Dataset({k: xr.Variable(*v) for k, v in variables.items()},
                    attrs=global_attributes(mission))
    return ds, _fill_nan(ds, encoding)


def write_netcdf(mission: Mission, path: Path | str,
                 declaration: "Declaration | None" = None, force: bool = False) -> Path:
    """Write ``mission`` (and ``declaration``, by default its default replay: LCDPs and
    the declaration) as CF-1.10 NetCDF-4 to ``path``, atomically; an existing file is
    replaced only with ``force`` and only when cptlogs wrote it."""
    path = Path(path)
    _netcdf4()
    declaration = declaration_for(mission, declaration)
    ds, encoding = netcdf_dataset(mission)
    with atomic_file(path, force=force, kind=NETCDF) as tmp:
        ds.to_netcdf(tmp, engine="netcdf4", format="NETCDF4", encoding=encoding)
        if declaration is not None:
            group, group_encoding = lcdp_dataset(mission, declaration)
            group.to_netcdf(tmp, mode="a", group=LCDP_GROUP, engine="netcdf4",
                            encoding=group_encoding)
    return path

