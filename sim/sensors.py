"""The vehicle's sensors: fluorometer (volts), ADCP (flow with direction noise), nav fix.

All three sample at every simulation step.  The fluorometer responds to the
concentration through a first-order lag (Farrell et al. 2002, eq. (24):
``dc/dt = (C - c) / tau``; none when ``tau = 0``), maps it linearly to volts, adds
white normal noise and clips to ``[0, full_scale]``; the
ADCP rotates the true local flow by a white normal angle (its speed is exact);
the nav fix adds white normal noise to each coordinate (none by default) and a
slowly varying navigation error, a first-order Gauss-Markov process per axis
(:func:`nav_drift_init`, :func:`nav_drift_step`; none by default), what a REMUS's
navigation solution carries between acoustic fixes (``docs/simulator.md``).
"""

import math

import numba

from cptlogs.sim.rng import normal, normal_pair


def response_blend(tau_s: float, dt_s: float) -> float:
    """The per-step weight of :func:`sensor_response` for time constant ``tau_s`` (s)."""
    return 1.0 - math.exp(-dt_s / tau_s) if tau_s > 0 else 1.0


@numba.njit(cache=True, inline="always")
def sensor_response(sensed, conc, blend):
    """The sensed concentration after one step toward ``conc`` (exact first-order lag).

    ``blend``: :func:`response_blend`; 1 means the sensor follows ``conc`` instantly.
    """
    if blend >= 1.0:
        return conc
    return sensed + (conc - sensed) * blend


@numba.njit(cache=True)
def fluorometer_v(conc, gain_v_m3, full_scale_v, noise_v, s):
    """Sensor volts of concentration ``conc`` (units/m^3)."""
    volts = gain_v_m3 * conc + noise_v * normal(s)
    return min(max(volts, 0.0), full_scale_v)


@numba.njit(cache=True)
def adcp(east, north, dir_sigma_rad, s):
    """The measured flow ``(east, north)`` (m/s): the true flow turned by N(0, sigma^2) rad."""
    a = dir_sigma_rad * normal(s)
    c = math.cos(a)
    sn = math.sin(a)
    return east * c - north * sn, east * sn + north * c


@numba.njit(cache=True)
def nav_fix(x, y, sigma_m, s):
    """The measured position (m): true position plus N(0, sigma^2) per axis when sigma > 0."""
    if sigma_m <= 0.0:
        return x, y
    ex, ey = normal_pair(s)
    return x + sigma_m * ex, y + sigma_m * ey


def nav_drift_decay(tau_s: float, dt_s: float) -> float:
    """The per-step decay ``exp(-dt / tau)`` of the navigation error's Gauss-Markov process."""
    return math.exp(-dt_s / tau_s)


@numba.njit(cache=True)
def nav_drift_init(sigma_m, s):
    """The navigation error (m, per axis) at the start: its stationary N(0, sigma^2), none
    (no draw) when ``sigma_m`` is 0."""
    if sigma_m <= 0.0:
        return 0.0, 0.0
    ex, ey = normal_pair(s)
    return sigma_m * ex, sigma_m * ey


@numba.njit(cache=True)
def nav_drift_step(ex, ey, sigma_m, decay, s):
    """The navigation error one step later: exact first-order Gauss-Markov update
    ``e = decay e + sigma sqrt(1 - decay^2) N(0, 1)`` per axis, stationary std ``sigma_m``;
    unchanged (no draw) when ``sigma_m`` is 0."""
    if sigma_m <= 0.0:
        return ex, ey
    kick = sigma_m * math.sqrt(1.0 - decay * decay)
    nx, ny = normal_pair(s)
    return decay * ex + kick * nx, decay * ey + kick * ny
