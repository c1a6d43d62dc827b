"""Parameter sweeps: option parsing, the grid, equality with declare, the summary."""

import numpy as np
import pandas as pd
import pytest

import cptlogs.replay.sweep as sweep_module
from cptlogs.dataset import Mission, Source
from cptlogs.errors import CptlogsError, ReplayError
from cptlogs.replay.declare import declare
from cptlogs.replay.methods import get_method
from cptlogs.replay.siz import SizParams
from cptlogs.replay.sweep import (
    MAX_COMBINATIONS,
    MAX_ROWS,
    PARAM_COLUMNS,
    RESULT_COLUMNS,
    MethodGrid,
    SweepGrid,
    combination_count,
    parse_values,
    summarize,
    sweep,
    write_sweep,
)


def times(seconds: np.ndarray) -> pd.Series:
    return pd.Series(pd.Timestamp("2026-03-01T12:00:00Z") + pd.to_timedelta(seconds, unit="s"))


def random_mission(rng: np.random.Generator, name: str, truth: bool) -> Mission:
    """Ten minutes: bursts of hits at random gaps, a noisy approach to (20, 0) m, a
    flow meandering +-40 degrees about east."""
    t = np.arange(0.0, 600.0, 0.5)
    hit = np.zeros(len(t), dtype=bool)
    start = 5.0
    while start < 590:
        hit[(t >= start) & (t < start + rng.uniform(0.5, 2.5))] = True
        start += rng.uniform(2.0, 16.0)
    nav_t = np.arange(0.0, 601.0, 1.0)
    angle = np.radians(rng.uniform(-40, 40, size=61))
    return Mission.build(
        name,
        chem=pd.DataFrame({"time": times(t), "value": np.where(hit, 1.0, 0.05)}),
        nav=pd.DataFrame({"time": times(nav_t),
                          "x_m": 20 + 80 * (1 - nav_t / 600) + rng.normal(0, 8, len(nav_t)),
                          "y_m": rng.normal(0, 8, len(nav_t))}),
        flow=pd.DataFrame({"time": times(np.arange(61) * 10.0),
                           "east_mps": np.cos(angle), "north_mps": np.sin(angle)}),
        source=Source(lat=None, lon=None, x_m=20.0, y_m=0.0) if truth else None,
    )


@pytest.mark.parametrize(("text", "kind", "expected"), [
    ("1:10:0.5", float, tuple(1 + 0.5 * i for i in range(19))),
    ("0:1:0.1", float, (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)),
    ("0:1:0.3", float, (0.0, 0.3, 0.6, 0.9)),
    ("3:12", int, tuple(range(3, 13))),
    ("2,3,4", int, (2, 3, 4)),
    (" 3 ", int, (3,)),
    ("3, 5 ,8.5", float, (3.0, 5.0, 8.5)),
    ("4,4,2", int, (4, 2)),
    ("2:6:2", int, (2, 4, 6)),
])
def test_parse_values(text, kind, expected):
    assert parse_values(text, "x", kind) == expected


@pytest.mark.parametrize(("text", "kind", "match"), [
    ("1:0", float, "empty: the end is below the start"),
    ("1:2:0", float, "needs finite bounds and a step > 0"),
    ("1:2:-1", float, "step > 0"),
    ("a", float, "not a list v1,v2,... or a range a:b:step"),
    ("1,,2", float, "not a list"),
    ("1:2:3:4", float, "not a range a:b or a:b:step"),
    ("2.5", int, "whole numbers only"),
    ("1:2:0.5", int, "whole numbers only"),
    ("nan", float, "not a finite number"),
    ("0:1e9:1", float, "more than 100000"),
])
def test_parse_values_errors(text, kind, match):
    with pytest.raises(ReplayError, match=f"^n_m values '.*' .*{match}") as caught:
        parse_values(text, "n_m", kind)
    assert caught.value.option == "n_m"


def test_combinations_skip_n_dec_or_n_ini_above_n_m():
    grid = SweepGrid(n_dec=(2, 3, 4), n_m=(3, 4), n_ini=(3, 4), eps_m=(1.0, 2.0))
    combos = grid.combinations()
    pairs = set(zip(combos["n_dec"], combos["n_m"], combos["n_ini"], strict=True))
    assert pairs == {(2, 3, 3), (3, 3, 3), (2, 4, 3), (3, 4, 3), (4, 4, 3), (2, 4, 4),
                     (3, 4, 4), (4, 4, 4)}
    assert len(combos) == 16


@pytest.mark.parametrize(("texts", "asked", "text"), [
    # the README's grid: eps 1..10 by 0.5 is 19 values, x 3 n_dec x 10 n_m x 3 lam = 1,710;
    # only n_dec 4 with n_m 3 is skipped, 19 x 3 = 57 of them: 1,653 replayed
    ({"eps_m": "1:10:0.5", "n_dec": "2,3,4", "n_m": "3:12", "lam_s": "3,5,8.5"}, 1710,
     "1,653 combinations (57 with n_dec > n_m skipped)"),
    # 3 x 2 x 3 = 18; n_m 3 keeps n_dec 2, 3 with n_ini 3 (2), n_m 4 keeps 3 x 2 (6)
    ({"n_dec": "2,3,4", "n_m": "3,4", "n_ini": "3,4,5"}, 18,
     "8 combinations (10 with n_dec or n_ini > n_m skipped)"),
    # n_dec 3 (the default) never exceeds n_m 3..5; n_ini 4 does with n_m 3: 1 of 3 x 2
    ({"n_m": "3:5", "n_ini": "3,4"}, 6, "5 combinations (1 with n_ini > n_m skipped)"),
    ({"eps_m": "1,2"}, 2, "2 combinations"),
])
def test_combination_count_says_what_was_skipped(texts, asked, text):
    grid = MethodGrid.parse(get_method("siz_m"), texts)
    assert grid.size == asked
    assert combination_count(grid, len(grid.combinations())) == text


def test_combination_count_of_another_method():
    # likelihood refuses window_s 1 s with release_step_s 2 s: 1 of the 2 x 2
    grid = MethodGrid.parse(get_method("likelihood"),
                            {"window_s": "1,60", "release_step_s": "0.5,2"})
    assert grid.size == 4 and len(grid.combinations()) == 3
    assert combination_count(grid, 3) == "3 combinations (1 that likelihood refuses skipped)"


def test_grid_parse_from_option_texts():
    grid = SweepGrid.parse(eps_m="1:2:0.5", n_dec="2,3", n_m="6", n_ini="3", lam_s="5,8.5",
                           estimate="mean, upflow")
    assert grid.eps_m == (1.0, 1.5, 2.0) and grid.lam_s == (5.0, 8.5)
    assert grid.estimate == ("mean", "upflow") and len(grid.combinations()) == 24
    with pytest.raises(ReplayError, match=r"^eps_m values 'x' is not a list"):
        SweepGrid.parse(eps_m="x")


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"eps_m": (1.0, 0.0)}, "eps_m must be a positive number of metres, got 0.0"),
    ({"n_ini": (0,)}, "n_ini must be a positive integer, got 0"),
    ({"estimate": ("mean", "best")}, "estimate must be one of mean, upflow, got 'best'"),
    ({"lam_s": (-1.0,)}, "lam must be a finite number of seconds >= 0, got -1.0"),
    ({"n_dec": ()}, "no value given for n_dec"),
])
def test_grid_validation(kwargs, match):
    with pytest.raises(ReplayError, match=match):
        SweepGrid(**kwargs)


def test_no_valid_combination():
    with pytest.raises(ReplayError, match="no combination has n_dec <= n_m"):
        SweepGrid(n_dec=(5,), n_m=(4,)).combinations()


def test_sweep_equals_declare_on_random_combinations():
    rng = np.random.default_rng(20261212)
    missions = [random_mission(rng, "a", truth=True), random_mission(rng, "b", truth=False)]
    grid = SweepGrid(eps_m=tuple(np.arange(1.0, 12.0, 0.5)), n_dec=(1, 2, 3, 4),
                     n_m=(3, 4, 6, 9), n_ini=(1, 3, 5), estimate=("mean", "upflow"),
                     lam_s=(0.0, 3.0, 5.0, 8.5))
    rows = sweep(missions, grid)
    assert len(rows) == 2 * len(grid.combinations())
    assert rows["declared"].any() and not rows["declared"].all()
    by_id = {m.meta.mission_id: m for m in missions}
    for i in rng.choice(len(rows), size=40, replace=False):
        row = rows.iloc[i]
        params = SizParams(eps_m=row.eps_m, n_dec=int(row.n_dec), n_m=int(row.n_m),
                           n_ini=int(row.n_ini), estimate=row.estimate, lam_s=row.lam_s)
        r = declare(by_id[row.mission], params)
        assert bool(row.declared) == r.declared
        assert int(row.n_lcdps_seen) == r.n_lcdps_seen
        for name in ("t_s", "x_m", "y_m", "error_m"):
            value = getattr(r, name)
            assert (np.isnan(row[name]) and value is None) or row[name] == value, name


def test_lcdps_extracted_once_per_mission_and_lam(monkeypatch, five_lcdps, turning):
    calls = []

    def counting(mission, lam_s, threshold=None):
        calls.append((mission.meta.mission_id, lam_s))
        return extract(mission, lam_s, threshold)

    extract = sweep_module.lcdp_columns
    monkeypatch.setattr(sweep_module, "lcdp_columns", counting)
    grid = SweepGrid(eps_m=(1.0, 2.0, 3.0), n_dec=(2, 3), lam_s=(5.0, 6.0))
    rows = sweep([five_lcdps, turning], grid)
    assert len(rows) == 2 * 12 and len(calls) == 4


def test_sweep_rows_hand_checked(five_lcdps):
    rows = sweep([five_lcdps], SweepGrid(eps_m=(2.0, 2.5, 11.0)))
    assert list(rows["declared"]) == [False, True, True]
    assert list(rows["t_s"][1:]) == [38.0, 25.0] and np.isnan(rows["t_s"][0])
    assert list(rows["n_lcdps_seen"]) == [5, 4, 3]
    assert list(rows["threshold"]) == [0.2] * 3 and rows["truth_known"].all()
    assert list(rows.columns) == ["mission", "method", *PARAM_COLUMNS, "threshold",
                                  *RESULT_COLUMNS]


def test_summary_rates_and_order():
    rows = pd.DataFrame({
        "mission": ["a", "b", "a", "b", "a", "b"],
        "eps_m": [1.0, 1.0, 2.0, 2.0, 3.0, 3.0], "n_dec": 3, "n_m": 6, "n_ini": 3,
        "estimate": "mean", "lam_s": 5.0, "threshold": 0.2,
        "declared": [True, False, True, True, True, True],
        "t_s": [10.0, np.nan, 20.0, 30.0, 5.0, 7.0],
        "x_m": 0.0, "y_m": 0.0,
        "error_m": [2.0, np.nan, 4.0, 12.0, 1.0, np.nan],
        "n_lcdps_seen": 3, "truth_known": [True, True, True, True, True, False],
    })
    s = summarize(rows, radius_m=10.0)
    assert list(s["eps_m"]) == [3.0, 2.0, 1.0]
    assert list(s["success_rate"]) == [1.0, 0.5, 0.5]
    assert list(s["declarations"]) == [2, 2, 1]
    assert list(s["mean_error_m"]) == [1.0, 8.0, 2.0]
    assert list(s["mean_t_s"]) == [6.0, 25.0, 10.0]
    assert summarize(rows, radius_m=12.0)["success_rate"][0] == 1.0
    with pytest.raises(ReplayError, match="radius must be a positive number of metres, got 0"):
        summarize(rows, radius_m=0)


def test_summary_without_truth_has_nan_rate(turning):
    s = summarize(sweep([turning], SweepGrid(eps_m=(30.0,))))
    assert s["declarations"][0] == 1 and np.isnan(s["success_rate"][0])


def test_sweep_round_trip_and_overwrite(five_lcdps, tmp_path):
    rows = sweep([five_lcdps], SweepGrid(eps_m=(1.0, 3.0)))
    out = write_sweep(rows, tmp_path / "s.parquet")
    assert pd.read_parquet(out).equals(rows)
    with pytest.raises(CptlogsError, match="already exists: choose another path"):
        write_sweep(rows, out)
    write_sweep(rows.head(1), out, force=True)
    assert len(pd.read_parquet(out)) == 1


def test_no_mission():
    with pytest.raises(ReplayError, match="no mission given"):
        sweep([], SweepGrid())


@pytest.mark.parametrize(("texts", "total"), [
    ({"eps_m": "1:100:0.001", "n_m": "3:1002"}, 99001 * 1000),
    ({"eps_m": "1:1000", "n_dec": "1:30", "n_m": "1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17,18,"
      "19,20,21,22,23,24,25,26,27,28,29,30,31,32,33,34"}, 1000 * 30 * 34),
])
def test_grid_size_is_capped_before_values_are_built(texts, total, monkeypatch):
    def refuse(*args):
        raise AssertionError("values were built")

    monkeypatch.setattr(sweep_module, "_range", refuse)
    with pytest.raises(ReplayError, match=rf"the grid has {total} combinations .* more than "
                                          rf"the limit of {MAX_COMBINATIONS}"):
        SweepGrid.parse(**texts)


def test_grid_size_is_capped_for_grids_built_from_python():
    with pytest.raises(ReplayError, match=r"the grid has 1001000 combinations \(eps_m 1001 x "
                                          r"n_m 1000\)"):
        SweepGrid(eps_m=tuple(range(1, 1002)), n_m=tuple(range(3, 1003)))
    assert len(SweepGrid(eps_m=tuple(range(1, 1001)), n_m=tuple(range(6, 1006)))
               .eps_m) == 1000  # exactly the limit is accepted


def test_rows_are_capped_before_the_mission_that_exceeds_them(monkeypatch):
    monkeypatch.setattr(sweep_module, "MAX_ROWS", 5)
    grid = SweepGrid(eps_m=(2.0, 4.0))
    opened = []

    def missions():
        for i in range(4):
            opened.append(i)
            yield random_mission(np.random.default_rng(i), f"m{i}", truth=True)

    with pytest.raises(ReplayError, match="2 combinations x 3 missions is more than the limit "
                                          "of 5 rows"):
        sweep(missions(), grid)
    assert opened == [0, 1, 2] and MAX_ROWS == 2_000_000


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"n_m": 10**30}, rf"n_m = {10**30} is more than the limit of 1000000 LCDPs"),
    ({"n_m": 2**63, "n_dec": 2**63 - 1}, "n_dec = 9223372036854775807 is more than the limit"),
    ({"n_ini": 1_000_001}, "n_ini = 1000001 is more than the limit"),
])
def test_siz_counts_are_capped(kwargs, match):
    with pytest.raises(ReplayError, match=match):
        SizParams(**kwargs)
    assert SizParams(n_m=1_000_000).n_m == 1_000_000


def test_lam_is_capped():
    with pytest.raises(ReplayError, match=r"lam = 1e\+10 s is longer than the limit of 1e\+06 s"):
        SweepGrid(lam_s=(5.0, 1e10))
    assert SweepGrid(lam_s=(1e6,)).lam_s == (1e6,)


def test_grid_errors_name_the_parameter_not_a_flag():
    cluster = get_method("upflow_cluster")
    with pytest.raises(ReplayError, match=r"^radius_m values '1:x' is not a list") as caught:
        MethodGrid.parse(cluster, {"radius_m": "1:x"})
    assert caught.value.option == "radius_m"
    with pytest.raises(ReplayError, match=r"^sweep: radius_m = -1.0 fits no combination: "
                       "radius_m must be a positive") as caught:
        MethodGrid.parse(cluster, {"radius_m": "-1"}).combinations()
    assert caught.value.option == "radius_m"
    with pytest.raises(ReplayError, match=r"\(eps_m 10001 x n_dec 101\), more than") as caught:
        SweepGrid.parse(eps_m="0:10000", n_dec="1:101")
    assert caught.value.option == ("eps_m", "n_dec")


@pytest.mark.parametrize(("text", "match"), [
    ("upflow,both", "^estimate values 'upflow,both' lists 'both' with others: 'both' must "
                    "stand alone"),
    ("mean,best", "^estimate values 'mean,best' has 'best': give mean, upflow, a list of them "
                  "or both"),
])
def test_estimate_both_stands_alone(text, match):
    with pytest.raises(ReplayError, match=match) as caught:
        SweepGrid.parse(estimate=text)
    assert caught.value.option == "estimate"
    with pytest.raises(ReplayError, match=match):
        MethodGrid.parse(get_method("siz_m"), {"estimate": text})
