"""Filaments: Gaussian puff concentration, advection, dropping, dispersion independent of dt;
the batched advection against filaments moved one at a time."""

import math

import numba
import numpy as np
import pytest

from cptlogs.sim.flowfield import velocity_at
from cptlogs.sim.plume import AdvectParams, advect, advect_work, concentration, release
from cptlogs.sim.rng import kernel_state, normal_pair


def _one(x, y, t_release):
    return np.array([x]), np.array([y]), np.array([t_release])


def test_concentration_of_one_filament_hand_computed():
    fx, fy, ft = _one(10.0, 0.0, 0.0)
    r0_sq, gamma, q = 0.001, 0.001, 2.0
    t = 9.0  # r^2 = 0.001 + 0.009 = 0.01, r = 0.1 m
    peak = q / ((2 * math.pi) ** 1.5 * 0.1**3)
    assert concentration(fx, fy, ft, 1, t, 10.0, 0.0, r0_sq, gamma, q, 8.0) == pytest.approx(peak)
    at = concentration(fx, fy, ft, 1, t, 10.0, 0.2, r0_sq, gamma, q, 8.0)
    assert at == pytest.approx(peak * math.exp(-0.5 * 0.04 / 0.01))
    # beyond the cutoff (3 radii here) the filament is skipped
    assert concentration(fx, fy, ft, 1, t, 10.0, 0.31, r0_sq, gamma, q, 3.0) == 0.0


def test_sum_over_filaments_and_only_the_live_ones():
    fx, fy, ft = np.array([0.0, 1.0, 5.0]), np.zeros(3), np.zeros(3)
    one = concentration(fx[:1], fy[:1], ft[:1], 1, 0.0, 0.5, 0.0, 0.04, 0.0, 1.0, 8.0)
    two = concentration(fx, fy, ft, 2, 0.0, 0.5, 0.0, 0.04, 0.0, 1.0, 8.0)
    assert two == pytest.approx(2 * one)


def test_release_grows_the_arrays():
    fx, fy, ft = np.empty(1), np.empty(1), np.empty(1)
    fx, fy, ft, n = release(fx, fy, ft, 0, 20.0, 0.0, 0.0)
    fx, fy, ft, n = release(fx, fy, ft, n, 21.0, 1.0, 0.5)
    assert n == 2 and fx.shape[0] >= 2
    assert list(fx[:2]) == [20.0, 21.0] and list(ft[:2]) == [0.0, 0.5]


def test_advection_without_dispersion_and_dropping():
    u = np.full((3, 3), 1.0)
    v = np.full((3, 3), 0.5)
    fx, fy, ft = np.array([10.0, 99.995, 50.0]), np.array([0.0, 0.0, 49.999]), np.zeros(3)
    s = kernel_state(np.random.default_rng(0))
    ap = AdvectParams(dt_s=0.01, step_sd_m=0.0, x_min_m=0.0, x_max_m=100.0, y_min_m=-50.0,
                      y_max_m=50.0, dx_m=50.0, dy_m=50.0)
    n, _, _ = advect(fx, fy, ft, 3, u, v, ap, s, *advect_work(3))
    assert n == 1  # the second left through x = 100, the third through y = 50
    assert (fx[0], fy[0]) == pytest.approx((10.01, 0.005))


@numba.njit
def _spread(n_fil, t_end, dt, step_sd, s):
    u = np.zeros((3, 3))
    v = np.zeros((3, 3))
    fx = np.zeros(n_fil)
    fy = np.zeros(n_fil)
    ft = np.zeros(n_fil)
    ap = AdvectParams(dt, step_sd, -1e3, 1e3, -1e3, 1e3, 1e3, 1e3)
    work, cells = advect_work(n_fil)
    for _ in range(round(t_end / dt)):
        advect(fx, fy, ft, n_fil, u, v, ap, s, work, cells)
    return fx, fy


@pytest.mark.parametrize("dt", [0.01, 0.04])
def test_dispersion_spread_is_sigma_sqrt_t_whatever_dt(dt):
    sigma, t_end = 0.2, 20.0
    fx, fy = _spread(4000, t_end, dt, sigma * math.sqrt(dt),
                     kernel_state(np.random.default_rng(5)))
    expected = sigma * math.sqrt(t_end)
    assert fx.std() == pytest.approx(expected, rel=0.05)
    assert fy.std() == pytest.approx(expected, rel=0.05)


def _advect_one_at_a_time(fx, fy, ft, n, u, v, ap, s):
    """The step's definition: slot by slot, the next normal pair each; a filament outside
    is replaced by the last live one, which is taken next."""
    i = 0
    while i < n:
        ue, vn = velocity_at(u, v, fx[i], fy[i], ap.x_min_m, ap.y_min_m, ap.dx_m, ap.dy_m)
        ex, ey = normal_pair(s)
        x = fx[i] + ue * ap.dt_s + ap.step_sd_m * ex
        y = fy[i] + vn * ap.dt_s + ap.step_sd_m * ey
        if x < ap.x_min_m or x > ap.x_max_m or y < ap.y_min_m or y > ap.y_max_m:
            n -= 1
            fx[i], fy[i], ft[i] = fx[n], fy[n], ft[n]
            continue
        fx[i], fy[i] = x, y
        i += 1
    return n


@pytest.mark.parametrize("seed", range(4))
def test_batched_advection_is_one_at_a_time_bit_for_bit(seed):
    """Many filaments leave through every edge in every step (runs of them, the last slot,
    in the end all): the same positions, order and random state as one at a time."""
    rng = np.random.default_rng(seed)
    ap = AdvectParams(dt_s=0.5, step_sd_m=0.7, x_min_m=0.0, x_max_m=100.0, y_min_m=-50.0,
                      y_max_m=50.0, dx_m=5.0, dy_m=5.0)
    u = rng.normal(2.0, 1.5, (21, 21))
    v = rng.normal(0.0, 1.5, (21, 21))
    n = 300
    edge = rng.choice([0.0, 100.0], n)
    fx = np.where(rng.random(n) < 0.5, edge + rng.normal(0.0, 1.0, n), rng.uniform(0, 100, n))
    fy = np.clip(rng.normal(0.0, 30.0, n), -50.0, 50.0)
    fx = np.clip(fx, 0.0, 100.0)
    fx[-20:] = 100.0  # a run of leavers in the last slots
    ft = np.arange(n, dtype=float)
    s = kernel_state(rng)
    ref = (fx.copy(), fy.copy(), ft.copy(), s.copy())
    work, cells = advect_work(1)  # too small: advect grows it
    n_ref, dropped = n, []
    for step in range(100):
        if step == 60:  # then a flood: whole runs of them leave at once, finally all
            u[:] = 60.0
        before = n
        n, work, cells = advect(fx, fy, ft, n, u, v, ap, s, work, cells)
        n_ref = _advect_one_at_a_time(*ref[:3], n_ref, u, v, ap, ref[3])
        assert n == n_ref
        for got, want in zip((fx, fy, ft), ref[:3], strict=True):
            assert np.array_equal(got[:n], want[:n])
        assert np.array_equal(s, ref[3])
        dropped.append(before - n)
    assert n == 0 and sum(d > 0 for d in dropped[:60]) > 30 and max(dropped) > 50
