"""The tables of a mission dataset (format version 1): columns, types and units.

This module is the machine-readable half of ``docs/dataset.md``; the two change
together, and only with the format version.
"""

from dataclasses import dataclass

import pyarrow as pa

FORMAT = "cptlogs.mission/1"
TIME_TYPE = pa.timestamp("ns", tz="UTC")


@dataclass(frozen=True)
class ColumnSpec:
    """One column: its Arrow type, whether it may hold nulls, and its unit."""

    name: str
    type: pa.DataType
    nullable: bool
    unit: str


def _time() -> ColumnSpec:
    return ColumnSpec("time", TIME_TYPE, False, "UTC, nanoseconds")


TABLES: dict[str, tuple[ColumnSpec, ...]] = {
    "nav": (
        _time(),
        ColumnSpec("x_m", pa.float64(), False, "metres east of the origin"),
        ColumnSpec("y_m", pa.float64(), False, "metres north of the origin"),
        ColumnSpec("lat", pa.float64(), True, "degrees WGS84"),
        ColumnSpec("lon", pa.float64(), True, "degrees WGS84"),
        ColumnSpec("depth_m", pa.float64(), True, "metres below the surface"),
        ColumnSpec("altitude_m", pa.float64(), True, "metres above the bottom"),
        ColumnSpec("heading_deg", pa.float64(), True, "degrees clockwise from north, [0, 360)"),
        ColumnSpec("speed_mps", pa.float64(), True, "metres per second"),
    ),
    "flow": (
        _time(),
        ColumnSpec("east_mps", pa.float64(), False, "earth-frame water velocity east, m/s"),
        ColumnSpec("north_mps", pa.float64(), False, "earth-frame water velocity north, m/s"),
    ),
    "chem": (
        _time(),
        ColumnSpec("value", pa.float64(), False, "sensor output in chem.units (default volts)"),
    ),
    "behavior": (
        _time(),
        ColumnSpec("mode", pa.string(), False, "the vehicle's own behaviour name"),
    ),
}

STREAMS: tuple[str, ...] = tuple(TABLES)

PROFILE = "flow_profile"
"""The optional per-cell ADCP table: not a stream (no ``mission.json`` entry, not in t0)."""
OPTIONAL_TABLES: dict[str, tuple[ColumnSpec, ...]] = {
    PROFILE: (
        _time(),
        ColumnSpec("cell", pa.int32(), False, "1-based depth cell, 1 nearest the transducer"),
        ColumnSpec("range_m", pa.float64(), False,
                   "metres from the transducer to the cell centre along the instrument axis"),
        ColumnSpec("east_mps", pa.float64(), True, "earth-frame water velocity east, m/s"),
        ColumnSpec("north_mps", pa.float64(), True, "earth-frame water velocity north, m/s"),
        ColumnSpec("up_mps", pa.float64(), True, "earth-frame water velocity up, m/s"),
        ColumnSpec("good", pa.bool_(), False, "the cell passed every quality screen"),
        ColumnSpec("used", pa.bool_(), False, "the cell is in this time's flow row"),
    ),
}


def columns(table: str) -> tuple[ColumnSpec, ...]:
    """The columns of a stream's table or of an optional table."""
    return TABLES[table] if table in TABLES else OPTIONAL_TABLES[table]


def arrow_schema(stream: str) -> pa.Schema:
    """The Arrow schema of one stream's (or optional table's) Parquet table."""
    return pa.schema([pa.field(c.name, c.type, nullable=c.nullable) for c in columns(stream)])


def table_file(stream: str) -> str:
    """The file name of a stream's (or optional table's) table inside a mission directory."""
    return f"{stream}.parquet"
