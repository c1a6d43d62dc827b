"""Table II statistics on hand-made per-run tables, and the paper's own figures."""

import json
import math

import pandas as pd
import pytest

from cptlogs.errors import DatasetError
from cptlogs.outputs import MARKDOWN_STAMP
from cptlogs.table2 import (
    PAPER,
    Table2,
    classify,
    fidelity,
    read_json,
    summarize,
    to_json,
    to_markdown,
    write_json,
    write_markdown,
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
    assert to_json(empty)["campaign"]["error_mean_m"] is None


def test_one_valid_run_has_no_std():
    t = summarize(hand_table().iloc[[0, 6]])
    assert t.error_mean_m == 0.5 and math.isnan(t.error_std_m)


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
    assert "| success rate | 60.00 % | ≥ 95 % | no |" in lines
    assert "| mean identification time, s | 100.00 | 60-150 | yes |" in lines


def test_fidelity_targets():
    checks = {c.name: c.ok for c in fidelity(summarize(hand_table()))}
    assert checks == {"success rate": False, "mean error, m": False,
                      "mean identification time, s": True}
    assert all(c.ok for c in fidelity(PAPER))
    assert not any(c.ok for c in fidelity(summarize(hand_table().iloc[:0])))


@pytest.mark.parametrize("rows", [slice(None), slice(0, 0)])
def test_json_round_trip(tmp_path, rows):
    table = summarize(hand_table().iloc[rows])
    path = write_json(table, tmp_path / "summary.json")
    back = read_json(path)
    assert back.to_json() == table.to_json()
    doc = json.loads(path.read_text())
    assert doc["paper"]["n_valid"] == 968
    assert doc["campaign"]["success_rate"] == (0.6 if table.n_runs else None)


def test_markdown_writer_round_trip_and_no_overwrite(tmp_path):
    table = summarize(hand_table())
    path = write_markdown(table, tmp_path / "summary.md")
    assert path.read_text(encoding="utf-8") == to_markdown(table) + f"\n{MARKDOWN_STAMP}\n"
    with pytest.raises(Exception, match="already exists: choose another path"):
        write_markdown(table, path)
    with pytest.raises(Exception, match="already exists: choose another path"):
        write_json(table, path)
    write_markdown(summarize(hand_table().iloc[:3]), path, force=True)
    assert "3 of 3" in path.read_text(encoding="utf-8")


def test_read_json_errors(tmp_path):
    with pytest.raises(DatasetError, match="cannot read the Table II summary"):
        read_json(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(DatasetError, match="is not a Table II summary"):
        read_json(bad)
    bad.write_text(json.dumps({"campaign": {"n_runs": 3}}))
    with pytest.raises(DatasetError, match="lacks the field 'n_valid'"):
        read_json(bad)
