"""Cleaning a raw stream: clock offset, non-finite values, order and exact duplicates."""

from dataclasses import dataclass

import numpy as np
import pandas as pd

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


def clean_stream(stream: str, raw: pd.DataFrame, offset_s: float = 0.0
                 ) -> tuple[pd.DataFrame, CleanReport]:
    """Sorted, de-duplicated rows with finite core values; ``time_ns`` shifted by ``offset_s``."""
    df = raw.reset_index(drop=True)
    if offset_s:
        df["time_ns"] = df["time_ns"] + np.int64(round(offset_s * 1e9))
    keep = _core_ok(stream, df)
    df = df[keep].reset_index(drop=True)
    nulled = _null_non_finite(df)
    t = df["time_ns"].to_numpy()
    out_of_order = int(np.count_nonzero(np.diff(t) < 0))
    df = df.sort_values("time_ns", kind="stable").reset_index(drop=True)
    dup = _exact_duplicates(df)
    df = df[~dup].reset_index(drop=True)
    report = CleanReport(stream, len(raw), len(df), out_of_order, int(dup.sum()),
                         int((~keep).sum()), nulled)
    return df, report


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
