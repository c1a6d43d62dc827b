"""The filament plume of Farrell et al. 2002: release, advection, dispersion, concentration.

Filaments are puffs of ``q`` units of chemical released at the source at a fixed
rate.  Each step a filament moves with the bilinear flow velocity at its centre
plus a centre-relative random walk of standard deviation ``sigma sqrt(dt)`` per
axis (so the spread after time ``t`` is ``sigma sqrt(t)`` whatever ``dt``), and its
radius is ``r^2 = r0^2 + gamma age``.  Filaments leaving the operating area are
dropped.  The concentration at a point is the sum of 3-D Gaussian puffs
``q / ((2 pi)^(3/2) r^3) exp(-d^2 / (2 r^2))`` (units per m^3).

State: arrays ``fx``, ``fy`` (m) and ``ft`` (release time, s) whose first ``n``
entries are the live filaments; removal swaps the last live filament in.  The step's
constants are an :class:`AdvectParams` record.
"""

import math
from typing import NamedTuple

import numba
import numpy as np

from cptlogs.sim.flowfield import velocities
from cptlogs.sim.rng import normal_pairs

_GAUSS_3D = 1.0 / (2.0 * math.pi) ** 1.5


class AdvectParams(NamedTuple):
    """What one advection step needs: the step ``dt_s``, the dispersion's per-axis
    standard deviation per step ``step_sd_m`` (``sigma sqrt(dt)``), the operating area
    ``[x_min_m, x_max_m] x [y_min_m, y_max_m]`` (the flow grid's origin is its
    ``(x_min_m, y_min_m)`` corner) and the grid spacing ``dx_m``, ``dy_m``."""

    dt_s: float
    step_sd_m: float
    x_min_m: float
    x_max_m: float
    y_min_m: float
    y_max_m: float
    dx_m: float
    dy_m: float


def advect_params(params) -> AdvectParams:
    """The :class:`AdvectParams` of ``params`` (:class:`cptlogs.sim.params.SimParams`)."""
    p = params
    return AdvectParams(float(p.dt_s), p.sigma_mps05 * math.sqrt(p.dt_s), float(p.x_min_m),
                        float(p.x_max_m), float(p.y_min_m), float(p.y_max_m),
                        float(p.grid_dx_m), float(p.grid_dy_m))


@numba.njit(cache=True)
def release(fx, fy, ft, n, x, y, t):
    """Add a filament at ``(x, y)`` released at ``t``; returns the arrays (grown if full) and n."""
    if n == fx.shape[0]:
        fx = _grown(fx, n)
        fy = _grown(fy, n)
        ft = _grown(ft, n)
    fx[n] = x
    fy[n] = y
    ft[n] = t
    return fx, fy, ft, n + 1


@numba.njit(cache=True)
def _grown(a, n):
    out = np.empty(2 * a.shape[0])
    out[:n] = a[:n]
    return out


ADVECT_WORK_ROWS = 8
"""Rows of :func:`advect`'s float scratch (:func:`advect_work`)."""


@numba.njit(cache=True)
def advect_work(capacity):
    """Scratch for :func:`advect` of up to ``capacity`` filaments: a float64 array of
    :data:`ADVECT_WORK_ROWS` rows and an int32 array (both grown by :func:`advect`)."""
    return np.empty((ADVECT_WORK_ROWS, capacity)), np.empty(capacity, dtype=np.int32)


@numba.njit(cache=True)
def advect(fx, fy, ft, n, u, v, ap, s, work, cells):
    """Move the live filaments one step in the flow ``u``, ``v`` and drop those outside the
    area; ``ap``: :class:`AdvectParams`; ``s``: rng state; ``work``, ``cells``: scratch
    (:func:`advect_work`).  Returns the new n and the scratch (grown if it was short).

    The step is that of filaments taken one at a time in slot order, each moved with its
    bilinear velocity and the next :func:`~cptlogs.sim.rng.normal_pair`, a filament outside
    dropped by moving the last live one into its slot (taken next) — bit for bit, in
    passes that vectorise: every velocity, then every normal pair (each filament takes
    exactly one), then every move as if none left; from the first that leaves, the rest
    go one at a time with the pairs already drawn.
    """
    if work.shape[1] < n:
        work, cells = advect_work(fx.shape[0])
    ue, vn, ex, ey, nx, ny = work[0], work[1], work[2], work[3], work[4], work[5]
    velocities(u, v, fx, fy, n, ap.x_min_m, ap.y_min_m, ap.dx_m, ap.dy_m, ue, vn, work[6:],
               cells)
    normal_pairs(s, ex, ey, work[6:], n)
    first = _moved(fx, fy, ue, vn, ex, ey, nx, ny, n, ap)
    fx[:first] = nx[:first]
    fy[:first] = ny[:first]
    return _drop_from(fx, fy, ft, ue, vn, ex, ey, first, n, ap), work, cells


@numba.njit(cache=True, inline="always")
def _outside(x, y, ap):
    """``(x, y)`` is outside the area (without branches, so that loops of it vectorise)."""
    return (x < ap.x_min_m) | (x > ap.x_max_m) | (y < ap.y_min_m) | (y > ap.y_max_m)


@numba.njit(cache=True)
def _moved(fx, fy, ue, vn, ex, ey, nx, ny, n, ap):
    """Every filament moved with the pair of its own slot into ``nx``, ``ny``; returns the
    first slot whose filament leaves the area (``n`` when none does)."""
    out = 0
    for i in range(n):
        x = fx[i] + ue[i] * ap.dt_s + ap.step_sd_m * ex[i]
        y = fy[i] + vn[i] * ap.dt_s + ap.step_sd_m * ey[i]
        nx[i] = x
        ny[i] = y
        out += _outside(x, y, ap)
    if out == 0:
        return n
    first = 0
    while not _outside(nx[first], ny[first], ap):
        first += 1
    return first


@numba.njit(cache=True)
def _drop_from(fx, fy, ft, ue, vn, ex, ey, i, n, ap):
    """The step from slot ``i`` on, one filament at a time (slot ``i`` takes pair ``i``);
    returns the new n."""
    c = i
    while i < n:
        x = fx[i] + ue[i] * ap.dt_s + ap.step_sd_m * ex[c]
        y = fy[i] + vn[i] * ap.dt_s + ap.step_sd_m * ey[c]
        c += 1
        if _outside(x, y, ap):
            n -= 1
            fx[i] = fx[n]
            fy[i] = fy[n]
            ft[i] = ft[n]
            ue[i] = ue[n]
            vn[i] = vn[n]
            continue
        fx[i] = x
        fy[i] = y
        i += 1
    return n


@numba.njit(cache=True)
def concentration(fx, fy, ft, n, t, x, y, r0_sq, gamma, q, cutoff_radii):
    """Concentration (units/m^3) at ``(x, y)`` at time ``t``: the sum over live filaments.

    Filaments farther than ``cutoff_radii`` of their radii are skipped.  A first loop
    (it vectorises) counts the filaments within the cutoff; only when there are some does
    a second add them up, in slot order.
    """
    cut2 = cutoff_radii * cutoff_radii
    near = 0
    for i in range(n):
        d2, r2 = _distance_and_radius_sq(fx[i], fy[i], ft[i], t, x, y, r0_sq, gamma)
        near += d2 < cut2 * r2
    total = 0.0
    if near == 0:
        return total
    for i in range(n):
        d2, r2 = _distance_and_radius_sq(fx[i], fy[i], ft[i], t, x, y, r0_sq, gamma)
        if d2 < cut2 * r2:
            total += q * _GAUSS_3D / (r2 * math.sqrt(r2)) * math.exp(-0.5 * d2 / r2)
    return total


@numba.njit(cache=True, inline="always")
def _distance_and_radius_sq(fx, fy, ft, t, x, y, r0_sq, gamma):
    """A filament's squared distance from ``(x, y)`` and squared radius at ``t``."""
    ddx = fx - x
    ddy = fy - y
    return ddx * ddx + ddy * ddy, r0_sq + gamma * (t - ft)


@numba.njit(cache=True)
def concentration_grid(fx, fy, ft, t, xs, ys, r0_sq, gamma, q, cutoff_radii):
    """:func:`concentration` of all of ``fx, fy, ft`` at every ``(xs[i], ys[j])``: rows are ys."""
    c = np.empty((len(ys), len(xs)))
    for j in range(len(ys)):
        for i in range(len(xs)):
            c[j, i] = concentration(fx, fy, ft, len(fx), t, xs[i], ys[j], r0_sq, gamma, q,
                                    cutoff_radii)
    return c
