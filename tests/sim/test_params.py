"""Simulation parameters: the paper's defaults, validation and TOML loading."""

import dataclasses

import pytest

from cptlogs.replay.siz import SizParams
from cptlogs.sim.errors import SimError
from cptlogs.sim.params import (
    MAX_FILAMENT_STEPS,
    MAX_FILAMENTS,
    MAX_STEPS,
    SimParams,
    load_params,
    params_from_dict,
)
from cptlogs.sim.run import run


def test_defaults_are_the_papers_section_iii():
    p = SimParams()
    assert (p.dt_s, p.t_max_s, p.release_rate_hz) == (0.01, 1000.0, 5.0)
    assert (p.x_min_m, p.x_max_m, p.y_min_m, p.y_max_m) == (0.0, 100.0, -50.0, 50.0)
    assert (p.source_x_m, p.source_y_m, p.start_x_m, p.start_y_m) == (20.0, 0.0, 80.0, -30.0)
    assert (p.mean_u_mps, p.mean_v_mps, p.threshold_v, p.full_scale_v) == (1.0, 0.0, 0.2, 5.0)
    assert (p.find_speed_mps, p.maintain_speed_mps, p.reacquire_speed_mps) == (2.0, 1.0, 1.4)
    assert (p.return_speed_mps, p.max_speed_mps, p.max_turn_rate_dps) == (2.0, 2.6, 10.0)
    assert (p.grid_n, p.k_m2ps, p.noise_zeta, p.noise_omega_radps) == (21, 10.0, 0.1, 0.2)
    assert (p.r0_sq_m2, p.sigma_mps05) == (0.001, 0.2)  # gamma_m2ps is calibrated
    assert p.siz == SizParams(eps_m=4.0, n_dec=3, n_m=6, n_ini=3, estimate="mean")
    assert p.grid_dx_m == p.grid_dy_m == 5.0
    assert p.lam_steps == 500


def test_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        SimParams().dt_s = 0.02


def test_toml_file_sets_fields_and_siz(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text('t_max_s = 300\nlam_s = 6.5\n[siz]\neps_m = 5.0\nestimate = "upflow"\n')
    p = load_params(path)
    assert (p.t_max_s, p.lam_s, p.lam_steps) == (300, 6.5, 650)
    assert p.siz == SizParams(eps_m=5.0, estimate="upflow")
    assert p.dt_s == 0.01


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("speed = 2\n", r"unknown key\(s\) \['speed'\]"),
        ("[siz]\neps = 4\n", r"unknown key\(s\) \['eps'\] in \[siz\]"),
        ("[siz]\nn_dec = 9\n", r"\[siz\]: n_dec \(9\) must not exceed n_m"),
        ("siz = 3\n", "siz must be a table"),
        ("dt_s = -0.01\n", "dt_s must be > 0"),
        ("dt_s = 2.5\n", "stability limit"),
        ("lam_s = 5.005\n", "whole number of steps"),
        ("find_speed_mps = 3.0\n", r"find_speed_mps must be in \(0, max_speed_mps"),
        ("source_x_m = 120.0\n", "source .* outside the operating area"),
        ('t_max_s = "long"\n', "t_max_s must be a finite number"),
        ("grid_n = 2\n", "grid_n must be an integer >= 3"),
        ("leaves = 3\n", r"leaves must be 2 \(up-flow leaves\) or 4"),
        ("speed_over_ground = 1\n", "speed_over_ground must be true or false"),
        ("t_max_s = \n", "not valid TOML"),
        ("nav_drift_sigma_m = -1.0\n", "nav_drift_sigma_m must be >= 0"),
        ("nav_drift_tau_s = 0.0\n", "nav_drift_tau_s must be > 0"),
        ("nav_drift_tau_s = inf\n", "nav_drift_tau_s must be a finite number"),
    ],
)
def test_bad_parameter_files(tmp_path, text, match):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(SimError, match=match):
        load_params(path)


def test_missing_file(tmp_path):
    with pytest.raises(SimError, match="cannot read simulation parameters"):
        load_params(tmp_path / "none.toml")


def test_json_of_params_reads_back():
    p = SimParams(t_max_s=200.0, siz=SizParams(eps_m=3.0))
    assert params_from_dict(p.to_json()) == p


@pytest.mark.parametrize(("changes", "match"), [
    ({"t_max_s": 1e9}, rf"spinup_s \+ t_max_s = 1e\+09 s at dt_s = 0.01 s is 1e\+11 steps, more "
                       rf"than the limit of {MAX_STEPS} steps"),
    ({"dt_s": 1e-9, "lam_s": 5.0}, r"dt_s = 1e-09 s is 1.12e\+12 steps"),
    ({"release_rate_hz": 1e7}, rf"release_rate_hz = 1e\+07 keeps about 1.41e\+09 filaments alive "
                               rf"\(each lives about 141 s\), more than the limit of "
                               rf"{MAX_FILAMENTS}"),
    ({"release_rate_hz": 300.0, "t_max_s": 18000.0},
     r"1.81e\+06 steps x about 4.24e\+04 filaments alive is 7.69e\+10 filament moves, more than "
     r"the limit of 2e\+09"),
    ({"mean_u_mps": 0.0, "release_rate_hz": 100.0}, r"about 1.12e\+05 filaments alive "
                                                     r"\(each lives about 1.12e\+03 s\)"),
    ({"t_max_s": 2.2e-311}, r"t_max_s must be at least one step dt_s = 0.01 s \(a mission "
                            r"needs a sample\), got 2.2e-311"),
])
def test_runs_that_cannot_fit_are_refused(changes, match):
    with pytest.raises(SimError, match=match):
        dataclasses.replace(SimParams(), **changes)


def test_size_limits_by_hand():
    p = SimParams()
    # defaults: (120 + 1000) / 0.01 steps; filaments cross the 141.4 m diagonal at 1 m/s
    assert p.filament_lifetime_s == pytest.approx(100 * 2**0.5)
    assert (p.spinup_s + p.t_max_s) / p.dt_s < MAX_STEPS
    assert MAX_FILAMENT_STEPS == 2e9
    assert dataclasses.replace(p, t_max_s=MAX_STEPS * p.dt_s - p.spinup_s).t_max_s == 19880.0
    still = dataclasses.replace(p, mean_u_mps=0.0, mean_v_mps=0.0)
    assert still.filament_lifetime_s == 1120.0


def test_params_file_limits_are_errors(tmp_path):
    for text, match in (("dt_s = 1e-9\n", "steps, more than the limit"),
                        ("release_rate_hz = 1e7\n", "filaments alive")):
        path = tmp_path / "p.toml"
        path.write_text(text)
        with pytest.raises(SimError, match=match):
            load_params(path)


def test_snapshots_that_cannot_fit_are_refused():
    # 1120 s / 0.01 s = 112,000 snapshots x 5 filaments/s x 141.4 s lifetime = 7.9e7 rows
    with pytest.raises(SimError, match=r"snapshots every 0.01 s would hold about 7.92e\+07 "
                                       r"filament rows, more than the limit of 10000000"):
        run(SimParams(), seed=0, snapshot_every_s=0.01)


def test_a_parameter_error_keeps_the_parameter_it_is_about():
    with pytest.raises(SimError, match=r"\[siz\]: eps_m must be a positive") as caught:
        params_from_dict({"siz": {"eps_m": -1.0}})
    assert caught.value.option == "eps_m"
    with pytest.raises(SimError, match="declarer 'upflow_cluster': k must be") as caught:
        SimParams(declarer="upflow_cluster", declarer_params={"k": 0})
    assert caught.value.option == "k"
