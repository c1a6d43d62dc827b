"""The tables of a mission dataset (format version 3): columns, types and quantities.

This module is the machine-readable half of ``docs/dataset.md``; the two change
together, and only with the format version.
"""

from dataclasses import dataclass
from typing import cast

import numpy as np
import pyarrow as pa

from cptlogs.dataset import units
from cptlogs.dataset.units import Quantity

FORMAT = "cptlogs.mission/3"
READABLE_FORMATS = ("cptlogs.mission/1", "cptlogs.mission/2", FORMAT)
"""Every format version a reader accepts; format 1 lacks ``mission.json``'s ``ingest``,
formats 1 and 2 lack ``flow``'s ``reference`` column (:data:`NEWER_COLUMNS`)."""
TIME_TYPE = pa.timestamp("ns", tz="UTC")


@dataclass(frozen=True)
class ColumnSpec:
    """One column: its Arrow type, whether it may hold nulls, and its quantity (unit, CF name)."""

    name: str
    type: pa.DataType
    nullable: bool
    quantity: Quantity


def _time() -> ColumnSpec:
    return ColumnSpec("time", TIME_TYPE, False, units.TIME)


TABLES: dict[str, tuple[ColumnSpec, ...]] = {
    "nav": (
        _time(),
        ColumnSpec("x_m", pa.float64(), False, units.X),
        ColumnSpec("y_m", pa.float64(), False, units.Y),
        ColumnSpec("lat", pa.float64(), True, units.LATITUDE),
        ColumnSpec("lon", pa.float64(), True, units.LONGITUDE),
        ColumnSpec("depth_m", pa.float64(), True, units.DEPTH),
        ColumnSpec("altitude_m", pa.float64(), True, units.ALTITUDE),
        ColumnSpec("heading_deg", pa.float64(), True, units.HEADING),
        ColumnSpec("speed_mps", pa.float64(), True, units.SPEED),
    ),
    "flow": (
        _time(),
        ColumnSpec("east_mps", pa.float64(), False, units.EAST),
        ColumnSpec("north_mps", pa.float64(), False, units.NORTH),
        ColumnSpec("reference", pa.string(), True, units.REFERENCE),
    ),
    "chem": (
        _time(),
        ColumnSpec("value", pa.float64(), False, units.CHEM_VALUE),
    ),
    "behavior": (
        _time(),
        ColumnSpec("mode", pa.string(), False, units.MODE),
    ),
}

STREAMS: tuple[str, ...] = tuple(TABLES)

NEWER_COLUMNS: dict[str, dict[str, tuple[str, ...]]] = {
    "cptlogs.mission/1": {"flow": ("reference",)},
    "cptlogs.mission/2": {"flow": ("reference",)},
}
"""Per older format, the columns of each table it lacks (read as null)."""

PROFILE = "flow_profile"
"""The optional per-cell ADCP table: not a stream (no ``mission.json`` entry, not in t0)."""
OPTIONAL_TABLES: dict[str, tuple[ColumnSpec, ...]] = {
    PROFILE: (
        _time(),
        ColumnSpec("cell", pa.int32(), False, units.CELL),
        ColumnSpec("range_m", pa.float64(), False, units.RANGE),
        ColumnSpec("east_mps", pa.float64(), True, units.EAST),
        ColumnSpec("north_mps", pa.float64(), True, units.NORTH),
        ColumnSpec("up_mps", pa.float64(), True, units.UP),
        ColumnSpec("good", pa.bool_(), False, units.GOOD),
        ColumnSpec("used", pa.bool_(), False, units.USED),
    ),
}


def columns(table: str) -> tuple[ColumnSpec, ...]:
    """The columns of a stream's table or of an optional table."""
    return TABLES[table] if table in TABLES else OPTIONAL_TABLES[table]


def arrow_schema(stream: str, chem_units: str | None = None,
                 format_version: str = FORMAT) -> pa.Schema:
    """The Arrow schema of one stream's (or optional table's) Parquet table.

    Each field's metadata holds its quantity's unit, CF standard name and angle
    convention (``dataset.units``); ``chem_units`` is the unit of the chem value.
    An older ``format_version`` leaves out the columns it lacks.
    """
    lacks = NEWER_COLUMNS.get(format_version, {}).get(stream, ())
    return pa.schema([pa.field(c.name, c.type, nullable=c.nullable,
                               metadata=c.quantity.metadata(chem_units))
                      for c in columns(stream) if c.name not in lacks])


def table_file(stream: str) -> str:
    """The file name of a stream's (or optional table's) table inside a mission directory."""
    return f"{stream}.parquet"


NUMPY_TYPES = {pa.float64(): np.float64, pa.int32(): np.int32, TIME_TYPE: np.int64}
"""The NumPy type of each fixed-width column type, read from the Arrow buffers."""


def column_array(table: pa.Table, name: str) -> np.ndarray:
    """Column ``name`` of a table in its Arrow form as a (writable) NumPy array: ``time`` as
    int64 ns since the epoch, float columns as float64; a column with nulls is float64
    with NaN at them.

    A fixed-width column (:data:`NUMPY_TYPES`) is copied out of its Arrow buffers (data,
    and the validity bitmap when it has nulls), because pyarrow's own conversion
    (``to_numpy``) imports pandas; any other column goes through that conversion.
    """
    array = table.column(name).combine_chunks()
    kind = NUMPY_TYPES.get(array.type)
    if kind is None:
        return cast(np.ndarray, array.to_numpy(zero_copy_only=False))
    n, offset = len(array), array.offset
    if n == 0:
        return np.empty(0, dtype=kind)
    validity, data = array.buffers()[:2]
    values = np.frombuffer(data, dtype=kind, count=n, offset=offset * np.dtype(kind).itemsize)
    if not array.null_count:
        return values.copy()
    bits = np.unpackbits(np.frombuffer(validity, dtype=np.uint8), count=offset + n,
                         bitorder="little")
    return np.where(bits[offset:].astype(bool), values, np.nan)
