"""Times written as float Unix seconds become the integer nanoseconds they were written as."""

import numpy as np
import pytest

from cptlogs.ingest import ingest
from cptlogs.ingest.fields import float_times_ns
from cptlogs.ingest.profile import parse_profile
from cptlogs.timefmt import series_ns

T0_S = 1767225600  # 2026-01-01T00:00:00Z


def test_a_float_seconds_field_keeps_its_10_ms_grid(tmp_path, json_mcap):
    """1767225766.79 * 1e9 as floats is ...766789999872 ns: 128 ns off the 10 ms grid."""
    seconds = [T0_S + 166.79 + k / 100 for k in range(5)]
    log = json_mcap(tmp_path / "a.mcap", [("/fluorometer", 10**18, {"t": t, "value": 1.0})
                                          for t in seconds])
    profile = parse_profile({"chem": {"time": "t"}}, "p")
    chem = ingest([log], None, profile=profile).mission.chem
    expected = [(T0_S * 100 + 16679 + k) * 10_000_000 for k in range(5)]
    assert list(series_ns(chem["time"])) == expected


@pytest.mark.parametrize(("raw", "scale_ns", "ns"), [
    (1767225766.79, 1e9, 1767225766_790000000),
    (1767225766.123456, 1e9, 1767225766_123456000),  # every digit a float of 1.7e9 s holds
    (166.79, 1e9, 166_790000000),
    (-1.5, 1e9, -1_500000000),
    (1767225766790.5, 1e6, 1767225766_790500000),  # milliseconds
])
def test_float_times_by_hand(raw, scale_ns, ns):
    assert float_times_ns(np.array([raw]), scale_ns)[0] == ns


@pytest.mark.parametrize(("text", "ns"), [
    ("2026-01-01T00:00:00Z", T0_S * 10**9),
    ("2026-01-01 00:02:46.79", (T0_S + 166) * 10**9 + 790_000_000),  # naive: UTC
    ("2026-01-01T02:00:00+02:00", T0_S * 10**9),
    ("2026-01-01T00:00:00.123456789Z", T0_S * 10**9 + 123_456_789),
])
def test_iso_text_in_a_csv_column_by_hand(text, ns):
    """Arrow's CSV parser turns ISO 8601 text into timestamps of several units and zones."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    from cptlogs.ingest.fields import times_ns

    table = pacsv.read_csv(pa.BufferReader(f"time\n{text}\n".encode()))
    assert pa.types.is_timestamp(table.schema.field("time").type)
    assert times_ns(table, "time", 1e9, "t").tolist() == [ns]
