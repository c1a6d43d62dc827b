"""Table II statistics on hand-made per-run tables, and the paper's own figures."""

import math

import pandas as pd
import pytest

from cptlogs.errors import DatasetError
from cptlogs.evaluation.table2 import (
    PAPER,
    Table2,
    classify,
    identification_time_s,
    summarize,
    table_rows,
    to_markdown,
)

NAN = math.nan


def hand_table() -> pd.DataFrame:
    """6 valid runs (errors 0.5 .. 10 m), 2 spurious, 2 over-time."""
    return pd.DataFrame({
        "seed": range(10),
        "outcome": ["valid"] * 6 + ["spurious"] * 2 + ["overtime"] * 2,
        "error_m": [0.5, 2.0, 2.5, 5.0, 7.0, 10.0, 12.0, 30.0, NAN, NAN],
        "ident_time_s": [100.0, 50.0, NAN, 80.0, 120.0, 150.0, 10.0, NAN, NAN, NAN],
    })


def test_classify_boundaries():
    assert classify(True, 10.0) == "valid"
    assert classify(True, 10.000001) == "spurious"
    assert classify(True, 0.0) == "valid"
    assert classify(False, NAN) == "overtime"
    assert classify(True, 3.0, radius_m=2.0) == "spurious"


def test_summarize_hand_table():
    t = summarize(hand_table())
    assert (t.n_runs, t.n_valid, t.n_spurious, t.n_overtime) == (10, 6, 2, 2)
    assert t.success_rate == pytest.approx(0.6)
    # errors of the valid runs: mean 27/6, sample variance 63/5 (computed by hand)
    assert t.error_mean_m == pytest.approx(4.5)
    assert t.error_std_m == pytest.approx(math.sqrt(12.6))
    # 2.0 falls in [0, 2], 5.0 in (2, 5], 10.0 in (5, 10]
    assert (t.n_within_2_m, t.n_2_5_m, t.n_5_10_m) == (2, 2, 2)
    assert t.share(t.n_2_5_m) == pytest.approx(1 / 3)
    # identification times of the valid runs that have one: 100, 50, 80, 120, 150
    assert t.n_ident == 5
    assert t.ident_mean_s == pytest.approx(100.0)
    assert t.ident_std_s == pytest.approx(math.sqrt(5800 / 4))


def test_summarize_ignores_row_order_and_extra_columns():
    table = hand_table()
    table["n_hits"] = 7
    assert summarize(table.iloc[[9, 3, 0, 7, 1, 8, 2, 6, 5, 4]]) == summarize(hand_table())


def test_summarize_empty_and_no_valid_runs():
    t = summarize(hand_table().iloc[6:])
    assert (t.n_runs, t.n_valid) == (4, 0)
    assert math.isnan(t.error_mean_m) and math.isnan(t.ident_mean_s)
    assert math.isnan(t.share(0))
    empty = summarize(hand_table().iloc[:0])
    assert empty.n_runs == 0 and math.isnan(empty.success_rate)
    assert "n/a" in to_markdown(empty)
    assert empty.to_json()["error_mean_m"] is None


def test_one_valid_run_has_no_std():
    t = summarize(hand_table().iloc[[0, 6]])
    assert t.error_mean_m == 0.5 and math.isnan(t.error_std_m)
    rows = dict(table_rows(t))
    assert rows["Mean and STD of error"] == "0.50 m, STD n/a"  # no unit after n/a
    assert rows["Mean and STD of identification time"].endswith(", STD n/a")


@pytest.mark.parametrize("change, match", [
    (lambda d: d.drop(columns="ident_time_s"), r"lacks the column\(s\) \['ident_time_s'\]"),
    (lambda d: d.assign(outcome=["valid"] * 9 + ["lost"]), r"unknown outcome\(s\) \['lost'\]"),
    (lambda d: d.assign(error_m=[11.0] + [1.0] * 9), "marked valid has an error above 10 m"),
    (lambda d: d.assign(error_m=[NAN] * 10), "marked valid has an error above 10 m or none"),
])
def test_summarize_rejects_bad_tables(change, match):
    with pytest.raises(DatasetError, match=match):
        summarize(change(hand_table()))


def test_paper_figures_are_consistent_with_the_paper():
    # Table II: 968 of 1000 valid, 31 spurious, 1 over-time; 342 / 520 / 106 of 968
    p = PAPER
    assert p.n_valid + p.n_spurious + p.n_overtime == p.n_runs == 1000
    assert p.n_within_2_m + p.n_2_5_m + p.n_5_10_m == p.n_valid
    text = to_markdown(p)
    for cell in ("968 of 1000 (96.80 %)", "31 of 1000 / 1 of 1000", "2.92 m, STD 1.53 m",
                 "342 of 968 (35.33 %)", "520 of 968 (53.72 %)", "106 of 968 (10.95 %)",
                 "104.0 s, STD 40.6 s"):
        assert cell in text


def test_markdown_side_by_side():
    lines = to_markdown(Table2.from_json(summarize(hand_table()).to_json())).splitlines()
    assert lines[0] == "| Table II | this campaign | paper (SIZ_M, 1000 runs) |"
    assert "| Success rate | 6 of 10 (60.00 %) | 968 of 1000 (96.80 %) |" in lines
    assert "| Error within 2-5 m | 2 of 6 (33.33 %) | 520 of 968 (53.72 %) |" in lines
    assert ("| Mean and STD of identification time | 100.0 s, STD 38.1 s (n = 5) "
            "| 104.0 s, STD 40.6 s |") in lines


def test_identification_time_counts_from_the_first_approach_before_declaring():
    assert identification_time_s(38.0, 4.0) == 34.0
    assert identification_time_s(38.0, 38.0) == 0.0
    for declared, first in ((38.0, 40.0), (38.0, math.nan), (math.nan, 4.0)):
        assert math.isnan(identification_time_s(declared, first))
