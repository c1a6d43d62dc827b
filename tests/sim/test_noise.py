"""Corner noise: the second-order filter's stationary variance, independent of the step."""

import numba
import numpy as np
import pytest

from cptlogs.sim.noise import noise_init, noise_step, stationary_std_mps
from cptlogs.sim.rng import kernel_state


@numba.njit
def _series(g, zeta, omega, dt, n_steps, m, s):
    state = np.zeros((m, 2))
    noise_init(state, g, zeta, omega, s)
    out = np.empty((n_steps, m))
    for k in range(n_steps):
        noise_step(state, g, zeta, omega, dt, s)
        out[k] = state[:, 0]
    return out


def test_stationary_std_formula():
    # G^2 w / (4 zeta) for G = 0.9, w = 0.2, zeta = 0.1: 0.81 * 0.5 = 0.405
    assert stationary_std_mps(0.9, 0.1, 0.2) == pytest.approx(np.sqrt(0.405))


@pytest.mark.parametrize("dt", [0.01, 0.05])
def test_variance_does_not_depend_on_the_step(dt):
    g, zeta, omega = 0.9, 0.1, 0.2
    x = _series(g, zeta, omega, dt, round(2000 / dt), 64, kernel_state(np.random.default_rng(3)))
    expected = stationary_std_mps(g, zeta, omega)
    assert x.std() == pytest.approx(expected, rel=0.08)


def test_spectrum_peaks_near_omega():
    x = _series(0.9, 0.1, 0.2, 0.05, 40000, 16, kernel_state(np.random.default_rng(4)))
    power = (np.abs(np.fft.rfft(x, axis=0)) ** 2).mean(axis=1)
    freq = np.fft.rfftfreq(len(x), d=0.05) * 2 * np.pi
    assert freq[1 + np.argmax(power[1:])] == pytest.approx(0.2, rel=0.15)
