"""The meandering flow field of Farrell et al. 2002 on a coarse regular grid.

The velocity ``(u, v)`` (m/s, east and north) lives on ``n x n`` nodes covering the
operating area; node ``[i, j]`` is at ``x_min + i dx``, ``y_min + j dy``.  Each step:
the corner deviations advance (:mod:`cptlogs.sim.noise`), the boundary is set to the mean
flow plus the corner deviations interpolated linearly along each edge, and the
interior advances by the explicit, central-difference form of
``du/dt = -(u d/dx + v d/dy) u + K/2 (d2/dx2 + d2/dy2) u`` (the same for ``v``).
Between nodes the velocity is bilinear; outside the area the edge value holds.  The
constants are a :class:`FlowParams` record (:func:`flow_params`).
"""

from typing import NamedTuple

import numba
import numpy as np

from cptlogs.sim.noise import noise_init, noise_step
from cptlogs.sim.rng import kernel_state

# Corner order of the noise state rows: (x_min, y_min), (x_max, y_min), (x_min, y_max),
# (x_max, y_max); rows 2c and 2c + 1 are corner c's u and v deviations.
N_CORNERS = 4


class FlowParams(NamedTuple):
    """The flow field's constants: mean flow ``(mean_u_mps, mean_v_mps)``, the corner
    filter's gain ``noise_g_mps05``, damping ``noise_zeta`` and natural frequency
    ``noise_omega_radps``, half the diffusivity ``half_k_m2ps`` (m^2/s), the grid
    spacing ``dx_m``, ``dy_m`` and the step ``dt_s``."""

    mean_u_mps: float
    mean_v_mps: float
    noise_g_mps05: float
    noise_zeta: float
    noise_omega_radps: float
    half_k_m2ps: float
    dx_m: float
    dy_m: float
    dt_s: float


def flow_params(params) -> FlowParams:
    """The :class:`FlowParams` of ``params`` (:class:`cptlogs.sim.params.SimParams`)."""
    p = params
    return FlowParams(float(p.mean_u_mps), float(p.mean_v_mps), float(p.noise_g_mps05),
                      float(p.noise_zeta), float(p.noise_omega_radps), 0.5 * p.k_m2ps,
                      float(p.grid_dx_m), float(p.grid_dy_m), float(p.dt_s))


@numba.njit(cache=True)
def flow_init(n, fp, s):
    """An ``n x n`` uniform mean field, its second buffer, and steady-state corner noise.

    ``fp``: :class:`FlowParams`.  Returns ``(u, v, u_next, v_next, noise)``; the
    boundary already holds the noise.
    """
    u = np.full((n, n), fp.mean_u_mps)
    v = np.full((n, n), fp.mean_v_mps)
    noise = np.zeros((2 * N_CORNERS, 2))
    noise_init(noise, fp.noise_g_mps05, fp.noise_zeta, fp.noise_omega_radps, s)
    set_boundary(u, v, fp.mean_u_mps, fp.mean_v_mps, noise)
    return u, v, u.copy(), v.copy(), noise


@numba.njit(cache=True)
def set_boundary(u, v, mean_u, mean_v, noise):
    """Boundary nodes = mean + corner deviations, linear along each edge."""
    _edges(u, mean_u, noise[0, 0], noise[2, 0], noise[4, 0], noise[6, 0])
    _edges(v, mean_v, noise[1, 0], noise[3, 0], noise[5, 0], noise[7, 0])


@numba.njit(cache=True)
def _edges(field, mean, c00, c10, c01, c11):
    last = field.shape[0] - 1
    for k in range(last + 1):
        a = k / last
        field[k, 0] = mean + (1.0 - a) * c00 + a * c10
        field[k, last] = mean + (1.0 - a) * c01 + a * c11
        field[0, k] = mean + (1.0 - a) * c00 + a * c01
        field[last, k] = mean + (1.0 - a) * c10 + a * c11


@numba.njit(cache=True)
def interior_step(u, v, u_next, v_next, dt, half_k, dx, dy):
    """One explicit step of the interior into ``u_next``, ``v_next``.

    One flat loop over the raveled fields from node ``[1, 1]`` to ``[n - 2, n - 2]``, with
    unsigned indices (no negative-index checks), vectorises; it also writes the west and
    east boundary nodes between them (``[i, 0]``, ``[i, n - 1]`` for ``1 < i < n - 1`` and
    ``1 <= i < n - 2``), which :func:`set_boundary` sets next.  Every interior node gets the
    same bits as from the update written node by node.
    """
    n = u.shape[0]
    ax = 1.0 / (2.0 * dx)
    ay = 1.0 / (2.0 * dy)
    lx = half_k / (dx * dx)
    ly = half_k / (dy * dy)
    uf, vf = u.reshape(-1), v.reshape(-1)
    unf, vnf = u_next.reshape(-1), v_next.reshape(-1)
    g = np.uint64(n)
    one = np.uint64(1)
    for k in range(g + one, g * g - g - one):
        uc = uf[k]
        vc = vf[k]
        east, west, north, south = uf[k + g], uf[k - g], uf[k + one], uf[k - one]
        du = -(uc * (east - west) * ax + vc * (north - south) * ay)
        du += lx * (east - 2.0 * uc + west)
        du += ly * (north - 2.0 * uc + south)
        east, west, north, south = vf[k + g], vf[k - g], vf[k + one], vf[k - one]
        dv = -(uc * (east - west) * ax + vc * (north - south) * ay)
        dv += lx * (east - 2.0 * vc + west)
        dv += ly * (north - 2.0 * vc + south)
        unf[k] = uc + dt * du
        vnf[k] = vc + dt * dv


@numba.njit(cache=True)
def flow_advance(u, v, u_next, v_next, noise, fp, s):
    """Advance the field by ``fp.dt_s`` (``fp``: :class:`FlowParams`); returns the new
    ``(u, v, u_next, v_next)`` (swapped)."""
    interior_step(u, v, u_next, v_next, fp.dt_s, fp.half_k_m2ps, fp.dx_m, fp.dy_m)
    noise_step(noise, fp.noise_g_mps05, fp.noise_zeta, fp.noise_omega_radps, fp.dt_s, s)
    set_boundary(u_next, v_next, fp.mean_u_mps, fp.mean_v_mps, noise)
    return u_next, v_next, u, v


@numba.njit(cache=True, inline="always")
def _cell(x, x0, dx, n):
    """The grid line below ``x`` along one axis, as int32 (clamped to ``0 .. n - 2``), and
    ``x``'s fraction of the way to the next line (clamped to the grid)."""
    f = min(max((x - x0) / dx, 0.0), n - 1.0)
    i = min(np.int32(f), np.int32(n - 2))
    return i, f - i


@numba.njit(cache=True, inline="always")
def _bilinear(uf, vf, k, n, a, b):
    """Bilinear ``(u, v)`` in the cell whose lower corner is flat node ``k`` of the ``n x n``
    fields ``uf``, ``vf`` (raveled), at fractions ``a`` along x and ``b`` along y."""
    w00 = (1.0 - a) * (1.0 - b)
    w10 = a * (1.0 - b)
    w01 = (1.0 - a) * b
    w11 = a * b
    one = np.uint32(1)
    ue = w00 * uf[k] + w10 * uf[k + n] + w01 * uf[k + one] + w11 * uf[k + n + one]
    vn = w00 * vf[k] + w10 * vf[k + n] + w01 * vf[k + one] + w11 * vf[k + n + one]
    return ue, vn


@numba.njit(cache=True, inline="always")
def velocity_at(u, v, x, y, x0, y0, dx, dy):
    """Bilinear velocity ``(east, north)`` (m/s) at ``(x, y)``; clamped to the grid."""
    n = u.shape[0]
    i, a = _cell(x, x0, dx, n)
    j, b = _cell(y, y0, dy, n)
    return _bilinear(u.reshape(-1), v.reshape(-1), np.uint32(i * n + j), np.uint32(n), a, b)


@numba.njit(cache=True)
def velocities(u, v, xs, ys, n, x0, y0, dx, dy, ue, vn, work, cells):
    """:func:`velocity_at` of the points ``(xs[i], ys[i])``, ``i < n``, into ``ue``, ``vn``, bit
    for bit; ``work`` (2 rows) and ``cells`` (int32) are scratch at least ``n`` long.

    The cells and fractions are found in one loop (it vectorises: no 64-bit
    conversions, no gathers), the corners read in a second.
    """
    g = u.shape[0]
    for i in range(n):
        ci, work[0, i] = _cell(xs[i], x0, dx, g)
        cj, work[1, i] = _cell(ys[i], y0, dy, g)
        cells[i] = ci * np.int32(g) + cj
    uf = u.reshape(-1)
    vf = v.reshape(-1)
    gu = np.uint32(g)
    for i in range(n):
        ue[i], vn[i] = _bilinear(uf, vf, np.uint32(cells[i]), gu, work[0, i], work[1, i])


@numba.njit(cache=True)
def _probe(n, fp, x0, y0, n_spin, n_steps, px, py, s):
    u, v, un, vn, noise = flow_init(n, fp, s)
    out = np.empty((n_steps, 2))
    for k in range(n_spin + n_steps):
        if k >= n_spin:
            out[k - n_spin, 0], out[k - n_spin, 1] = velocity_at(u, v, px, py, x0, y0,
                                                                 fp.dx_m, fp.dy_m)
        u, v, un, vn = flow_advance(u, v, un, vn, noise, fp, s)
    return out


def flow_at_point(params, rng: np.random.Generator, x_m: float, y_m: float,
                  duration_s: float) -> np.ndarray:
    """The flow alone, sampled every step at a fixed point after ``params.spinup_s``.

    Returns an array of shape (steps, 2): east and north velocity (m/s).  Used to
    calibrate and test the flow variation (paper Fig. 5(a)).
    """
    p = params
    return _probe(p.grid_n, flow_params(p), float(p.x_min_m), float(p.y_min_m),
                  round(p.spinup_s / p.dt_s), round(duration_s / p.dt_s), float(x_m),
                  float(y_m), kernel_state(rng))
