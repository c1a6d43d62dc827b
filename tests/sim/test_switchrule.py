"""The calibrations' switch rule: the paired bootstrap bound and the keep-or-switch decision
(the likelihood calibration's own use of it: tests/sim/test_calibrate_likelihood.py)."""

import math

import numpy as np
import pandas as pd
import pytest

from cptlogs.sim import calibrate as cal
from cptlogs.sim.switchrule import SWITCH_LEVEL, incumbent_of, keep_or_switch, paired_bound


def test_paired_bound_draws_one_set_of_rows_per_table_and_resample():
    seen = []

    def difference(rows, watch_rows):
        seen.append((rows, watch_rows))
        return float(rows.sum() - watch_rows.sum())

    paired_bound([5, 3], difference, np.random.default_rng(7), 0.1, resamples=4)
    replica = np.random.default_rng(7)
    for rows, watch_rows in seen:  # drawn in turn: the first table's rows, then the second's
        assert np.array_equal(rows, replica.integers(0, 5, 5))
        assert np.array_equal(watch_rows, replica.integers(0, 3, 3))
    assert len(seen) == 4


def test_paired_bound_is_the_upper_quantile_of_the_differences():
    # the difference is the resample's own mean of -1, 0, 1 at the drawn rows: with one
    # row per resample it takes each value a third of the time, so the 1 - 0.4 quantile
    # of many resamples is 0 and the 1 - 0.1 quantile 1
    values = np.array([-1.0, 0.0, 1.0])
    rng = np.random.default_rng(3)
    assert paired_bound([3], lambda rows: values[rows[0]], rng, 0.4, 3000) == 0.0
    assert paired_bound([3], lambda rows: values[rows[0]], rng, 0.1, 3000) == 1.0
    assert paired_bound([4], lambda rows: -0.25, rng, 0.01, 10) == -0.25


def test_a_nan_difference_counts_as_no_improvement():
    rng = np.random.default_rng(1)
    assert paired_bound([4], lambda rows: math.nan, rng, 0.05, 20) == math.inf
    # a tenth of the resamples NaN, the others an improvement: the 95 % bound is no longer one
    flip = iter([math.nan] * 10 + [-1.0] * 90)
    assert paired_bound([4], lambda rows: next(flip), rng, 0.05, 100) == math.inf


@pytest.mark.parametrize(("level", "resamples"), [(0.0, 10), (1.0, 10), (0.05, 0)])
def test_paired_bound_refuses_a_meaningless_level_or_no_resamples(level, resamples):
    with pytest.raises(ValueError, match="need 0 < level < 1 and resamples >= 1"):
        paired_bound([3], lambda rows: 0.0, np.random.default_rng(0), level, resamples)


def _never(best, level):
    raise AssertionError("the bound is needed only when the best is not the incumbent")


def test_the_incumbent_stays_when_it_is_the_best():
    objectives = {(1.0,): 0.5, (2.0,): 0.2, (3.0,): 0.9}
    assert keep_or_switch(objectives, (2.0,), ["g"], _never) == (
        (2.0,), "kept: {'g': 2.0} (the smallest objective, 0.2)")
    assert keep_or_switch(objectives, (3.0,), ["g"], _never, higher_is_better=True)[0] == (3.0,)


def test_the_best_replaces_the_incumbent_only_beyond_the_bonferroni_bound():
    objectives = {(1.0, 5): 0.5, (2.0, 5): 0.2, (3.0, 5): 0.9, (4.0, 5): 0.3}
    asked = []

    def bound(value):
        def ask(best, level):
            asked.append((best, level))
            return value
        return ask

    chosen, line = keep_or_switch(objectives, (1.0, 5), ["g", "n"], bound(-0.01))
    assert chosen == (2.0, 5) and line.startswith("chosen: {'g': 2.0, 'n': 5} (0.2) against")
    assert asked == [((2.0, 5), SWITCH_LEVEL / 3)]  # the best, at the level over 3 others
    assert "98.33 % bound of the difference -0.01" in line
    chosen, line = keep_or_switch(objectives, (1.0, 5), ["g", "n"], bound(0.02))
    assert chosen == (1.0, 5)
    assert line.startswith("kept: {'g': 1.0, 'n': 5}, the best within the sampling noise: "
                           "{'g': 2.0, 'n': 5} (0.2) against {'g': 1.0, 'n': 5} (0.5)")
    chosen, _ = keep_or_switch(objectives, (1.0, 5), ["g", "n"], bound(-0.01),
                               higher_is_better=True)
    assert chosen == (3.0, 5) and asked[-1][0] == (3.0, 5)


def test_keep_or_switch_needs_the_incumbent_among_the_candidates():
    with pytest.raises(ValueError, match=r"the incumbent \(9.0,\) is not among the candidates"):
        keep_or_switch({(1.0,): 0.1}, (9.0,), ["g"], _never)


def test_incumbent_of_needs_the_grid_to_hold_the_current_values():
    base = type("Base", (), {"g": 0.6, "n": 3})
    assert incumbent_of({"g": (0.5, 0.6), "n": (3,)}, base, "flow") == {"g": 0.6, "n": 3}
    with pytest.raises(ValueError, match=r"flow: the grid .* does not hold the current "
                                         r"\{'g': 0.6, 'n': 3\}"):
        incumbent_of({"g": (0.5, 0.7), "n": (3,)}, base, "flow")


def _flow_batch(p5):
    n = len(p5)
    runs = pd.DataFrame({"seed": range(2000, 2000 + n), "flow_p05_mps": p5,
                         "flow_p95_mps": [1.17] * n})
    return cal.Batch(runs)


def test_the_simulators_bound_resamples_its_seeds_in_pairs():
    # the candidate's p5 is 0.05 m/s nearer the paper's 0.86 on every seed: better in every
    # paired resample, though the seeds spread far more than that (0.3-0.8 m/s: resampled
    # independently, the two medians would not tell them apart at this level)
    p5 = list(np.linspace(0.3, 0.8, 30))
    bound = cal.improvement_bound("flow", _flow_batch(p5), _flow_batch([v + 0.05 for v in p5]),
                                  np.random.default_rng(0), 0.01)
    assert bound < 0.0


def test_the_simulators_bound_resamples_a_watched_stages_observe_runs_in_pairs_too():
    # the same Table II runs; the observe runs' hits 100 nearer 4066 on every seed, while
    # they spread over 2000-2950 (resampled independently: not told apart at this level)
    hits = np.arange(2000, 3000, 50)
    watch = pd.DataFrame({"seed": range(2400, 2420), "n_hits": hits, "n_lcdps": [38] * 20})
    runs = pd.DataFrame({"seed": range(2450, 2470), "outcome": ["valid"] * 20,
                         "error_m": [1.0] * 20, "ident_time_s": [100.0] * 20,
                         "total_time_s": [300.0] * 20})
    bound = cal.improvement_bound("behaviour", cal.Batch(runs, watch),
                                  cal.Batch(runs, watch.assign(n_hits=hits + 100)),
                                  np.random.default_rng(0), 0.01)
    assert bound < 0.0
