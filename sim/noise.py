"""Coloured noise at the flow grid's corners: the second-order filter of Farrell et al. 2002.

Each corner's u and v deviation from the mean flow is the output ``x`` of
``G w^2 / (s^2 + 2 zeta w s + w^2)`` driven by unit white noise ``n(t)``:
``x'' = -w^2 x - 2 zeta w x' + G w^2 n``.  It is integrated by
semi-implicit Euler-Maruyama: the white noise enters as the increment
``G w^2 sqrt(dt) N(0, 1)`` on ``x'`` per step, so the stationary variance
``G^2 w / (4 zeta)`` of ``x`` does not depend on ``dt`` (to O(w dt)).  The state
starts from that stationary distribution (``x'`` has variance ``w^2`` times it).
"""

import math

import numba

from cptlogs.sim.rng import normal


def stationary_std_mps(g_mps05: float, zeta: float, omega_radps: float) -> float:
    """Standard deviation (m/s) of the filter output in steady state."""
    return g_mps05 * math.sqrt(omega_radps / (4.0 * zeta)) if zeta > 0 else math.inf


@numba.njit(cache=True)
def noise_init(state, g, zeta, omega, s):
    """Draw every filter's ``(x, x')`` (rows of ``state``, shape (m, 2)) from steady state."""
    std = g * math.sqrt(omega / (4.0 * zeta)) if zeta > 0 else 0.0
    for i in range(state.shape[0]):
        state[i, 0] = std * normal(s)
        state[i, 1] = omega * std * normal(s)


@numba.njit(cache=True)
def noise_step(state, g, zeta, omega, dt, s):
    """Advance every filter of ``state`` (shape (m, 2): ``x``, ``x'``) by ``dt`` seconds.

    Semi-implicit (symplectic) Euler for the oscillator, exact variance scaling
    ``sqrt(dt)`` for the white-noise forcing.
    """
    w2 = omega * omega
    damp = 2.0 * zeta * omega
    kick = g * w2 * math.sqrt(dt)
    for i in range(state.shape[0]):
        xdot = state[i, 1] + dt * (-w2 * state[i, 0] - damp * state[i, 1]) + kick * normal(s)
        state[i, 1] = xdot
        state[i, 0] += dt * xdot
