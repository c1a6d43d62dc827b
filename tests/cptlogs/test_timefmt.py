"""Timestamps: ISO 8601 text of int64 ns times read back exactly, as pandas reads it."""

import numpy as np
import pandas as pd
import pytest

from cptlogs.errors import CptlogsError
from cptlogs.timefmt import iso_utc, iso_utc_short, parse_iso_ns, utc_span


def test_written_times_read_back_as_pandas_reads_them():
    # the form iso_utc writes is read without pandas: the same ns as pandas.Timestamp
    rng = np.random.default_rng(15)
    times = [*rng.integers(-2**63 + 1, 2**63 - 1, 2000), -2**63 + 1, 2**63 - 1, 0]
    for t_ns in times:
        text = iso_utc(int(t_ns))
        assert parse_iso_ns(text, "t") == int(t_ns) == pd.Timestamp(text).value


@pytest.mark.parametrize("text", ["2026-01-01T00:00:00Z", "2026-01-01T00:00:00.5Z",
                                  "2026-01-01 02:00:00+02:00", "2026-01-01T00:00:00",
                                  "1990-06-30T12:00:00.123456789Z"])
def test_other_forms_are_read_by_pandas(text):
    assert parse_iso_ns(text, "t") == pd.Timestamp(text).value  # naive: UTC


@pytest.mark.parametrize("text", ["2026-02-30T00:00:00Z", "2026-01-01T00:00:60Z",
                                  "2300-01-01T00:00:00Z", "now", "NaT"])
def test_impossible_times_are_errors(text):
    with pytest.raises(CptlogsError, match="is not an ISO 8601 time"):
        parse_iso_ns(text, "t")


S = 1_000_000_000
NOON = 1_767_268_800 * S  # 2026-01-01T12:00:00Z


@pytest.mark.parametrize(("t_ns", "text"), [
    (NOON + 173 * S + 900_000_000, "2026-01-01T12:02:53.9Z"),
    (NOON, "2026-01-01T12:00:00Z"),
    (NOON + 1, "2026-01-01T12:00:00.000000001Z"),
    (NOON + 50_000_000, "2026-01-01T12:00:00.05Z"),
])
def test_iso_utc_short_keeps_every_digit_that_matters(t_ns, text):
    assert iso_utc_short(t_ns) == text


def test_utc_span_leaves_out_a_repeated_date():
    assert utc_span(NOON, NOON + 1819 * S + 500_000_000) == \
        "2026-01-01T12:00:00Z .. 12:30:19.5Z"
    assert utc_span(NOON, NOON + 43200 * S) == "2026-01-01T12:00:00Z .. 2026-01-02T00:00:00Z"
