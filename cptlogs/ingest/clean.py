"""Cleaning a raw stream: clock offset, non-finite values, order and exact duplicates.

A stream left with no row, or with a time outside the plausible range of
``cptlogs.timefmt`` once the offset is added, is an :class:`IngestError`.
"""

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from cptlogs.errors import IngestError
from cptlogs.timefmt import PLAUSIBLE_RANGE, describe_ns, plausible, seconds_ns

# Columns without which a row means nothing; other non-finite values become null.
CORE = {"nav": (("lat", "lon"), ("x_m", "y_m")), "flow": (("east_mps", "north_mps"),),
        "chem": (("value",),), "behavior": (("mode",),)}


@dataclass(frozen=True)
class CleanReport:
    """What cleaning did to one stream: rows read and kept, and why others went."""

    stream: str
    rows_in: int
    rows: int
    out_of_order: int
    duplicates: int
    non_finite: int
    nulled: int


def clean_stream(stream: str, raw: pd.DataFrame, offset_s: float = 0.0,
                 time_from: str = "field 'time'") -> tuple[pd.DataFrame, CleanReport]:
    """Sorted, de-duplicated rows with finite core values; ``time_ns`` shifted by ``offset_s``.

    ``time_from`` says where the times came from, for the error when one is
    not plausible.
    """
    df = raw.reset_index(drop=True)
    keep = _core_ok(stream, df)
    if not keep.any():
        wanted = " or ".join("/".join(group) for group in CORE[stream])
        raise IngestError(f"{stream}: none of the {len(raw)} rows read has a finite {wanted}; "
                          f"check the field mapping and the profile's [{stream}] keys")
    if not keep.all():
        df = df[keep].reset_index(drop=True)
    t = df["time_ns"].to_numpy()
    shifted = shifted_times(t, offset_s, stream, time_from)
    if shifted is not t:
        df["time_ns"] = t = shifted
    nulled = _null_non_finite(df)
    out_of_order = int(np.count_nonzero(np.diff(t) < 0))
    if out_of_order:
        df = df.sort_values("time_ns", kind="stable").reset_index(drop=True)
    dup = _exact_duplicates(df)
    if dup.any():
        df = df[~dup].reset_index(drop=True)
    report = CleanReport(stream, len(raw), len(df), out_of_order, int(dup.sum()),
                         int((~keep).sum()), nulled)
    return df, report


def shifted_times(t_ns: np.ndarray, offset_s: float, stream: str,
                  time_from: str, check: str | None = None) -> np.ndarray:
    """``t_ns`` plus ``offset_s``, every time checked plausible (exact integer arithmetic).

    ``check`` says what to check when a time is not (default: the profile's keys).
    """
    if not math.isfinite(offset_s):
        raise IngestError(f"{stream}: time_offset_s = {offset_s!r} is not a finite number")
    offset_ns = seconds_ns(offset_s)
    check = check or f"the profile's [{stream}] time_units and time_offset_s"
    for t in (int(t_ns.min()) + offset_ns, int(t_ns.max()) + offset_ns):
        if not plausible(t):
            raise IngestError(
                f"{stream}: time {describe_ns(t)} (from {time_from}, time_offset_s = "
                f"{offset_s:g}) is outside {PLAUSIBLE_RANGE}; check {check}")
    return t_ns + np.int64(offset_ns) if offset_ns else t_ns


def _exact_duplicates(df: pd.DataFrame) -> np.ndarray:
    """Rows equal in every column to an earlier row (only rows sharing a time can be)."""
    dup = np.zeros(len(df), dtype=bool)
    shared = df["time_ns"].duplicated(keep=False).to_numpy()
    if shared.any():
        dup[shared] = df[shared].duplicated(keep="first").to_numpy()
    return dup


def _core_ok(stream: str, df: pd.DataFrame) -> np.ndarray:
    """Rows where at least one of the stream's core column groups is complete and finite."""
    ok = np.zeros(len(df), dtype=bool)
    for group in CORE[stream]:
        if all(c in df.columns for c in group):
            ok |= np.logical_and.reduce([_finite(df[c]) for c in group])
    return ok


def _finite(column: pd.Series) -> np.ndarray:
    if column.dtype.kind == "f":
        return np.isfinite(column.to_numpy())
    return column.notna().to_numpy()


def _null_non_finite(df: pd.DataFrame) -> int:
    count = 0
    for name in df.columns:
        if df[name].dtype.kind == "f":
            values = df[name].to_numpy()
            bad = np.isinf(values)
            if bad.any():
                df.loc[bad, name] = np.nan
            count += int(bad.sum() + np.isnan(values[~bad]).sum())
    return count
