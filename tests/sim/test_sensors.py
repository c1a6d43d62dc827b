"""Sensors: fluorometer response, volts and noise floor, ADCP direction noise, nav fix and
navigation error."""

import math

import numba
import numpy as np
import pytest

from cptlogs.sim.rng import kernel_state, normal_pair
from cptlogs.sim.sensors import (
    adcp,
    fluorometer_v,
    nav_drift_decay,
    nav_drift_init,
    nav_drift_step,
    nav_fix,
    response_blend,
    sensor_response,
)


@numba.njit
def _volts(conc, n, noise_v, s):
    out = np.empty(n)
    for i in range(n):
        out[i] = fluorometer_v(conc, 1.0, 5.0, noise_v, s)
    return out


@numba.njit
def _adcp(n, sigma, s):
    out = np.empty((n, 2))
    for i in range(n):
        out[i, 0], out[i, 1] = adcp(1.0, 0.5, sigma, s)
    return out


@numba.njit
def _drift(n, sigma, decay, s):
    out = np.empty((n, 2))
    ex, ey = nav_drift_init(sigma, s)
    for i in range(n):
        out[i, 0], out[i, 1] = ex, ey
        ex, ey = nav_drift_step(ex, ey, sigma, decay, s)
    return out


def test_fluorometer_linear_and_saturating():
    s = kernel_state(np.random.default_rng(0))
    assert fluorometer_v(1.25, 2.0, 5.0, 0.0, s) == 2.5
    assert fluorometer_v(10.0, 2.0, 5.0, 0.0, s) == 5.0
    assert fluorometer_v(0.0, 2.0, 5.0, 0.0, s) == 0.0


def test_sensor_response_is_an_exact_first_order_lag():
    # a unit step in concentration seen through tau = 0.3 s: 1 - exp(-t / tau) after t
    blend = response_blend(0.3, 0.01)
    sensed = 0.0
    for _ in range(30):
        sensed = sensor_response(sensed, 1.0, blend)
    assert sensed == pytest.approx(1.0 - math.exp(-1.0), rel=1e-12)
    assert response_blend(0.0, 0.01) == 1.0
    assert sensor_response(0.7, 0.3, 1.0) == 0.3  # tau = 0: the concentration itself


def test_noise_floor_stays_well_below_the_threshold():
    v = _volts(0.0, 200_000, 0.02, kernel_state(np.random.default_rng(1)))
    assert v.min() >= 0.0 and v.max() < 0.2
    assert v.mean() == pytest.approx(0.02 / math.sqrt(2 * math.pi), rel=0.05)


def test_adcp_keeps_speed_and_adds_direction_noise():
    sigma = math.radians(5.0)
    m = _adcp(50_000, sigma, kernel_state(np.random.default_rng(2)))
    assert np.allclose(np.hypot(m[:, 0], m[:, 1]), math.hypot(1.0, 0.5))
    err = np.arctan2(m[:, 1], m[:, 0]) - math.atan2(0.5, 1.0)
    assert err.mean() == pytest.approx(0.0, abs=0.002)
    assert err.std() == pytest.approx(sigma, rel=0.03)


def test_nav_fix_exact_without_noise():
    s = kernel_state(np.random.default_rng(3))
    assert nav_fix(3.0, -4.0, 0.0, s) == (3.0, -4.0)
    x, y = nav_fix(3.0, -4.0, 0.5, s)
    assert (x, y) != (3.0, -4.0)


def test_nav_drift_step_by_hand():
    # sigma 2 m, decay 0.6: the kick is 2 sqrt(1 - 0.36) = 1.6 m times a unit normal
    s = kernel_state(np.random.default_rng(4))
    nx, ny = normal_pair(s.copy())
    assert nav_drift_step(1.0, -1.0, 2.0, 0.6, s) == pytest.approx(
        (0.6 + 1.6 * nx, -0.6 + 1.6 * ny), rel=1e-12)
    assert nav_drift_decay(1000.0, 0.01) == math.exp(-1e-5)


def test_nav_drift_off_draws_nothing():
    s = kernel_state(np.random.default_rng(5))
    before = s.copy()
    assert nav_drift_init(0.0, s) == (0.0, 0.0)
    assert nav_drift_step(0.3, -0.2, 0.0, 0.9, s) == (0.3, -0.2)
    assert np.array_equal(s, before)


def test_nav_drift_is_stationary_gauss_markov():
    # tau = 1 s at 10 ms: stationary std sigma, autocorrelation exp(-1) one tau apart
    sigma, lag = 1.5, 100
    e = _drift(400_000, sigma, nav_drift_decay(1.0, 0.01), kernel_state(np.random.default_rng(6)))
    assert e.std(axis=0) == pytest.approx([sigma, sigma], rel=0.05)
    for axis in (0, 1):
        x = e[:, axis]
        assert np.corrcoef(x[:-lag], x[lag:])[0, 1] == pytest.approx(math.exp(-1.0), abs=0.04)
