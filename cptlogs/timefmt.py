"""Timestamps as int64 nanoseconds since the Unix epoch (UTC) and their ISO 8601 text."""

import numpy as np
import pandas as pd

from cptlogs.errors import CptlogsError

NS_PER_S = 1_000_000_000


def iso_utc_array(t_ns: np.ndarray) -> np.ndarray:
    """ISO 8601 text of UTC times in ns, with nanosecond digits and a ``Z`` suffix."""
    stamps = np.asarray(t_ns, dtype=np.int64).astype("datetime64[ns]")
    return np.char.add(np.datetime_as_string(stamps, unit="ns"), "Z")


def iso_utc(t_ns: int) -> str:
    """ISO 8601 text of one UTC time in ns (see :func:`iso_utc_array`)."""
    return str(iso_utc_array(np.array([int(t_ns)]))[0])


def parse_iso_ns(text: str, what: str) -> int:
    """Nanoseconds since the epoch of an ISO 8601 time; naive times are taken as UTC."""
    try:
        stamp = pd.Timestamp(text)
    except (ValueError, TypeError) as err:
        raise CptlogsError(f"{what}: {text!r} is not an ISO 8601 time") from err
    if stamp.tzinfo is None:
        stamp = stamp.tz_localize("UTC")
    return int(stamp.tz_convert("UTC").as_unit("ns").value)


def to_utc_series(t_ns: np.ndarray) -> pd.Series:
    """A pandas datetime64[ns, UTC] series of int64 nanosecond times."""
    return pd.Series(pd.to_datetime(np.asarray(t_ns, dtype=np.int64), unit="ns", utc=True))


def series_ns(times: pd.Series) -> np.ndarray:
    """int64 nanoseconds of a datetime series (any unit; naive taken as UTC)."""
    values = pd.to_datetime(times, utc=True)
    return values.dt.as_unit("ns").astype("int64").to_numpy()
