"""The calibration's objectives and target checks, on hand-made per-run tables."""

import math

import pandas as pd
import pytest

from sim import calibrate as cal
from sim.params import SimParams


def _runs(errors, idents, outcomes=None, **extra):
    n = len(errors)
    frame = pd.DataFrame({"seed": range(2000, 2000 + n),
                          "outcome": outcomes or ["valid"] * n, "error_m": errors,
                          "ident_time_s": idents, "total_time_s": [300.0] * n})
    for name, values in extra.items():
        frame[name] = values
    return frame


def test_flow_objective_is_zero_on_the_papers_range():
    runs = _runs([1.0] * 3, [100.0] * 3, flow_p5=[0.80, 0.86, 0.90],
                 flow_p95=[1.10, 1.17, 1.30], flow_mean=[1.0] * 3)
    j, shown = cal.flow_objective(runs)
    assert j == pytest.approx(0.0) and shown["median p95"] == pytest.approx(1.17)


def test_plume_objective_is_the_log_distance_from_fig_6a():
    runs = _runs([1.0] * 2, [100.0] * 2, n_hits=[4066, 4066], n_lcdps=[38 * math.e] * 2)
    assert cal.plume_objective(runs)[0] == pytest.approx(1.0)


def test_behaviour_objective_grows_away_from_table_2():
    # 20 valid runs: 7 / 11 / 2 in the groups (35 / 55 / 10 %) near the paper's
    errors = [1.0] * 7 + [3.5] * 11 + [7.0] * 2
    near, _ = cal.behaviour_objective(_runs(errors, [60.0, 148.0] * 10))
    far, shown = cal.behaviour_objective(_runs([0.5] * 20, [300.0] * 20))
    assert far > 10 * near and shown["<2 m"] == 1.0


def test_calibration_refuses_held_out_seeds():
    with pytest.raises(ValueError, match="seed 500000 is not a training seed"):
        cal.measure(SimParams(), 500000, False)
    with pytest.raises(ValueError, match="seed 2000 is not a held-out seed"):
        cal.measure(SimParams(), 2000, False, held_out=True)


def test_wilson_interval_by_hand():
    # 968 of 1000: centre (0.968 + 1.96^2 / 2000) / (1 + 1.96^2 / 1000) = 0.966209,
    # half-width 1.96 sqrt(0.968 * 0.032 / 1000 + 1.96^2 / 4e6) / 1.0038416 = 0.011034
    low, high = cal._wilson(968, 1000)
    assert (low, high) == pytest.approx((0.955175, 0.977243), abs=2e-6)


def test_target_lines_say_met_and_missed():
    n = 10
    runs = _runs([3.0] * n, [100.0] * n, flow_p5=[0.9] * n, flow_p95=[1.1] * n,
                 share_rate_ok=[1.0] * n, max_rate_dps=[10.0] * n, max_water_mps=[2.0] * n)
    watch = pd.DataFrame({"n_lcdps": [30, 40], "n_hits": [3000, 10000]})
    lines = {line.split("  ")[0]: line for line in cal.target_lines(runs, watch)}
    assert " NO " in lines["success rate, %"]  # 100 % is above 98 %
    assert " yes " in lines["error mean, m"]
    assert " yes " in lines["LCDPs of a 1000 s observe run (median)"]  # 35
    assert " NO " in lines["hits of a 1000 s observe run (median)"]  # 6500


def test_behaviour_objective_counts_spurious_declarations_against_the_papers_rate():
    # 100 runs, 3 failures each: spurious at the paper's rate (3.1 expected) costs
    # (3 - 3.1)^2 / 3.1 = 0.003, three over-time runs instead 3.1 more
    errors = [1.0] * 34 + [3.5] * 52 + [7.0] * 11 + [20.0] * 3
    idents = [60.0, 148.0] * 50
    spurious, shown = cal.behaviour_objective(_runs(errors, idents,
                                                    ["valid"] * 97 + ["spurious"] * 3))
    overtime, _ = cal.behaviour_objective(_runs(errors, idents,
                                                ["valid"] * 97 + ["overtime"] * 3))
    assert shown["spurious"] == 3
    assert overtime - spurious == pytest.approx(3.1 - 0.1 ** 2 / 3.1)


def test_error_objective_scores_the_error_rows_and_the_time():
    # 100 valid runs at the paper's shares (34 / 53 / 11 of 98 is close) and times
    errors = [1.0] * 35 + [3.5] * 54 + [7.0] * 11
    idents = [64.0, 144.0] * 50
    near, shown = cal.error_objective(_runs(errors, idents))
    too_good, _ = cal.error_objective(_runs([1.5] * 71 + [3.0] * 25 + [6.0] * 4, idents))
    slow, _ = cal.error_objective(_runs(errors, [164.0, 244.0] * 50))
    assert shown["<2 m"] == 0.35
    assert too_good > 10 * near and slow > 10 * near
    assert "navigation" in cal.OPTIONAL_STAGES and "navigation" not in cal.DEFAULT_STAGES
    assert cal.STAGE_SEED0["navigation"] == 2900
    assert 0.0 in cal.GRIDS["navigation"]["nav_drift_sigma_m"]


def test_every_grid_holds_the_current_default_of_what_it_sets():
    # a rerun from the defaults must be able to confirm each of them
    defaults = SimParams()
    missing = [(stage, name) for stage, grid in cal.GRIDS.items()
               for name, values in grid.items() if getattr(defaults, name) not in values]
    assert missing == []


def test_calibration_stages_stay_clear_of_the_held_out_and_reserved_seeds():
    # 2900-2999 are the optional navigation stage's (the too-small-error study): the
    # five stages of the default chain stay below them
    for stage in ("flow", "plume", "behaviour", "approach", "intermittency"):
        seeds = range(cal.STAGE_SEED0[stage], cal.STAGE_SEED0[stage] + cal.DEFAULT_RUNS[stage])
        assert all(s in cal.TRAINING_SEEDS and s < 2900 for s in seeds), stage
        assert not any(s in held for s in seeds for held in cal.HELD_OUT), stage
    assert any(700000 in held and 700999 in held for held in cal.HELD_OUT)
    assert any(710000 in held and 710999 in held for held in cal.HELD_OUT)
