"""The likelihood declarer against facts computed by hand (numpy, another quadrature)."""

import math
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from cptlogs.dataset import Mission
from cptlogs.errors import ReplayError
from cptlogs.replay import likelihood_kernel as lk
from cptlogs.replay.likelihood import (
    METHOD,
    LikelihoodParams,
    grid_shape,
    new_state,
    online_vector,
    posterior_maps,
    replay_state,
    with_track_bounds,
)
from cptlogs.replay.method import Streams

from .conftest import times

S = 1_000_000_000  # ns per second
PARAMS = LikelihoodParams(cell_m=0.5, window_s=30.0, release_step_s=0.5, sigma0_m=1.0,
                          sigma_mps05=0.4, kappa_m2ps=2.0, p_false=0.05, min_hits=1,
                          obs_period_s=1.0, flow_period_s=1.0)
BOUNDS = {"x_min_m": 0.0, "x_max_m": 40.0, "y_min_m": -10.0, "y_max_m": 10.0}
BOUNDED = replace(PARAMS, **BOUNDS)


def centres(params):
    """Cell centre coordinates (m) as 2-D arrays indexed [i, j]."""
    nx, ny = grid_shape(params)
    x = params.x_min_m + (np.arange(nx) + 0.5) * params.cell_m
    y = params.y_min_m + (np.arange(ny) + 0.5) * params.cell_m
    return np.meshgrid(x, y, indexing="ij")


def hand_lambda(params, x, y, back, nodes=None):
    """kappa * integral over release ages tau in [0, window] of the 2-D Gaussian density at
    each cell centre, centred on the observation (x, y) minus ``back(tau)`` (the flow's
    displacement over the last tau seconds), variance sigma0^2 + sigma^2 tau.  By default
    the trapezoid rule on 6001 ages; ``nodes="midpoint"``: the midpoint rule at the
    kernel's release step."""
    sx, sy = centres(params)
    if nodes == "midpoint":
        step = params.release_step_s
        tau = (np.arange(params.n_release) + 0.5) * step
        w = np.full(len(tau), step)
    else:
        tau = np.linspace(0.0, params.window_s, 6001)
        w = np.full(len(tau), tau[1])
        w[[0, -1]] *= 0.5
    dx, dy = back(tau)
    var = params.sigma0_m ** 2 + params.sigma_mps05 ** 2 * tau
    lam = np.zeros_like(sx)
    for k in range(len(tau)):
        d2 = (sx - (x - dx[k])) ** 2 + (sy - (y - dy[k])) ** 2
        lam += w[k] * np.exp(-0.5 * d2 / var[k]) / (2 * math.pi * var[k])
    return params.kappa_m2ps * lam


def state_with_flow(params, east, north, until_s, n_rows=10):
    """A fresh state and its ``q``, fed a constant flow every second from 0 to ``until_s``."""
    st = new_state(params, n_rows)
    q = online_vector(params)
    for t in range(until_s + 1):
        lk.flow_sample(st, q, t * S, east, north)
    return st, q


def constant_back(u, v):
    return lambda tau: (u * tau, v * tau)


def test_single_detection_is_the_backtracked_gaussian_computed_by_hand():
    st, q = state_with_flow(BOUNDED, 0.8, 0.3, 100)
    lk.chem_sample(st, q, 100 * S, True, 30.0, 2.0)
    pf = PARAMS.p_false
    for nodes, tol in (("midpoint", 1e-3), (None, 1e-2)):  # the kernel's sum; the integral
        lam = hand_lambda(BOUNDED, 30.0, 2.0, constant_back(0.8, 0.3), nodes)
        expected = np.log1p(-(1 - pf) * np.exp(-lam)) - math.log(pf)
        np.testing.assert_allclose(st.grid, expected, rtol=tol, atol=tol * expected.max())
        post = np.exp(st.grid - st.grid.max())
        hand = np.exp(expected - expected.max())
        np.testing.assert_allclose(post / post.sum(), hand / hand.sum(), rtol=tol, atol=1e-6)
    # the ridge lies up-flow along the flow history: the cell 10 s back beats the
    # cell 10 s down-flow (which no filament could have come from)
    sx, sy = centres(BOUNDED)
    up = np.unravel_index(np.argmin(np.hypot(sx - 22.0, sy + 1.0)), sx.shape)
    down = np.unravel_index(np.argmin(np.hypot(sx - 38.0, sy - 5.0)), sx.shape)
    assert st.grid[up] > 1.0 and st.grid[down] == 0.0


def test_non_detection_lowers_the_posterior_where_a_source_would_have_produced_hits():
    st, q = state_with_flow(BOUNDED, 1.0, 0.0, 100)
    assert not lk.chem_sample(st, q, 100 * S, False, 30.0, 0.0)
    lam = hand_lambda(BOUNDED, 30.0, 0.0, constant_back(1.0, 0.0))
    np.testing.assert_allclose(st.grid, -lam, rtol=1e-2, atol=1e-2 * lam.max())
    sx, sy = centres(BOUNDED)
    upflow = (sx < 29.0) & (np.abs(sy) < 1.0)
    assert (st.grid[upflow] < -0.01).all()
    assert (st.grid[sx > 34.5] == 0.0).all()  # beyond the footprint's 4 sd at age 0
    # after a detection, a miss at the same place later lowers the mass there
    st, q = state_with_flow(BOUNDED, 1.0, 0.0, 100)
    lk.chem_sample(st, q, 100 * S, True, 30.0, 0.0)
    before = st.grid.copy()
    lk.chem_sample(st, q, 101 * S, False, 31.0, 0.0)
    assert (st.grid <= before).all() and (st.grid[upflow] < before[upflow]).all()


def test_a_synthetic_mission_drawn_from_the_model_is_located_within_one_cell():
    """Known source, a meandering flow, a zig-zag track down-flow and up-flow of it; each
    1 s bin is a detection with the model's probability 1 - (1 - p_false) exp(-lam)."""
    rng = np.random.default_rng(11)
    params = replace(BOUNDED, p_declare=0.95, min_hits=5, kappa_m2ps=3.0)
    q = online_vector(params)
    source = (10.25, 0.25)  # a cell centre
    n = 900
    angle = 0.5 * np.sin(2 * math.pi * np.arange(n + 1) / 70.0)
    east, north = np.cos(angle), np.sin(angle)
    grid = np.arange(n + 1.0)  # flow samples every second, held until the next
    disp = np.concatenate([[[0.0, 0.0]], np.cumsum(np.c_[east, north][:-1], axis=0)])
    t = np.arange(40, n)
    track_x = 8.0 + 11.0 * (1 + np.sin(2 * math.pi * t / 230.0))
    track_y = 6.0 * np.sin(2 * math.pi * t / 37.0)
    tau = np.linspace(0.0, params.window_s, 601)
    var = params.sigma0_m ** 2 + params.sigma_mps05 ** 2 * tau
    st = new_state(params, n)
    hits = 0
    for g in range(40):
        lk.flow_sample(st, q, g * S, east[g], north[g])
    for k, tk in enumerate(t):
        lk.flow_sample(st, q, tk * S, east[tk], north[tk])
        bx = disp[tk, 0] - np.interp(tk - tau, grid, disp[:, 0])
        by = disp[tk, 1] - np.interp(tk - tau, grid, disp[:, 1])
        d2 = (track_x[k] - bx - source[0]) ** 2 + (track_y[k] - by - source[1]) ** 2
        lam = params.kappa_m2ps * np.trapezoid(np.exp(-0.5 * d2 / var) / (2 * math.pi * var), tau)
        hit = rng.random() < 1 - (1 - params.p_false) * math.exp(-lam)
        hits += hit
        lk.chem_sample(st, q, tk * S, hit, track_x[k], track_y[k])
    assert hits > 20
    assert st.n[lk.N_DECLARED] == 1
    sx, sy = centres(params)
    mode = np.unravel_index(np.argmax(st.grid), st.grid.shape)
    assert math.hypot(sx[mode] - source[0], sy[mode] - source[1]) <= params.cell_m * 1.5
    row = st.rows[int(st.n[lk.N_ROWS]) - 1]
    assert math.hypot(row[lk.R_EST_X] - source[0], row[lk.R_EST_Y] - source[1]) <= params.cell_m


def test_bins_close_on_their_last_sample_and_a_partial_last_bin_is_never_applied():
    st, q = state_with_flow(replace(BOUNDED, obs_period_s=0.5), 1.0, 0.0, 20)
    for k in range(1, 13):  # 0.1 s samples, hits at 0.3 and 0.4 s
        lk.chem_sample(st, q, 10 * S + k * S // 10, k in (3, 4), 30.0, 0.0)
    assert st.n[lk.N_OBSERVATIONS] == 2 and st.n[lk.N_DETECTIONS] == 1  # 10.5, 11; 11.2 open
    assert st.rows[0, lk.R_T] == pytest.approx(10.5)
    assert st.n[lk.N_HIT_T] == 10 * S + 3 * S // 10


def test_the_flow_history_holds_the_sample_at_each_grid_time_else_the_latest_before():
    st = new_state(BOUNDED, 1)
    q = online_vector(BOUNDED)
    lk.flow_sample(st, q, S // 2, 5.0, 5.0)      # before the first grid time: kept as latest
    lk.flow_sample(st, q, S, 1.0, 0.0)           # exactly at t = 1 s
    lk.flow_sample(st, q, S + S // 2, 9.0, 9.0)  # latest before 2 s
    lk.flow_sample(st, q, 3 * S + 1, 0.0, 2.0)   # after 3 s: 2 s and 3 s hold 9, 9
    assert lk.displacement_at(st, q, S) == (0.0, 0.0)
    assert lk.displacement_at(st, q, 2 * S) == pytest.approx((1.0, 0.0))
    assert lk.displacement_at(st, q, 3 * S + S // 2) == pytest.approx((14.5, 13.5))
    lk.flow_sample(st, q, 4 * S, math.nan, 0.0)  # skipped: 4 s gets the latest (0, 2)
    lk.flow_sample(st, q, 5 * S, 0.0, 0.0)
    assert lk.displacement_at(st, q, 5 * S) == pytest.approx((19.0, 20.0))


def mission(hit_s, end_s=120.0, **kwargs) -> Mission:
    """A 10 Hz mission drifting with a 1 m/s flow east, hits at ``hit_s`` (s)."""
    t = np.round(np.arange(0.0, end_s + 0.05, 0.1), 1)
    value = np.where(np.isin(t, hit_s), 1.0, 0.0)
    x = 30.0 + 0.1 * t
    return Mission.build(
        "m-lk", chem=pd.DataFrame({"time": times(t), "value": value}),
        nav=pd.DataFrame({"time": times(t), "x_m": x, "y_m": np.sin(t / 5.0)}),
        flow=pd.DataFrame({"time": times(t[::10]), "east_mps": np.ones(len(t[::10])),
                           "north_mps": np.zeros(len(t[::10]))}), **kwargs)


def test_the_offline_replay_bounds_the_grid_by_the_track_and_evaluates_every_bin():
    m = mission([50.0, 50.1, 61.3, 70.0, 80.2, 90.0])
    params = replace(PARAMS, min_hits=2, margin_m=10.0, x_max_m=60.0)
    state = replay_state(Streams.of(m), params)
    # track x 30 .. 42 m, y -1 .. 1 m (sin): 20 .. 60 x -11 .. 11 m at 0.5 m
    assert state.grid.shape == (80, 44)
    table = METHOD.replay(Streams.of(m), params).table
    # bins (b - 1, b] s: the hits at 50.0 and 50.1 s are two detections, closed at 50 and
    # 51 s; from then one evaluation per closed bin up to 120 s
    assert list(table.columns) == ["t_eval_s", "declared", "est_x_m", "est_y_m",
                                   *lk.ONLINE_COLUMNS]
    assert len(table) == 70 and table.t_eval_s.iloc[0] == 51.0 and table.t_eval_s.iloc[-1] == 120
    assert table.n_detections.tolist()[:3] == [2, 2, 2] and table.n_detections.iloc[-1] == 6
    assert table.mass.between(0, 1).all() and table.declared.dtype == bool


def test_the_posterior_maps_are_the_replays_own_at_each_evaluation():
    m = mission([50.0, 50.1, 61.3, 70.0, 80.2, 90.0])
    params = replace(PARAMS, min_hits=2, margin_m=10.0)
    streams = Streams.of(m)
    table = METHOD.replay(streams, params).table
    maps = dict(posterior_maps(streams, params, [0, 9, 30, len(table) - 1]))
    assert sorted(maps) == [0, 9, 30, len(table) - 1]
    sx, sy = centres(with_track_bounds(params, streams.x_m, streams.y_m))
    for row, p in maps.items():
        assert p.sum() == pytest.approx(1.0)
        mode = np.unravel_index(np.argmax(p), p.shape)  # the evaluation's mode and mass
        assert (sx[mode], sy[mode]) == (table.mode_x_m[row], table.mode_y_m[row])
        disc = np.hypot(sx - sx[mode], sy - sy[mode]) <= params.radius_m
        assert p[disc].sum() == pytest.approx(table.mass[row], rel=1e-9)
    log_map = replay_state(streams, params).grid  # the map after the last evaluation
    want = np.exp(log_map - log_map.max())
    want[log_map <= log_map.max() - 40] = 0.0  # left out of the normalisation, as evaluate does
    assert maps[len(table) - 1] == pytest.approx(want / want.sum(), rel=1e-12, abs=1e-300)
    assert len(dict(posterior_maps(streams, params, [len(table)]))) == 0  # none that late


@pytest.mark.parametrize(("change", "match"), [
    ({"cell_m": 0.0}, "cell_m must be a finite number > 0"),
    ({"radius_m": math.inf}, "radius_m must be a finite number > 0"),
    ({"p_declare": 1.5}, r"p_declare must be a probability in \(0, 1\]"),
    ({"p_false": 1.0}, r"p_false must be a probability in \(0, 1\)"),
    ({"p_false": 0.0}, r"p_false must be a probability in \(0, 1\)"),
    ({"min_hits": 0}, "min_hits must be an integer in 1"),
    ({"min_hits": 2.5}, "min_hits must be an integer in 1"),
    ({"margin_m": -1.0}, "margin_m must be a finite number >= 0"),
    ({"sigma_mps05": math.nan}, "sigma_mps05 must be a finite number >= 0"),
    ({"window_s": 0.1}, r"window_s \(0.1 s\) must be at least release_step_s"),
    ({"release_step_s": 1e-6}, "release times is more than the limit"),
    ({"obs_period_s": 1e-12}, "shorter than a nanosecond"),
    ({"x_min_m": math.nan}, "x_min_m must be a finite number, got nan"),
    ({"x_min_m": 5.0, "x_max_m": 1.0}, r"x_min_m \(5 m\) must be less than x_max_m \(1 m\)"),
    ({"y_max_m": "north"}, "y_max_m must be a finite number"),
    ({"threshold": math.nan}, "threshold must be a finite number"),
])
def test_bad_parameters_are_refused(change, match):
    with pytest.raises(ReplayError, match=match):
        replace(PARAMS, **change)


def test_a_grid_too_large_unbounded_online_and_a_mission_without_flow_are_refused():
    huge = replace(BOUNDED, x_max_m=2000.0, y_max_m=2000.0)
    with pytest.raises(ReplayError, match=r"4e\+03 x 4.02e\+03 cells, more than the limit"):
        online_vector(huge)
    with pytest.raises(ReplayError, match="inf x 40 cells, more than the limit of 4000000"):
        online_vector(replace(BOUNDED, x_min_m=-1e308, x_max_m=1e308))
    m = mission([50.0])
    with pytest.raises(ReplayError, match="inf x inf cells, more than the limit"):
        METHOD.replay(Streams.of(m), replace(PARAMS, margin_m=1e308))
    with pytest.raises(ReplayError, match="the likelihood grid needs its bounds x_min_m"):
        METHOD.online_init(PARAMS, 1000, S // 100)
    with pytest.raises(ReplayError, match="has no flow stream"):
        Streams.of(Mission.build("m", chem=m.chem, nav=m.nav))
    nowhere = m.nav.assign(x_m=math.nan)
    with pytest.raises(ReplayError, match="no finite nav position to bound the likelihood grid"):
        METHOD.replay(Streams.of(Mission.build("m", chem=m.chem, nav=nowhere, flow=m.flow)),
                      PARAMS)


def test_a_map_with_every_cell_ruled_out_has_no_mode_and_does_not_declare():
    st, q = state_with_flow(replace(BOUNDED, min_hits=1), 1.0, 0.0, 100)
    lk.chem_sample(st, q, 99 * S, True, 30.0, 0.0)
    st.grid[:] = -np.inf
    assert not lk.chem_sample(st, q, 100 * S, False, 30.0, 0.0)
    assert st.rows[1, lk.R_MASS] == 0.0 and np.isnan(st.rows[1, lk.R_EST_X])


def test_a_sweep_of_the_likelihood_method_summarises_every_combination():
    """Parameters left ``None`` (the grid bounds) are part of a combination's key."""
    from cptlogs.replay.methods import get_method
    from cptlogs.replay.sweep import MethodGrid, summarize, sweep

    grid = MethodGrid.parse(get_method("likelihood"), {"kappa_m2ps": "1,2", "min_hits": "1"})
    rows = sweep([mission([50.0, 50.1, 61.3])], grid)
    summary = summarize(rows)
    assert len(rows) == 2 and summary["kappa_m2ps"].tolist() == [1.0, 2.0]
    assert summary["x_min_m"].isna().all() and (summary["missions"] == 1).all()
