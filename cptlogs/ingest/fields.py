"""Field paths and times in decoded records (JSON or ROS 2 messages, CSV rows).

Every reader decodes its records into an Arrow table (nested structs for nested
objects); these helpers pull a dotted field path out of it as numbers, text or
nanosecond times, with errors that name the topic, the field and the keys.
"""

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc

from cptlogs.errors import IngestError
from cptlogs.ingest.profile import TIME_UNITS
from cptlogs.timefmt import iso_utc, plausible

INT64_MAX = np.iinfo(np.int64).max


def first_keys(table: pa.Table) -> list[str]:
    """The keys present (non-null) in the first record of ``table``."""
    if table.num_rows == 0:
        return []
    first = table.slice(0, 1).to_pylist()[0]
    return [k for k, v in first.items() if v is not None]


def has_field(table: pa.Table, path: str) -> bool:
    """Whether the dotted ``path`` exists in the table's schema."""
    try:
        _column(table, path)
    except KeyError:
        return False
    return True


def field_array(table: pa.Table, path: str, where: str) -> pa.Array:
    """The values of dotted ``path`` (one per record); IngestError if the field is absent."""
    try:
        return _column(table, path)
    except KeyError as err:
        raise IngestError(
            f"{where}: no field {path!r}; the first message has keys {first_keys(table)}"
        ) from err


def _column(table: pa.Table, path: str) -> pa.Array:
    head, *rest = path.split(".")
    if head not in table.column_names:
        raise KeyError(path)
    array = table.column(head).combine_chunks()
    for part in rest:
        if not pa.types.is_struct(array.type) or array.type.get_field_index(part) < 0:
            raise KeyError(path)
        array = pc.struct_field(array, part)
    return array


def numbers(table: pa.Table, path: str, where: str) -> np.ndarray:
    """Field ``path`` as float64 (nulls become NaN); IngestError if it is not numeric."""
    array = field_array(table, path, where)
    if pa.types.is_null(array.type):
        raise IngestError(f"{where}: field {path!r} is null in every message")
    if not (pa.types.is_integer(array.type) or pa.types.is_floating(array.type)
            or pa.types.is_boolean(array.type)):
        raise IngestError(f"{where}: field {path!r} holds {array.type}, expected numbers")
    return array.cast(pa.float64(), safe=False).to_numpy(zero_copy_only=False)


def texts(table: pa.Table, path: str, where: str) -> np.ndarray:
    """Field ``path`` as an object array of text (numbers are written as text)."""
    array = field_array(table, path, where)
    return array.cast(pa.string()).to_numpy(zero_copy_only=False)


def times_ns(table: pa.Table, path: str, scale_ns: float, where: str) -> np.ndarray:
    """Field ``path`` as int64 ns since the epoch.

    Accepts numbers (Unix time in units of ``scale_ns`` nanoseconds), ISO 8601
    text (UTC unless it carries an offset), timestamps, and ROS-style objects
    ``{sec, nanosec}`` (or ``{secs, nsecs}``).
    """
    array = field_array(table, path, where)
    kind = array.type
    if pa.types.is_struct(kind):
        values = _stamp_ns(array, path, where)
    elif pa.types.is_integer(kind):
        values = _scaled_integers(array, scale_ns, path, where)
    elif pa.types.is_floating(kind):
        raw = array.to_numpy(zero_copy_only=False)
        _refuse_beyond(np.abs(raw) >= 2.0**63 / scale_ns, raw, path, where, scale_ns)
        values = float_times_ns(raw, scale_ns)
    elif pa.types.is_timestamp(kind):
        values = _timestamp_ns(array, path, where)
    elif pa.types.is_string(kind) or pa.types.is_large_string(kind):
        values = _iso_ns(array, path, where)
    else:
        raise IngestError(f"{where}: time field {path!r} holds {kind}; expected Unix seconds, "
                          "ISO 8601 text or a {sec, nanosec} object")
    return _checked_ns(values, array, path, where)


def float_times_ns(raw: np.ndarray, scale_ns: float) -> np.ndarray:
    """Float times in units of ``scale_ns`` ns as int64 ns, each to the resolution its float
    carries: the fraction is rounded to the power of ten just above the float's spacing
    (1 us for Unix seconds today), so ``1767225766.79`` s is ...766790000000 ns where the
    float product ``raw * 1e9`` gives ...766789999872.  Non-finite values stay NaN."""
    finite = np.isfinite(raw)
    clean = np.where(finite, raw, 0.0)
    whole = np.trunc(clean)
    spacing_ns = np.maximum(np.spacing(np.abs(clean)) * scale_ns, 1.0)
    step = 10.0 ** np.ceil(np.log10(spacing_ns))
    fraction_ns = np.round((clean - whole) * scale_ns / step) * step
    values = whole.astype(np.int64) * np.int64(scale_ns) + fraction_ns.astype(np.int64)
    return values if finite.all() else np.where(finite, values, np.nan)


def _scaled_integers(array: pa.Array, scale_ns: float, path: str, where: str) -> np.ndarray:
    """Integer times times ``scale_ns``; nulls become NaN, a product beyond int64 an error."""
    raw = array.cast(pa.int64()) if array.type != pa.uint64() else array
    filled = raw.fill_null(0).to_numpy(zero_copy_only=False)
    limit = INT64_MAX // int(scale_ns)
    _refuse_beyond((filled > limit) | (filled < -limit), filled, path, where, scale_ns)
    values = filled.astype(np.int64) * np.int64(scale_ns)
    if array.null_count:
        values = values.astype(float)
        values[array.is_null().to_numpy(zero_copy_only=False)] = np.nan
    return values


def _refuse_beyond(too_big: np.ndarray, values: np.ndarray, path: str, where: str,
                   scale_ns: float) -> None:
    """An IngestError for the first of ``values`` (in units of ``scale_ns``) beyond int64 ns."""
    if not too_big.any():
        return
    row = int(np.argmax(too_big))
    value = values[row].item()
    units = next(u for u, ns in TIME_UNITS.items() if ns == scale_ns)
    fits = [u for u, ns in TIME_UNITS.items()
            if abs(value * ns) < 2.0**63 and plausible(round(value * ns))]
    hint = f" ({fits[0]!r} would make it {iso_utc(round(value * TIME_UNITS[fits[0]]))})" \
        if fits else ""
    raise IngestError(f"{where}: {value!r} {units} in field {path!r} at message {row} is "
                      "beyond the years 1677-2262 that nanosecond times can hold; check the "
                      f"profile's time_units (now {units!r}){hint}")


def _stamp_ns(array: pa.Array, path: str, where: str) -> np.ndarray:
    names = {array.type.field(i).name for i in range(array.type.num_fields)}
    for sec, nsec in (("sec", "nanosec"), ("secs", "nsecs")):
        if sec in names and nsec in names:
            s = pc.struct_field(array, sec).cast(pa.float64()).to_numpy(zero_copy_only=False)
            n = pc.struct_field(array, nsec).cast(pa.float64()).to_numpy(zero_copy_only=False)
            bad = ~(np.isfinite(s) & np.isfinite(n))
            seconds = np.where(bad, 0.0, s + n / 1e9)
            _refuse_beyond(np.abs(seconds) >= 2.0**63 / 1e9, seconds, path, where, 1e9)
            out = np.where(bad, 0, s).astype(np.int64) * 1_000_000_000
            out = out + np.where(bad, 0, n).astype(np.int64)
            return np.where(bad, np.nan, out) if bad.any() else out
    raise IngestError(f"{where}: time field {path!r} is an object with keys {sorted(names)}; "
                      "expected {sec, nanosec}")


def _timestamp_ns(array: pa.Array, path: str, where: str) -> np.ndarray:
    """Arrow timestamps (what the CSV parser makes of ISO 8601 text) as ns since the epoch,
    naive ones taken as UTC; nulls become NaN, a time beyond int64 ns an error."""
    try:
        stamps = pc.cast(array, pa.timestamp("ns", tz=array.type.tz))
    except pa.ArrowInvalid:
        per_unit = int(TIME_UNITS[array.type.unit])  # Arrow's units are the profile's
        raw = array.cast(pa.int64()).fill_null(0).to_numpy(zero_copy_only=False)
        row = int(np.argmax(np.abs(raw) > INT64_MAX // per_unit))
        raise IngestError(f"{where}: time {array[row]} in field {path!r} at message {row} is "
                          "beyond the years 1677-2262 that nanosecond times can hold") from None
    return stamps.cast(pa.int64()).to_numpy(zero_copy_only=False)


def _iso_ns(array: pa.Array, path: str, where: str) -> np.ndarray:
    values = pd.Series(array.to_pandas())
    try:
        stamps = pd.to_datetime(values, utc=True, format="ISO8601")
    except (ValueError, TypeError) as err:
        raise IngestError(f"{where}: time field {path!r} has a value that is not ISO 8601 "
                          f"time: {err}") from err
    out = stamps.dt.as_unit("ns").astype("int64").to_numpy()
    return np.where(stamps.isna().to_numpy(), np.nan, out) if stamps.isna().any() else out


def _checked_ns(values: np.ndarray, array: pa.Array, path: str, where: str) -> np.ndarray:
    if values.dtype.kind == "f":
        bad = ~np.isfinite(values)
        if bad.any():
            row = int(np.argmax(bad))
            raise IngestError(f"{where}: unreadable time in field {path!r} at message {row}: "
                              f"{array[row].as_py()!r}")
        return values.astype(np.int64)
    return values
