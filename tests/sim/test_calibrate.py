"""The calibration's objectives and target checks, on hand-made per-run tables."""

import math

import numpy as np
import pandas as pd
import pytest

from cptlogs.evaluation.fidelity import ObserveRun
from cptlogs.sim import calibrate as cal
from cptlogs.sim.params import SimParams


def _runs(errors, idents, outcomes=None, **extra):
    n = len(errors)
    frame = pd.DataFrame({"seed": range(2000, 2000 + n),
                          "outcome": outcomes or ["valid"] * n, "error_m": errors,
                          "ident_time_s": idents, "total_time_s": [300.0] * n})
    for name, values in extra.items():
        frame[name] = values
    return frame


def test_flow_objective_is_zero_on_the_papers_range():
    runs = _runs([1.0] * 3, [100.0] * 3, flow_p05_mps=[0.80, 0.86, 0.90],
                 flow_p95_mps=[1.10, 1.17, 1.30])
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


def test_observe_runs_of_a_watch_table():
    """The calibration's observe runs reach the fidelity table as one ObserveRun each."""
    watch = pd.DataFrame({"seed": [700000, 700001], "total_time_s": [1000.0, 999.5],
                          "n_lcdps": [30, 40], "n_hits": [3000, 10000]})
    assert cal.observe_runs_of(watch) == [ObserveRun(700000, 1000.0, 3000, 30),
                                          ObserveRun(700001, 999.5, 10000, 40)]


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


def _observe_runs(hits, lcdps):
    return pd.DataFrame({"seed": range(2400, 2400 + len(hits)), "n_hits": hits,
                         "n_lcdps": lcdps})


def test_improvement_bound_of_a_batch_against_itself_is_zero():
    batch = cal.Batch(_observe_runs([1000, 3000, 5000, 2000], [20, 30, 40, 25]))
    rng = np.random.default_rng(1)
    assert cal.improvement_bound("plume", batch, batch, rng, 0.05, resamples=50) == 0.0


def test_improvement_bound_finds_a_candidate_that_is_better_on_every_seed():
    # every seed: the incumbent's hits are a factor e below the paper's, the candidate's
    # on it, so every paired resample improves the objective by ln(e)^2 = 1
    rng = np.random.default_rng(2)
    incumbent = cal.Batch(_observe_runs([4066 / math.e] * 10, [38] * 10))
    candidate = cal.Batch(_observe_runs([4066] * 10, [38] * 10))
    bound = cal.improvement_bound("plume", incumbent, candidate, rng, 0.05, resamples=50)
    assert bound == pytest.approx(-1.0)


def test_improvement_bound_refuses_batches_of_different_seeds():
    one = cal.Batch(_observe_runs([4066] * 3, [38] * 3))
    other = cal.Batch(one.runs.assign(seed=[2500, 2501, 2502]))
    with pytest.raises(ValueError, match="did not run on the same seeds"):
        cal.improvement_bound("plume", one, other, np.random.default_rng(3), 0.05)


def _fake_evaluate(hits_of):
    """An ``evaluate`` whose observe runs draw hits around ``hits_of(gamma)``, seeded by
    the seed (common random numbers, as the simulator's runs are)."""
    def evaluate(pool, workers, params, seeds, observe, held_out=False):
        noise = [np.random.default_rng(seed).lognormal(0.0, 0.5) for seed in seeds]
        hits = [hits_of(params.gamma_m2ps) * n * np.random.default_rng(
            [seed, round(1e6 * params.gamma_m2ps)]).lognormal(0.0, 0.3)
            for seed, n in zip(seeds, noise, strict=True)]
        return pd.DataFrame({"seed": list(seeds), "n_hits": hits, "n_lcdps": [38] * len(seeds)})
    return evaluate


def test_a_stage_keeps_its_incumbent_when_the_best_is_better_by_noise_alone(monkeypatch):
    monkeypatch.setattr(cal, "evaluate", _fake_evaluate(lambda gamma: 4066.0))
    printed = []
    base = SimParams(gamma_m2ps=0.003)
    for seed in range(5):  # whichever candidate the noise favours, the incumbent stays
        chosen = cal.calibrate_stage(None, 1, "plume", base, 12, np.random.default_rng(seed),
                                     echo=printed.append)
        assert chosen == {"gamma_m2ps": 0.003}
    assert any("within the sampling noise" in line for line in printed)


def test_a_stage_switches_to_a_candidate_better_beyond_the_noise(monkeypatch):
    monkeypatch.setattr(cal, "evaluate", _fake_evaluate(
        lambda gamma: 4066.0 if gamma == 0.001 else 1000.0))
    printed = []
    chosen = cal.calibrate_stage(None, 1, "plume", SimParams(gamma_m2ps=0.003), 12,
                                 np.random.default_rng(0), echo=printed.append)
    assert chosen == {"gamma_m2ps": 0.001}
    assert printed[-1].startswith("  chosen: {'gamma_m2ps': 0.001}")


def test_a_stage_refuses_an_incumbent_its_grid_does_not_hold():
    with pytest.raises(ValueError, match="does not hold the current"):
        cal.calibrate_stage(None, 1, "plume", SimParams(gamma_m2ps=0.002), 12,
                            np.random.default_rng(0))


def test_every_parameter_is_set_by_one_stage():
    # two stages setting one parameter with different objectives need not converge
    names = [name for grid in cal.GRIDS.values() for name in grid]
    assert len(names) == len(set(names))


def test_a_start_is_read_from_name_value_pairs_of_the_grids():
    assert cal.parse_start("gain_v_m3=0.04, d_leaf_m=9".replace(" ", "")) == {
        "gain_v_m3": 0.04, "d_leaf_m": 9.0}
    assert cal.parse_start("") == {}
    with pytest.raises(ValueError, match="'lam_s' is not set by any stage"):
        cal.parse_start("lam_s=4")
    with pytest.raises(ValueError, match=r"gain_v_m3=0.05 is not in its grid \(0.1, 0.04, 0.02\)"):
        cal.parse_start("gain_v_m3=0.05")
    with pytest.raises(SystemExit):
        cal.main(["--start", "gain_v_m3=abc"])
