"""The fidelity table: intervals and tests against closed forms and hand computations,
and synthetic per-run tables whose every row is known to meet or miss its target."""

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from cptlogs.errors import DatasetError
from cptlogs.evaluation.fidelity import (
    ObserveRun,
    Row,
    binomial_interval,
    fidelity_table,
    groups_test,
    mean_interval,
    poisson_interval,
    poisson_rate_test,
    std_interval,
    std_test,
    to_markdown,
    welch_test,
)
from cptlogs.evaluation.paper import Band


def test_binomial_interval_closed_forms():
    # k = 0 or k = n: the Clopper-Pearson bound is (alpha / 2) ** (1 / n)
    zero, full = binomial_interval(0, 10), binomial_interval(10, 10)
    assert zero.low == 0.0 and zero.high == pytest.approx(1 - 0.025 ** 0.1)
    assert full.low == pytest.approx(0.025 ** 0.1) and full.high == 1.0
    assert binomial_interval(0, 0) is None


def test_binomial_interval_of_the_papers_success_rate():
    # Clopper-Pearson as beta quantiles: B(a/2; k, n-k+1), B(1-a/2; k+1, n-k)
    ci = binomial_interval(968, 1000)
    assert ci.low == pytest.approx(stats.beta.ppf(0.025, 968, 33))
    assert ci.high == pytest.approx(stats.beta.ppf(0.975, 969, 32))
    assert (round(ci.low, 4), round(ci.high, 4)) == (0.9551, 0.9780)


def test_poisson_interval_closed_forms_and_table_values():
    assert poisson_interval(0).low == 0.0
    assert poisson_interval(0).high == pytest.approx(-math.log(0.025))  # e^-m = 0.025
    one = poisson_interval(1)
    assert one.low == pytest.approx(-math.log(0.975))  # 1 - e^-m = 0.025
    assert math.exp(-one.high) * (1 + one.high) == pytest.approx(0.025)  # P(X <= 1) = 0.025
    # the paper's 31 spurious runs: 21.06-44.00 (exact Poisson tables)
    ci = poisson_interval(31)
    assert (round(ci.low, 2), round(ci.high, 2)) == (21.06, 44.00)


def test_mean_interval_of_the_papers_error():
    ci = mean_interval(2.92, 1.53, 968)
    half = stats.t.ppf(0.975, 967) * 1.53 / math.sqrt(968)
    assert half == pytest.approx(0.0965, abs=1e-4)
    assert (ci.low, ci.high) == (pytest.approx(2.92 - half), pytest.approx(2.92 + half))
    assert mean_interval(1.0, math.nan, 1) is None


def test_std_interval_is_the_chi_square_interval_for_normal_values():
    # for kurtosis 3 the ln s^2 interval approaches s sqrt((n-1) / chi2 quantiles)
    ci = std_interval(1.53, 968, 3.0)
    assert ci.low == pytest.approx(1.53 * math.sqrt(967 / stats.chi2.ppf(0.975, 967)), rel=2e-3)
    assert ci.high == pytest.approx(1.53 * math.sqrt(967 / stats.chi2.ppf(0.025, 967)), rel=2e-3)
    # heavier tails (kurtosis 6) widen it: var(ln s^2) = (6 - 965/967) / 968
    wide = std_interval(1.53, 968, 6.0)
    half = 1.959964 * math.sqrt((6 - 965 / 967) / 968) / 2
    assert (wide.low, wide.high) == (pytest.approx(1.53 * math.exp(-half)),
                                     pytest.approx(1.53 * math.exp(half)))


def test_std_test_by_hand():
    # ln(2^2 / 1.53^2) / sqrt(v(300) + v(968)), v(n) = (3 - (n-3)/(n-1)) / n
    z = math.log(4 / 1.53**2) / math.sqrt((3 - 297 / 299) / 300 + (3 - 965 / 967) / 968)
    test = std_test(2.0, 300, 1.53, 968, 3.0)
    assert test.statistic == pytest.approx(z)
    assert test.p_value == pytest.approx(math.erfc(abs(z) / math.sqrt(2)))
    assert std_test(1.53, 968, 1.53, 968, 3.0).p_value == pytest.approx(1.0)


def test_welch_test_of_equal_and_distant_means():
    assert welch_test(2.92, 1.53, 968, 2.92, 1.53, 968).p_value == pytest.approx(1.0)
    # 0.5 m apart with standard errors 0.05 and ~0.049: t = 7.1, p < 1e-11
    far = welch_test(3.42, 1.0, 400, 2.92, 1.53, 968)
    assert far.statistic == pytest.approx(0.5 / math.sqrt(1 / 400 + 1.53**2 / 968))
    assert far.p_value < 1e-11


def test_chi_square_of_a_hand_made_count_vector():
    # 968 valid runs, so the expected counts are the paper's own 342 / 520 / 106
    test = groups_test([352, 510, 106], [342 / 968, 520 / 968, 106 / 968])
    chi2 = 10**2 / 342 + 10**2 / 520 + 0.0
    assert test.statistic == pytest.approx(chi2)
    assert test.p_value == pytest.approx(math.exp(-chi2 / 2))  # chi-square, 2 dof
    assert groups_test([0, 0, 0], [0.3, 0.5, 0.2]) is None


def test_poisson_rate_test_by_hand():
    # none in 1000 runs vs 31 in 1000: given 31, k ~ Binomial(31, 1/2), p = 2 / 2^31
    test = poisson_rate_test(0, 1000, 31, 1000)
    assert test.p_value == pytest.approx(2 * 0.5**31)
    assert test.statistic == 0.0
    assert poisson_rate_test(31, 1000, 31, 1000).p_value == pytest.approx(1.0)
    assert poisson_rate_test(0, 1000, 0, 1000) is None


def test_band_bounds_are_inclusive_to_rounding():
    assert Band(None, 2.6).contains(2.6000000000000005)
    assert not Band(None, 2.6).contains(2.6001)
    assert Band(95.5, 98.0).contains(95.5) and not Band(95.5, 98.0).contains(math.nan)
    assert Band(99.9, None).contains(100.0) and not Band(99.9, None).contains(99.8)


def synthetic(n_valid, n_spurious, n_overtime, errors, ident, flow, heading, speed):
    """A per-run table: valid runs with the given ``errors`` and ``ident`` times (cycled),
    then spurious (15 m) and over-time runs; vehicle columns the same in every run."""
    n = n_valid + n_spurious + n_overtime
    outcome = ["valid"] * n_valid + ["spurious"] * n_spurious + ["overtime"] * n_overtime
    error = np.r_[np.resize(errors, n_valid), np.full(n_spurious, 15.0),
                  np.full(n_overtime, np.nan)]
    ident_s = np.r_[np.resize(ident, n_valid), np.full(n - n_valid, np.nan)]
    return pd.DataFrame({
        "seed": range(n), "outcome": outcome, "decl_x_m": 0.0, "decl_y_m": 0.0,
        "error_m": error, "decl_t_s": 100.0, "ident_time_s": ident_s, "total_time_s": 400.0,
        "n_hits": 2000, "n_lcdps": 8, "returned": True, "flow_p05_mps": flow[0],
        "flow_p95_mps": flow[1], "max_heading_rate_dps": heading[0],
        "n_heading_intervals": 10_000, "n_heading_over_10_dps": heading[1],
        "max_water_speed_mps": speed, "params_hash": "x"})


def good_table() -> pd.DataFrame:
    # 970 valid (97.0 %), 25 spurious, 5 over-time; errors 343 x 1 m, 521 x 3.5 m, 106 x 7 m
    # (mean 2.998 m, STD 1.82 m; 35.4 / 53.7 / 10.9 %); identification 60 / 140 s (mean 100,
    # STD 40); flow 0.85-1.15 m/s; heading at most 14 deg/s, 5 of 10,000 intervals over 10
    errors = np.r_[np.full(343, 1.0), np.full(521, 3.5), np.full(106, 7.0)]
    return synthetic(970, 25, 5, errors, [60.0, 140.0], (0.85, 1.15), (14.0, 5),
                     2.6000000000000005)


def bad_table() -> pd.DataFrame:
    # 900 valid (90 %), 60 spurious, 40 over-time; every error 1 m, every time 200 s;
    # flow 0.7-1.5 m/s; heading up to 700 deg/s, 100 of 10,000 intervals over 10; 2.7 m/s
    return synthetic(900, 60, 40, [1.0], [200.0], (0.7, 1.5), (700.0, 100), 2.7)


TARGETS = ["success rate", "spurious", "over-time", "mean error", "STD of error",
           "error within 2 m", "error within 2-5 m", "error within 5-10 m",
           "mean identification time", "STD of identification time",
           "flow speed at the vehicle, 5th percentile",
           "flow speed at the vehicle, 95th percentile", "largest heading rate",
           "10 Hz intervals with heading rate ≤ 10 deg/s", "largest speed through the water",
           "odor-hit samples of an observe run", "LCDPs of an observe run"]
NOT_TARGETS = ["error groups vs the paper's shares, chi-square", "mean run time"]


def test_every_row_of_a_good_table_meets_its_target():
    rows = {r.name: r
            for r in fidelity_table(good_table(), [ObserveRun(7, 1000.0, 4000, 30)])}
    assert sorted(rows) == sorted(TARGETS + NOT_TARGETS)
    assert {name: rows[name].met for name in TARGETS} == dict.fromkeys(TARGETS, True)
    assert all(rows[name].met is None for name in NOT_TARGETS)
    assert rows["success rate"].value == pytest.approx(97.0)
    assert rows["spurious"].value == 25.0 and rows["spurious"].inside_paper_ci
    assert rows["mean error"].value == pytest.approx(2908.5 / 970)
    assert rows["error within 2 m"].value == pytest.approx(100 * 343 / 970)
    assert rows["STD of identification time"].value == pytest.approx(40.0, rel=1e-3)
    assert rows["10 Hz intervals with heading rate ≤ 10 deg/s"].value == pytest.approx(99.95)
    assert rows["mean run time"].paper == pytest.approx(468.0)
    assert rows["LCDPs of an observe run"].paper == 38.0


def test_every_target_row_of_a_bad_table_misses():
    rows = {r.name: r
            for r in fidelity_table(bad_table(), [ObserveRun(7, 1000.0, 1000, 5)])}
    assert {name: rows[name].met for name in TARGETS} == dict.fromkeys(TARGETS, False)
    assert not rows["success rate"].inside_paper_ci
    assert rows["success rate"].test.p_value < 1e-6
    assert rows["error groups vs the paper's shares, chi-square"].test.p_value < 1e-100
    assert rows["STD of error"].value == 0.0 and rows["STD of error"].test is None


def test_counts_are_scaled_to_1000_runs():
    # 12 spurious of 400 runs is 30 per 1000, interval scaled by 2.5
    table = synthetic(388, 12, 0, [3.0, 2.0], [100.0], (0.9, 1.1), (5.0, 0), 2.0)
    row = {r.name: r for r in fidelity_table(table)}["spurious"]
    assert row.value == pytest.approx(30.0)
    assert row.ci.high == pytest.approx(2.5 * poisson_interval(12).high)
    assert row.paper_ci == poisson_interval(31)
    assert row.note == "12 of 400"


def test_without_an_observe_run_and_for_an_empty_table():
    names = [r.name for r in fidelity_table(good_table())]
    assert "LCDPs of an observe run" not in names
    empty = fidelity_table(good_table().iloc[:0])
    assert all(r.met is False for r in empty if r.target is not None)
    assert "n/a" in to_markdown(empty)


def test_rows_round_trip_through_json():
    rows = fidelity_table(good_table(), [ObserveRun(7, 1000.0, 4000, 30)])
    back = [Row.from_json(r.to_json()) for r in rows]
    assert [r.to_json() for r in back] == [r.to_json() for r in rows]
    assert back[0] == rows[0]
    with pytest.raises(DatasetError, match="not a fidelity row"):
        Row.from_json({"name": "x"})


def test_markdown_rows():
    text = to_markdown(fidelity_table(good_table(), [ObserveRun(7, 1000.0, 4000, 30)]))
    lines = text.splitlines()
    assert lines[0].startswith("| fidelity | this campaign | 95 % CI | paper |")
    assert len(lines) == 2 + len(TARGETS) + len(NOT_TARGETS)
    assert any(line.startswith("| success rate, % (970 of 1000) | 97.00 | ") and
               "| 96.80 | 95.51-97.80 | yes | Fisher exact: " in line and
               line.endswith("| 95.50-98.00 | yes |") for line in lines)
    assert "| LCDPs of an observe run (one 1000 s observe run, seed 7) | 30 | " in text


def test_a_table_without_the_new_columns_is_refused():
    with pytest.raises(DatasetError, match=r"lacks the column\(s\) \['flow_p05_mps'\].*older"):
        fidelity_table(good_table().drop(columns="flow_p05_mps"))


def test_observe_rows_are_the_median_of_several_observe_runs():
    """Two observe runs: LCDPs 30 and 40 give the median 35 (in 25-60), hits 3000 and
    10,000 the median 6500 (above 6000); the note names the runs and the range."""
    runs = [ObserveRun(700000, 1000.0, 3000, 30), ObserveRun(700001, 1000.0, 10000, 40)]
    rows = {r.name: r for r in fidelity_table(good_table(), runs)}
    lcdps, hits = rows["LCDPs of an observe run"], rows["odor-hit samples of an observe run"]
    assert (lcdps.value, lcdps.met) == (35.0, True)
    assert (hits.value, hits.met) == (6500.0, False)
    assert hits.note == ("median of 2 observe runs of 1000 s, seeds 700000-700001, "
                         "range 3000-10000")


def test_every_target_band_states_its_reason():
    """Each target a row carries comes from cptlogs.evaluation.paper with a reason for its width."""
    for row in fidelity_table(good_table(), [ObserveRun(7, 1000.0, 4000, 30)]):
        assert row.target is None or row.target.reason, row.name
