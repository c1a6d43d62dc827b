"""The simulator kernel as it was before its filament step was batched: the speed baseline.

``benchmarks/sim.py`` runs :func:`reference_kernel` beside :func:`cptlogs.sim.kernel.run_kernel`
on the same inputs, in the same process, and prints their CPU times, their ratio and
whether their step records are identical.  This file keeps, as they were at commit
``81a8dee``, the one-filament-at-a-time advection (:func:`advect_one_at_a_time`, with
the bilinear velocity read from the 2-D grids and the normal pairs of
:func:`normal_pair_libm`, whose logarithm is libm's) and the one-loop concentration sum;
the rest of each step (flow field, sensors, declarer, controller, vehicle) is the
library's own, so the ratio measures what the batching and the vectorised logarithm
changed.  Its step records differ from the library's: its filaments' normal pairs take
libm's logarithm, which differs from :func:`cptlogs.sim.logarithm.ln` in the last bit of
about 2 % of its results.  Snapshots are left out (the
benchmark takes none).  Compiled on each run (``cache=False``): numba's cache would not
see a change in the library functions it calls.
"""

import math

import numba
import numpy as np

from cptlogs.replay.dispatch import online_step
from cptlogs.sim.behaviours import control, control_init
from cptlogs.sim.flowfield import flow_advance, flow_init
from cptlogs.sim.kernel import STEP_RECORD
from cptlogs.sim.plume import release
from cptlogs.sim.rng import next_u64
from cptlogs.sim.sensors import (
    adcp,
    fluorometer_v,
    nav_drift_init,
    nav_drift_step,
    nav_fix,
    sensor_response,
)
from cptlogs.sim.vehicle import guidance, vehicle_init, vehicle_step

_GAUSS_3D = 1.0 / (2.0 * math.pi) ** 1.5
_TWO_POW_M31 = 1.0 / 2147483648.0


@numba.njit(inline="always")
def normal_pair_libm(s):
    """Marsaglia's polar method as :func:`cptlogs.sim.rng.normal_pair` draws it, with libm's
    scalar ``log``."""
    while True:
        bits = next_u64(s)
        a = (bits >> np.uint64(32)) * _TWO_POW_M31 - 1.0
        b = (bits & np.uint64(0xFFFFFFFF)) * _TWO_POW_M31 - 1.0
        r2 = a * a + b * b
        if 0.0 < r2 < 1.0:
            f = math.sqrt(-2.0 * math.log(r2) / r2)
            return a * f, b * f


@numba.njit(inline="always")
def velocity_at_2d(u, v, x, y, x0, y0, dx, dy):
    """Bilinear velocity at ``(x, y)``, clamped to the grid, indexing the 2-D grids."""
    n = u.shape[0]
    fx = min(max((x - x0) / dx, 0.0), n - 1.0)
    fy = min(max((y - y0) / dy, 0.0), n - 1.0)
    i = min(int(fx), n - 2)
    j = min(int(fy), n - 2)
    a = fx - i
    b = fy - j
    w00 = (1.0 - a) * (1.0 - b)
    w10 = a * (1.0 - b)
    w01 = (1.0 - a) * b
    w11 = a * b
    ue = w00 * u[i, j] + w10 * u[i + 1, j] + w01 * u[i, j + 1] + w11 * u[i + 1, j + 1]
    vn = w00 * v[i, j] + w10 * v[i + 1, j] + w01 * v[i, j + 1] + w11 * v[i + 1, j + 1]
    return ue, vn


@numba.njit
def advect_one_at_a_time(fx, fy, ft, n, u, v, ap, s):
    """The filament step, one filament at a time in slot order; returns the new n."""
    i = 0
    while i < n:
        ue, vn = velocity_at_2d(u, v, fx[i], fy[i], ap.x_min_m, ap.y_min_m, ap.dx_m, ap.dy_m)
        ex, ey = normal_pair_libm(s)
        x = fx[i] + ue * ap.dt_s + ap.step_sd_m * ex
        y = fy[i] + vn * ap.dt_s + ap.step_sd_m * ey
        if x < ap.x_min_m or x > ap.x_max_m or y < ap.y_min_m or y > ap.y_max_m:
            n -= 1
            fx[i] = fx[n]
            fy[i] = fy[n]
            ft[i] = ft[n]
            continue
        fx[i] = x
        fy[i] = y
        i += 1
    return n


@numba.njit
def concentration_one_loop(fx, fy, ft, n, t, x, y, r0_sq, gamma, q, cutoff_radii):
    """The concentration at ``(x, y)``: one loop testing and adding every filament."""
    cut2 = cutoff_radii * cutoff_radii
    total = 0.0
    for i in range(n):
        ddx = fx[i] - x
        ddy = fy[i] - y
        d2 = ddx * ddx + ddy * ddy
        r2 = r0_sq + gamma * (t - ft[i])
        if d2 < cut2 * r2:
            total += q * _GAUSS_3D / (r2 * math.sqrt(r2)) * math.exp(-0.5 * d2 / r2)
    return total


@numba.njit
def _plume_step(kp, fx, fy, ft, nf, u, v, t, released, s):
    released += kp.release_rate_hz * kp.dt_s
    while released >= 1.0:
        fx, fy, ft, nf = release(fx, fy, ft, nf, kp.source_x_m, kp.source_y_m, t)
        released -= 1.0
    nf = advect_one_at_a_time(fx, fy, ft, nf, u, v, kp.advect, s)
    return fx, fy, ft, nf, released


@numba.njit
def reference_kernel(kp, q, s, n_spin, n_max, snap_every, method_id, dstate, dq, d_threshold):
    """:func:`cptlogs.sim.kernel.run_kernel` as it was (no snapshots): returns the step records,
    the number of steps and the filament-steps advected."""
    dt = kp.dt_s
    u, v, un, vn, noise = flow_init(int(kp.grid_n), kp.flow, s)
    fx = np.empty(1024)
    fy = np.empty(1024)
    ft = np.empty(1024)
    nf = 0
    work = 0
    released = 1.0 - 1e-12
    for k in range(n_spin):
        fx, fy, ft, nf, released = _plume_step(kp, fx, fy, ft, nf, u, v, k * dt, released, s)
        work += nf
        u, v, un, vn = flow_advance(u, v, un, vn, noise, kp.flow, s)
    vehicle = vehicle_init(kp.start_x_m, kp.start_y_m, kp.start_psi_rad)
    state = control_init(q, kp.start_x_m, kp.start_y_m)
    dt_ns = np.int64(kp.step_ns)
    rec = np.empty(n_max, dtype=STEP_RECORD)
    n_steps = n_max
    sensed = 0.0
    drift_x, drift_y = nav_drift_init(kp.nav_drift_sigma_m, s)
    for k in range(n_max):
        veh = vehicle[0]
        t = (n_spin + k) * dt
        ce, cn = velocity_at_2d(u, v, veh.x_m, veh.y_m, kp.advect.x_min_m, kp.advect.y_min_m,
                                kp.advect.dx_m, kp.advect.dy_m)
        conc = concentration_one_loop(fx, fy, ft, nf, t, veh.x_m, veh.y_m, kp.r0_sq_m2,
                                      kp.gamma_m2ps, kp.filament_q, kp.cutoff_radii)
        sensed = sensor_response(sensed, conc, kp.sensor_blend)
        volts = fluorometer_v(sensed, kp.gain_v_m3, kp.full_scale_v, kp.chem_noise_v, s)
        fe, fn = adcp(ce, cn, kp.flow_dir_sigma_rad, s)
        mx, my = nav_fix(veh.x_m + drift_x, veh.y_m + drift_y, kp.pos_sigma_m, s)
        declared = online_step(method_id, dstate, dq, k * dt_ns, volts > d_threshold, volts,
                               mx, my, fe, fn)
        course, v_cmd = control(state, q, k, volts > kp.threshold_v, mx, my, fe, fn,
                                veh.heading_rad, declared)
        r = rec[k]
        r.x_m = veh.x_m
        r.y_m = veh.y_m
        r.nav_x_m = mx
        r.nav_y_m = my
        r.heading_rad = veh.heading_rad
        r.water_speed_mps = veh.water_speed_mps
        r.flow_east_mps = fe
        r.flow_north_mps = fn
        r.chem_v = volts
        if state[0].done > 0.5:
            n_steps = k + 1
            break
        h_cmd, w_cmd = guidance(course, v_cmd, fe, fn, kp.vehicle, veh.heading_rad)
        vehicle_step(veh, h_cmd, w_cmd, ce, cn, dt, kp.vehicle)
        drift_x, drift_y = nav_drift_step(drift_x, drift_y, kp.nav_drift_sigma_m,
                                          kp.nav_drift_decay, s)
        fx, fy, ft, nf, released = _plume_step(kp, fx, fy, ft, nf, u, v, t, released, s)
        work += nf
        u, v, un, vn = flow_advance(u, v, un, vn, noise, kp.flow, s)
    return rec, n_steps, work
