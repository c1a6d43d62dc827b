"""Sensors: fluorometer response, volts and noise floor, ADCP direction noise, nav fix."""

import math

import numba
import numpy as np
import pytest

from sim.rng import kernel_state
from sim.sensors import adcp, fluorometer_v, nav_fix, response_blend, sensor_response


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
