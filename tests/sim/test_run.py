"""Whole runs: determinism, records, snapshots, and the fidelity checks of issue 4."""

import math

import numpy as np
import pytest

from sim.errors import SimError
from sim.params import SimParams
from sim.run import run, simulate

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


def test_snapshots_hold_every_live_filament():
    r = run(SHORT, 1, snapshot_every_s=10.0)
    snaps = r.snapshots
    assert sorted(snaps.t_s.unique()) == pytest.approx([0.0, 10.0, 20.0, 30.0, 40.0])
    assert snaps.x_m.between(0, 100).all() and snaps.y_m.between(-50, 50).all()
    # radius r^2 = r0^2 + gamma age, age at most spin-up + t
    r2 = snaps.r_m**2 - 0.001
    assert r2.min() >= -1e-12 and (r2 / 0.001 <= 20.0 + snaps.t_s + 1e-9).all()
    # 5 filaments per second: about 100 released in the 20 s spin-up, none left the area yet
    assert (snaps.t_s == 0.0).sum() == pytest.approx(100, abs=1)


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
    assert found == 4 and near >= 3 and valid >= 3
