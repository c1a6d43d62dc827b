"""The likelihood calibration refuses held-out seeds, scores as documented and keeps its
incumbent unless a candidate beats it beyond the sampling noise."""

import math

import numpy as np
import pandas as pd
import pytest

from cptlogs.replay.likelihood import LikelihoodParams
from cptlogs.sim.calibrate_likelihood import (
    GRIDS,
    calibrate,
    check_training,
    choose,
    improvement_bound,
    main,
    objective,
    outcome_row,
    stats,
)


@pytest.mark.parametrize("seed", [1000, 7019, 90000, 500000, 1999, 3000])
def test_only_training_seeds_are_accepted(seed):
    with pytest.raises(ValueError, match="are not training seeds"):
        check_training([2800, seed])
    assert check_training(range(2998, 3000)) == [2998, 2999]


def test_objective_and_outcome_by_hand():
    siz = {"valid": 0.9, "error_m": 2.0, "ident_s": 100.0}
    # 20 s later than 1.1 x 100 s costs 0.2, a 1.5 m mean error 0.03
    s = {"valid": 0.95, "error_m": 1.5, "ident_s": 130.0}
    assert objective(s, siz) == pytest.approx(0.95 - 0.03 - 0.2)
    src = type("Src", (), {"x_m": 20.0, "y_m": 0.0})
    row = outcome_row(True, 150.0, 23.0, 4.0, src, approach_s=100.0)
    assert row == {"outcome": "valid", "error_m": 5.0, "ident_time_s": 50.0}
    assert outcome_row(True, 50.0, 40.0, 0.0, src, 100.0)["outcome"] == "spurious"
    assert math.isnan(outcome_row(True, 50.0, 21.0, 0.0, src, 100.0)["ident_time_s"])
    assert outcome_row(False, math.nan, math.nan, math.nan, None, math.nan)["outcome"] == "none"


def test_every_grid_holds_the_current_defaults():
    # the incumbent of every stage: a rerun from the defaults must be able to confirm them
    defaults = LikelihoodParams()
    assert (defaults.kappa_m2ps, defaults.p_false, defaults.obs_period_s) == (2.0, 0.07, 3.0)
    missing = [(stage, name) for stage, grid in GRIDS.items()
               for name, values in grid.items() if getattr(defaults, name) not in values]
    assert missing == []


def _outcomes(errors, outcome="valid"):
    n = len(errors)
    return pd.DataFrame({"seed": range(2800, 2800 + n), "outcome": [outcome] * n,
                         "error_m": errors, "ident_time_s": [100.0] * n})


# 80 missions whose errors spread over 0.5-8 m; SIZ_M declares at 100 s on all of them
SPREAD = list(np.linspace(0.5, 8.0, 80))
SIZ = _outcomes([2.0] * 80)
INCUMBENT = (2.0, 0.07, 3.0)
NAMES = ["kappa_m2ps", "p_false", "obs_period_s"]


def test_a_candidate_better_on_every_mission_replaces_the_incumbent():
    # 0.1 m nearer on every mission is 0.002 in the objective in every paired resample,
    # while the missions' own spread (SD of the mean error ~0.24 m) is far larger
    outcomes = {INCUMBENT: _outcomes(SPREAD),
                (2.5, 0.07, 3.0): _outcomes([e - 0.1 for e in SPREAD]),
                (1.75, 0.07, 3.0): _outcomes([e + 0.3 for e in SPREAD])}
    chosen, line = choose(outcomes, SIZ, INCUMBENT, NAMES, np.random.default_rng(0))
    assert chosen == (2.5, 0.07, 3.0)
    assert line.startswith("chosen: {'kappa_m2ps': 2.5, 'p_false': 0.07, 'obs_period_s': 3.0}")
    assert "97.50 % bound of the difference -0.002" in line  # 0.05 over the 2 others


def test_an_edge_within_the_noise_keeps_the_incumbent():
    # the candidate is 1 m better on 41 missions and 1 m worse on 39: 0.025 m better on
    # average, 0.0005 in the objective, against a paired SD of the mean of 0.11 m
    shift = np.where(np.arange(80) % 2 == 0, -1.0, 1.0)
    shift[[1, 3]] = -1.0
    outcomes = {INCUMBENT: _outcomes(SPREAD), (2.0, 0.085, 3.0): _outcomes(SPREAD + shift)}
    assert stats(outcomes[(2.0, 0.085, 3.0)])["error_m"] < stats(outcomes[INCUMBENT])["error_m"]
    chosen, line = choose(outcomes, SIZ, INCUMBENT, NAMES, np.random.default_rng(0))
    assert chosen == INCUMBENT
    assert line.startswith("kept: {'kappa_m2ps': 2.0, 'p_false': 0.07, 'obs_period_s': 3.0}, "
                           "the best within the sampling noise: {'kappa_m2ps': 2.0, "
                           "'p_false': 0.085")
    # and the incumbent with the best objective stays without a bootstrap
    outcomes[(2.0, 0.085, 3.0)] = _outcomes([e + 1.0 for e in SPREAD])
    assert choose(outcomes, SIZ, INCUMBENT, NAMES, np.random.default_rng(0))[1].startswith(
        "kept: {'kappa_m2ps': 2.0, 'p_false': 0.07, 'obs_period_s': 3.0} (the largest objective")


def test_siz_m_is_resampled_with_the_candidates():
    # the candidate declares at 170 s on every mission, the incumbent at 100 s; the
    # candidate's penalty is 0.01 x (170 - 1.1 x SIZ_M's mean time of the same resample):
    # 0.49 at SIZ_M's 110 s over all missions, more where the resample's SIZ_M is faster
    # (its mean has an SD of 1.1 s: about 0.51 at the 95 % bound), never less than 0.44
    late = _outcomes([1.0] * 80).assign(ident_time_s=170.0)
    siz = _outcomes([2.0] * 80).assign(ident_time_s=np.where(np.arange(80) < 40, 100.0, 120.0))
    bound = improvement_bound(_outcomes([1.0] * 80), late, siz, np.random.default_rng(0), 0.05)
    assert 0.50 < bound < 0.53


def test_the_bound_needs_the_same_missions():
    other = _outcomes(SPREAD).assign(seed=range(2900, 2980))
    with pytest.raises(ValueError, match="were not replayed on the same missions"):
        improvement_bound(_outcomes(SPREAD), other, SIZ, np.random.default_rng(0), 0.05)
    with pytest.raises(ValueError, match="were not replayed on the same missions"):
        improvement_bound(_outcomes(SPREAD), _outcomes(SPREAD), other,
                          np.random.default_rng(0), 0.05)


def test_a_grid_without_the_defaults_is_refused_before_any_replay():
    with pytest.raises(ValueError, match=r"likelihood: the grid .* does not hold the current "
                                         r"\{'p_false': 0.07\}"):
        calibrate([], {"p_false": (0.085, 0.1)}, LikelihoodParams(), np.random.default_rng(0))


@pytest.mark.parametrize("seeds", ["500000:500010", "2990:3010", "2800-2880"])
def test_the_command_refuses_bad_seeds_in_one_line(seeds, tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--missions", str(tmp_path / "missions"), "--seeds", seeds])
    assert exit_info.value.code == 2
    assert f"--seeds {seeds}: " in capsys.readouterr().err
    assert not (tmp_path / "missions").exists()
