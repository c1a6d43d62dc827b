"""Whole runs: determinism, records, snapshots, and the fidelity checks of the simulator."""

import math

import numpy as np
import pandas as pd
import pytest

from cptlogs.sim.errors import SimError
from cptlogs.sim.flowfield import interior_step, set_boundary, velocity_at
from cptlogs.sim.params import SimParams
from cptlogs.sim.run import FLOW_COLUMNS, run, simulate

SHORT = SimParams(t_max_s=40.0, spinup_s=20.0)


def test_a_run_is_a_function_of_params_and_seed():
    a, b, c = run(SHORT, 4), run(SHORT, 4), run(SHORT, 5)
    for name in ("x_m", "y_m", "heading_deg", "flow_east_mps", "chem_v", "mode"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert not np.array_equal(a.flow_east_mps, c.flow_east_mps)
    assert np.array_equal(simulate(SHORT, np.random.default_rng(4)).chem_v, a.chem_v)


def test_records_are_consistent():
    r = run(SHORT, 1)
    assert len(r.t_s) == 4001 and r.t_s[1] == pytest.approx(0.01)
    assert (r.x_m[0], r.y_m[0]) == (80.0, -30.0)
    assert r.heading_deg.min() >= 0.0 and r.heading_deg.max() < 360.0
    assert r.speed_mps.max() <= 2.6 + 1e-9
    assert np.array_equal(r.nav_x_m, r.x_m)  # no position noise by default
    assert r.mode_names()[0] == "find"
    first_hit = np.argmax(r.hits)
    if r.hits.any():
        assert r.mode_names()[first_hit] == "track_in"


def test_position_noise_is_on_the_nav_fix_only():
    r = run(SimParams(t_max_s=5.0, spinup_s=5.0, pos_sigma_m=0.5), 2)
    assert np.std(r.nav_x_m - r.x_m) == pytest.approx(0.5, rel=0.1)


def test_navigation_error_is_a_slow_offset_of_the_nav_fix():
    r = run(SimParams(t_max_s=20.0, spinup_s=5.0, nav_drift_sigma_m=2.0), 2)
    e = np.hypot(r.nav_x_m - r.x_m, r.nav_y_m - r.y_m)
    assert e.max() > 0.0
    # tau = 1000 s: over 20 s it moves by about 2 sqrt(2 * 20 / 1000) = 0.4 m, a step by
    # about 2 sqrt(2 dt / tau) = 9 mm
    assert np.abs(np.diff(r.nav_x_m - r.x_m)).max() < 0.05
    assert np.array_equal(run(SimParams(t_max_s=20.0, spinup_s=5.0), 2).nav_x_m,
                          run(SimParams(t_max_s=20.0, spinup_s=5.0), 2).x_m)


def test_snapshots_hold_every_live_filament():
    r = run(SHORT, 1, snapshot_every_s=10.0)
    snaps = r.snapshots
    assert sorted(snaps.t_s.unique()) == pytest.approx([0.0, 10.0, 20.0, 30.0, 40.0])
    assert snaps.x_m.between(0, 100).all() and snaps.y_m.between(-50, 50).all()
    # radius r^2 = r0^2 + gamma age, age at most spin-up + t
    r2 = snaps.r_m**2 - 0.001
    assert r2.min() >= -1e-12 and (r2 / SHORT.gamma_m2ps <= 20.0 + snaps.t_s + 1e-9).all()
    # 5 filaments per second: about 100 released in the 20 s spin-up, none left the area yet
    assert (snaps.t_s == 0.0).sum() == pytest.approx(100, abs=1)


def grids(flow, n=21):
    """The flow snapshots as (times, u, v) with u[m, i, j] at node (x_min + 5 i, y_min + 5 j)."""
    times = np.unique(flow.t_s)
    shape = (len(times), n, n)
    return (times, flow.east_mps.to_numpy().reshape(shape),
            flow.north_mps.to_numpy().reshape(shape))


def test_flow_snapshots_of_a_uniform_mean_flow_are_the_mean_at_every_node():
    r = run(SimParams(t_max_s=4.0, spinup_s=2.0, noise_g_mps05=0.0), 1, snapshot_every_s=2.0)
    flow = r.flow_snapshots
    assert tuple(flow.columns) == FLOW_COLUMNS and len(flow) == 3 * 21 * 21
    assert sorted(flow.t_s.unique()) == sorted(r.snapshots.t_s.unique()) == [0.0, 2.0, 4.0]
    assert sorted(flow.x_m.unique()) == pytest.approx(np.arange(0.0, 101.0, 5.0).tolist())
    assert sorted(flow.y_m.unique()) == pytest.approx(np.arange(-50.0, 51.0, 5.0).tolist())
    assert not flow.duplicated(["t_s", "x_m", "y_m"]).any()
    assert (flow.east_mps == 1.0).all() and (flow.north_mps == 0.0).all()
    assert run(SimParams(t_max_s=4.0, spinup_s=2.0), 1).flow_snapshots is None


def test_flow_snapshots_are_the_field_step_by_step_and_what_the_vehicle_sampled():
    """Snapshots every step of a short run (no spin-up, exact ADCP): the first is the
    initial field (uniform mean interior, noisy boundary); each next one is the explicit
    update of the one before (cptlogs.sim.flowfield) with the boundary linear between its corners;
    and at each step the bilinear flow at the vehicle is what its ADCP measured."""
    r = run(SimParams(t_max_s=0.3, spinup_s=0.0, flow_dir_sigma_deg=0.0), 2,
            snapshot_every_s=0.01)
    times, u, v = grids(r.flow_snapshots)
    assert len(times) == len(r.t_s) == 31 and times == pytest.approx(r.t_s)
    assert (u[0, 1:-1, 1:-1] == 1.0).all() and (v[0, 1:-1, 1:-1] == 0.0).all()
    assert np.ptp(u[0, 0, :]) > 0.01  # the boundary holds the corner noise from the start
    for k in range(len(times) - 1):
        un, vn = u[k].copy(), v[k].copy()
        interior_step(u[k], v[k], un, vn, 0.01, 5.0, 5.0, 5.0)
        np.testing.assert_allclose(u[k + 1, 1:-1, 1:-1], un[1:-1, 1:-1], rtol=0, atol=1e-13)
        np.testing.assert_allclose(v[k + 1, 1:-1, 1:-1], vn[1:-1, 1:-1], rtol=0, atol=1e-13)
        ub, vb = np.zeros((21, 21)), np.zeros((21, 21))
        corners = np.zeros((8, 2))
        for c, (i, j) in enumerate([(0, 0), (-1, 0), (0, -1), (-1, -1)]):
            corners[2 * c, 0] = u[k + 1, i, j] - 1.0
            corners[2 * c + 1, 0] = v[k + 1, i, j]
        set_boundary(ub, vb, 1.0, 0.0, corners)
        for field, expected in ((u[k + 1], ub), (v[k + 1], vb)):
            for edge in (np.s_[0, :], np.s_[-1, :], np.s_[:, 0], np.s_[:, -1]):
                np.testing.assert_allclose(field[edge], expected[edge], rtol=0, atol=1e-13)
    for k in range(len(times)):
        east, north = velocity_at(u[k], v[k], r.x_m[k], r.y_m[k], 0.0, -50.0, 5.0, 5.0)
        assert (east, north) == pytest.approx((r.flow_east_mps[k], r.flow_north_mps[k]),
                                              abs=1e-12)


def test_snapshots_change_nothing_else():
    plain, snapped = run(SHORT, 6), run(SHORT, 6, snapshot_every_s=5.0)
    for name in ("x_m", "flow_east_mps", "chem_v", "mode"):
        assert np.array_equal(getattr(plain, name), getattr(snapped, name)), name
    pd.testing.assert_frame_equal(run(SHORT, 6, snapshot_every_s=5.0).flow_snapshots,
                                  snapped.flow_snapshots)


def test_bad_arguments():
    with pytest.raises(SimError, match="seed must be a non-negative integer"):
        run(SHORT, -1)
    with pytest.raises(SimError, match="snapshot interval must be a positive number"):
        run(SHORT, 1, snapshot_every_s=0.0)


def test_lateral_spread_and_meander_grow_with_distance():
    """Fidelity: meander is small near the source and large tens of metres down-flow."""
    spread, meander = {}, {}
    for seed in (0, 1):
        r = run(SimParams(t_max_s=200.0), seed, observe=True, snapshot_every_s=5.0)
        snaps = r.snapshots
        down = snaps.x_m - 20.0
        for lo in (0, 10, 25, 50):
            sel = snaps[(down >= lo) & (down < lo + 5)]
            spread.setdefault(lo, []).append(sel.y_m.std())
            meander.setdefault(lo, []).append(sel.groupby("t_s").y_m.mean().std())
    s = {lo: np.mean(v) for lo, v in spread.items()}
    m = {lo: np.mean(v) for lo, v in meander.items()}
    assert s[0] < s[10] < s[25] < s[50]
    assert m[0] < 1.0 and m[50] > 3 * m[0] and m[50] > 2.5


def test_finds_traces_and_declares_in_most_seeds():
    """Fidelity: from (80, -30) the vehicle finds the plume, traces it and declares."""
    found = near = valid = 0
    for seed in range(4):
        r = run(SimParams(), seed)
        assert 300 <= r.n_hits <= 20000  # paper Fig. 6(a): 4066 in one run
        assert 3 <= len(r.lcdps) <= 60  # paper Fig. 6(a): 38
        found += bool(r.hits[: round(120 / r.params.dt_s)].any())
        near += math.isfinite(r.first_time_within_s(10.0))
        valid += r.declared and r.error_m <= 10.0
    assert found >= 3 and near >= 3 and valid >= 3  # seed 1 meets the plume at 133 s
