"""Filaments: Gaussian puff concentration, advection, dropping, dispersion independent of dt."""

import math

import numba
import numpy as np
import pytest

from cptlogs.sim.plume import AdvectParams, advect, concentration, release
from cptlogs.sim.rng import kernel_state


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
    n = advect(fx, fy, ft, 3, u, v, ap, s)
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
    for _ in range(round(t_end / dt)):
        advect(fx, fy, ft, n_fil, u, v, ap, s)
    return fx, fy


@pytest.mark.parametrize("dt", [0.01, 0.04])
def test_dispersion_spread_is_sigma_sqrt_t_whatever_dt(dt):
    sigma, t_end = 0.2, 20.0
    fx, fy = _spread(4000, t_end, dt, sigma * math.sqrt(dt),
                     kernel_state(np.random.default_rng(5)))
    expected = sigma * math.sqrt(t_end)
    assert fx.std() == pytest.approx(expected, rel=0.05)
    assert fy.std() == pytest.approx(expected, rel=0.05)
