"""Timestamps as int64 nanoseconds since the Unix epoch (UTC), their ISO 8601 text,
and the range of times a mission can plausibly have.
"""

import re
from decimal import Decimal
from typing import TYPE_CHECKING

import numpy as np

from cptlogs.errors import CptlogsError

if TYPE_CHECKING:
    import pandas as pd

NS_PER_S = 1_000_000_000
PLAUSIBLE_START_NS = 631_152_000 * NS_PER_S
"""1990-01-01T00:00:00Z: no mission time is earlier (a clock in other units or unset)."""
PLAUSIBLE_END_NS = 4_102_444_800 * NS_PER_S
"""2100-01-01T00:00:00Z: no mission time is this late or later."""
PLAUSIBLE_RANGE = "1990-2100 UTC"
"""The text naming the plausible range in messages and docs."""
_SECONDS_PER_YEAR = 365.2425 * 86400
_WRITTEN = re.compile(r"(\d{4})-\d\d-\d\dT\d\d:\d\d:\d\d(\.\d{1,9})?Z", re.ASCII)
"""The form :func:`iso_utc` writes (UTC, ``Z``, up to nine decimals)."""
_WRITTEN_YEARS = range(1678, 2262)
"""Years whose times in that form numpy reads exactly as int64 ns (it wraps outside)."""


def seconds_ns(seconds: float) -> int:
    """``seconds`` as integer nanoseconds, exactly as written: the float's shortest decimal
    text times 10**9 (``268864790.54`` is 268864790540000000 ns, where the float product
    ``268864790.54 * 1e9`` is 32 ns off).  Nanoseconds round half to even."""
    return int((Decimal(repr(float(seconds))) * NS_PER_S).to_integral_value())


def iso_utc_array(t_ns: np.ndarray) -> np.ndarray:
    """ISO 8601 text of UTC times in ns, with nanosecond digits and a ``Z`` suffix."""
    stamps = np.asarray(t_ns, dtype=np.int64).astype("datetime64[ns]")
    return np.char.add(np.datetime_as_string(stamps, unit="ns"), "Z")


def iso_utc(t_ns: int) -> str:
    """ISO 8601 text of one UTC time in ns (see :func:`iso_utc_array`)."""
    return str(iso_utc_array(np.array([int(t_ns)]))[0])


def iso_utc_short(t_ns: int) -> str:
    """:func:`iso_utc` without the trailing zeros of its seconds' fraction, so it keeps
    every digit that matters: ``2026-01-01T12:02:53.9Z``, ``2026-01-01T00:00:00Z``."""
    text = iso_utc(t_ns)[:-1]
    if "." in text:
        text = text.rstrip("0").rstrip(".")
    return text + "Z"


def utc_span(start_ns: int, end_ns: int) -> str:
    """Two UTC times as ``START .. END`` (:func:`iso_utc_short`), the end's date left out
    when it is the start's: ``2026-01-01T12:02:53.9Z .. 12:33:13.4Z``."""
    start, end = iso_utc_short(start_ns), iso_utc_short(end_ns)
    date = start[:start.index("T") + 1]
    return f"{start} .. {end[len(date):] if end.startswith(date) else end}"


def parse_iso_ns(text: str, what: str, error: type[CptlogsError] = CptlogsError) -> int:
    """Nanoseconds since the epoch of an ISO 8601 time; naive times are taken as UTC.
    Anything else raises ``error`` naming ``what``.

    Words pandas also reads (``now``, ``NaT``) and times beyond the years
    1677-2262 of int64 nanoseconds are errors.  The form :func:`iso_utc` writes (every
    time of ``mission.json``) is read by numpy, which gives the same nanoseconds; any
    other form by pandas, imported only then.
    """
    written = _WRITTEN.fullmatch(text)
    try:
        if written and int(written[1]) in _WRITTEN_YEARS:
            return int(np.datetime64(text[:-1], "ns").astype(np.int64))
        if not text[:4].isdigit():
            raise ValueError(text)
        import pandas as pd

        stamp = pd.Timestamp(text)
        if stamp.tzinfo is None:
            stamp = stamp.tz_localize("UTC")
        return int(stamp.tz_convert("UTC").as_unit("ns").value)
    except (ValueError, TypeError) as err:
        raise error(f"{what}: {text!r} is not an ISO 8601 time between the years "
                    "1677 and 2262") from err


def to_utc_series(t_ns: np.ndarray) -> "pd.Series":
    """A pandas datetime64[ns, UTC] series of int64 nanosecond times."""
    import pandas as pd

    ns = np.asarray(t_ns, dtype=np.int64).view("datetime64[ns]")
    return pd.Series(pd.DatetimeIndex(ns).tz_localize("UTC"))


def series_ns(times: "pd.Series") -> np.ndarray:
    """int64 nanoseconds of a datetime series (any unit; naive taken as UTC)."""
    import pandas as pd

    if is_utc_ns(times):
        ns = np.asarray(times.array.asi8)  # what the conversion below makes, without NaT
        if not (ns == np.iinfo(np.int64).min).any():
            return ns
    values = pd.to_datetime(times, utc=True)
    return values.dt.as_unit("ns").astype("int64").to_numpy()


def is_utc_ns(times: "pd.Series") -> bool:
    """Whether ``times`` is already a datetime64[ns, UTC] series (nothing to convert)."""
    import pandas as pd

    dtype = getattr(times, "dtype", None)
    return isinstance(dtype, pd.DatetimeTZDtype) and dtype.unit == "ns" and str(dtype.tz) == "UTC"


def plausible(t_ns: int) -> bool:
    """Whether a time (int ns, any size) lies in the plausible range of mission times."""
    return PLAUSIBLE_START_NS <= t_ns < PLAUSIBLE_END_NS


def describe_ns(t_ns: int) -> str:
    """ISO 8601 UTC text of a time in ns, or its approximate year when int64 cannot hold it."""
    if np.iinfo(np.int64).min < t_ns <= np.iinfo(np.int64).max:
        return iso_utc(t_ns)
    return f"about the year {1970 + t_ns / NS_PER_S / _SECONDS_PER_YEAR:.4g}"
