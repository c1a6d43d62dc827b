"""One whole simulated mission in one compiled kernel: flow, plume, sensors, controller, vehicle.

:func:`run_kernel` steps the flow field and plume through the spin-up, then, per
step ``k`` (time ``k dt`` since the vehicle started): samples the sensors at the
vehicle, runs the controller, records the step, and advances vehicle, plume and
flow by ``dt``.  Every random draw comes from the xoshiro256++ state ``s``
(:mod:`sim.rng`), in a fixed order, so the output is a function of the inputs.

Numba caches each function with its own file only; :mod:`cptlogs.jitcache` (run on
``import sim``) flushes the caches when any source of this kernel changes.
"""

import math

import numba
import numpy as np

from sim.behaviours import C_DONE, C_MODE, C_N_LCDP, P_LAM, control, control_init
from sim.flowfield import flow_advance, flow_init, velocity_at
from sim.plume import advect, concentration, release
from sim.sensors import adcp, fluorometer_v, nav_fix, response_blend, sensor_response
from sim.vehicle import HEADING, N_STATE, WATER_SPEED, X, Y, guidance, vehicle_step

# Physical parameters, packed by kernel_params() in this order.
KERNEL_PARAMS = (
    "dt_s", "grid_n", "mean_u_mps", "mean_v_mps", "noise_g_mps05", "noise_zeta",
    "noise_omega_radps", "half_k_m2ps", "x_min_m", "x_max_m", "y_min_m", "y_max_m", "dx_m",
    "dy_m", "source_x_m", "source_y_m", "release_rate_hz", "filament_q", "step_sd_m",
    "r0_sq_m2", "gamma_m2ps", "cutoff_radii", "gain_v_m3", "full_scale_v", "threshold_v",
    "chem_noise_v", "flow_dir_sigma_rad", "pos_sigma_m", "start_x_m", "start_y_m",
    "start_psi_rad", "max_speed_mps", "speed_tau_s", "max_turn_rate_radps", "heading_gain_ps",
    "speed_over_ground", "sensor_blend",
)
(K_DT, K_N, K_MU, K_MV, K_G, K_ZETA, K_OMEGA, K_HALF_K, K_X0, K_X1, K_Y0, K_Y1, K_DX, K_DY,
 K_SX, K_SY, K_RATE, K_Q, K_STEP_SD, K_R0SQ, K_GAMMA, K_CUT, K_GAIN, K_FS, K_THR, K_CHEM_SD,
 K_DIR_SD, K_POS_SD, K_START_X, K_START_Y, K_START_PSI, K_VMAX, K_TAU, K_RATE_MAX,
 K_HGAIN, K_SOG, K_BLEND) = range(37)

# Columns of the per-step record.
REC_X, REC_Y, REC_NAV_X, REC_NAV_Y, REC_HEADING, REC_SPEED, REC_FE, REC_FN, REC_VOLTS = range(9)
N_REC = 9


def kernel_params(params) -> np.ndarray:
    """The packed physical parameters of ``params`` (:class:`sim.params.SimParams`)."""
    p = params
    values = {
        "dt_s": p.dt_s, "grid_n": p.grid_n, "mean_u_mps": p.mean_u_mps,
        "mean_v_mps": p.mean_v_mps, "noise_g_mps05": p.noise_g_mps05,
        "noise_zeta": p.noise_zeta, "noise_omega_radps": p.noise_omega_radps,
        "half_k_m2ps": 0.5 * p.k_m2ps, "x_min_m": p.x_min_m, "x_max_m": p.x_max_m,
        "y_min_m": p.y_min_m, "y_max_m": p.y_max_m, "dx_m": p.grid_dx_m, "dy_m": p.grid_dy_m,
        "source_x_m": p.source_x_m, "source_y_m": p.source_y_m,
        "release_rate_hz": p.release_rate_hz, "filament_q": p.filament_q,
        "step_sd_m": p.sigma_mps05 * math.sqrt(p.dt_s), "r0_sq_m2": p.r0_sq_m2,
        "gamma_m2ps": p.gamma_m2ps, "cutoff_radii": p.cutoff_radii, "gain_v_m3": p.gain_v_m3,
        "full_scale_v": p.full_scale_v, "threshold_v": p.threshold_v,
        "chem_noise_v": p.chem_noise_v, "flow_dir_sigma_rad": math.radians(p.flow_dir_sigma_deg),
        "pos_sigma_m": p.pos_sigma_m, "start_x_m": p.start_x_m, "start_y_m": p.start_y_m,
        "start_psi_rad": math.radians(90.0 - p.start_heading_deg),
        "max_speed_mps": p.max_speed_mps, "speed_tau_s": p.speed_tau_s,
        "max_turn_rate_radps": math.radians(min(p.max_turn_rate_dps, p.hard_turn_rate_dps)),
        "heading_gain_ps": p.heading_gain_ps, "speed_over_ground": float(p.speed_over_ground),
        "sensor_blend": response_blend(p.sensor_tau_s, p.dt_s),
    }
    return np.array([float(values[name]) for name in KERNEL_PARAMS])


@numba.njit(cache=True)
def _plume_step(kp, fx, fy, ft, nf, u, v, t, released, s):
    """Release due filaments at the source, then advect all; returns the new state."""
    released += kp[K_RATE] * kp[K_DT]
    while released >= 1.0:
        fx, fy, ft, nf = release(fx, fy, ft, nf, kp[K_SX], kp[K_SY], t)
        released -= 1.0
    nf = advect(fx, fy, ft, nf, u, v, kp[K_X0], kp[K_Y0], kp[K_DX], kp[K_DY], kp[K_DT],
                kp[K_STEP_SD], kp[K_X0], kp[K_X1], kp[K_Y0], kp[K_Y1], s)
    return fx, fy, ft, nf, released


@numba.njit(cache=True)
def _flow_step(kp, u, v, un, vn, noise, s):
    return flow_advance(u, v, un, vn, noise, kp[K_MU], kp[K_MV], kp[K_G], kp[K_ZETA],
                        kp[K_OMEGA], kp[K_HALF_K], kp[K_DX], kp[K_DY], kp[K_DT], s)


@numba.njit(cache=True)
def _snapshot(snap, n_snap, k, fx, fy, ft, nf, t, r0_sq, gamma):
    """Append ``(k, x, y, r)`` rows of the live filaments to ``snap`` (grown as needed)."""
    if n_snap + nf > snap.shape[0]:
        grown = np.empty((2 * (n_snap + nf), 4))
        grown[:n_snap] = snap[:n_snap]
        snap = grown
    for i in range(nf):
        snap[n_snap + i, 0] = k
        snap[n_snap + i, 1] = fx[i]
        snap[n_snap + i, 2] = fy[i]
        snap[n_snap + i, 3] = math.sqrt(r0_sq + gamma * (t - ft[i]))
    return snap, n_snap + nf


@numba.njit(cache=True)
def _flow_snapshot(flow, n_flow, u, v):
    """Append the grid ``u``, ``v`` (m/s) as ``flow[n_flow]`` (shape ``2 x n x n``),
    growing ``flow`` as needed; returns the array and the new count."""
    if n_flow == flow.shape[0]:
        grown = np.empty((max(2 * n_flow, 16), 2, u.shape[0], u.shape[1]))
        grown[:n_flow] = flow[:n_flow]
        flow = grown
    flow[n_flow, 0] = u
    flow[n_flow, 1] = v
    return flow, n_flow + 1


@numba.njit(cache=True)
def run_kernel(kp, q, s, n_spin, n_max, snap_every):
    """Simulate ``n_spin`` spin-up steps and at most ``n_max`` mission steps.

    ``kp``: :func:`kernel_params`; ``q``: :func:`sim.behaviours.control_array`;
    ``s``: rng state; ``snap_every``: steps between snapshots (0 = none).
    Returns ``(rec, mode, n_steps, returned, lcdp arrays (lx, ly, lk, le, lf, lr, ld),
    n_lcdps, snapshots, n_snapshot_rows, flow_grids, n_flow_grids, filament_steps)``;
    ``returned``: the run ended back at the start; a snapshot at step ``k`` appends the live
    filaments' ``(k, x, y, r)`` rows to ``snapshots`` and the flow grid of that step (the
    field the sensors sampled, before the advance) to ``flow_grids`` (``[m, 0]`` u, ``[m, 1]``
    v, m/s, node ``[i, j]`` as in :mod:`sim.flowfield`); ``filament_steps``: the number of
    filament advections (for benchmarks).
    """
    dt = kp[K_DT]
    u, v, un, vn, noise = flow_init(int(kp[K_N]), kp[K_MU], kp[K_MV], kp[K_G], kp[K_ZETA],
                                    kp[K_OMEGA], s)
    fx = np.empty(1024)
    fy = np.empty(1024)
    ft = np.empty(1024)
    nf = 0
    work = 0  # filament-steps advected
    released = 1.0 - 1e-12  # the first filament leaves the source at the first step
    for k in range(n_spin):
        fx, fy, ft, nf, released = _plume_step(kp, fx, fy, ft, nf, u, v, k * dt, released, s)
        work += nf
        u, v, un, vn = _flow_step(kp, u, v, un, vn, noise, s)
    veh = np.zeros(N_STATE)
    veh[X] = kp[K_START_X]
    veh[Y] = kp[K_START_Y]
    veh[HEADING] = kp[K_START_PSI]
    c = control_init(q, veh[X], veh[Y])
    n_lcdp_max = n_max // max(int(q[P_LAM]), 1) + 2
    lx = np.zeros(n_lcdp_max)
    ly = np.zeros(n_lcdp_max)
    lk = np.zeros(n_lcdp_max, dtype=np.int64)
    le = np.zeros(n_lcdp_max, dtype=np.int64)
    lf = np.zeros((n_lcdp_max, 2))
    lr = np.zeros((n_lcdp_max, 3))
    ld = np.zeros(n_lcdp_max, dtype=np.bool_)
    rec = np.empty((n_max, N_REC))
    mode = np.empty(n_max, dtype=np.int8)
    snap = np.empty((4096 if snap_every > 0 else 0, 4))
    n_snap = 0
    grids = np.empty((0, 2, u.shape[0], u.shape[1]))
    n_grids = 0
    n_steps = n_max
    sensed = 0.0  # the fluorometer's lagged concentration
    for k in range(n_max):
        t = (n_spin + k) * dt
        ce, cn = velocity_at(u, v, veh[X], veh[Y], kp[K_X0], kp[K_Y0], kp[K_DX], kp[K_DY])
        conc = concentration(fx, fy, ft, nf, t, veh[X], veh[Y], kp[K_R0SQ], kp[K_GAMMA],
                             kp[K_Q], kp[K_CUT])
        sensed = sensor_response(sensed, conc, kp[K_BLEND])
        volts = fluorometer_v(sensed, kp[K_GAIN], kp[K_FS], kp[K_CHEM_SD], s)
        fe, fn = adcp(ce, cn, kp[K_DIR_SD], s)
        mx, my = nav_fix(veh[X], veh[Y], kp[K_POS_SD], s)
        course, v_cmd = control(c, q, k, volts > kp[K_THR], mx, my, fe, fn, veh[HEADING],
                                lx, ly, lk, le, lf, lr, ld)
        rec[k, REC_X] = veh[X]
        rec[k, REC_Y] = veh[Y]
        rec[k, REC_NAV_X] = mx
        rec[k, REC_NAV_Y] = my
        rec[k, REC_HEADING] = veh[HEADING]
        rec[k, REC_SPEED] = veh[WATER_SPEED]
        rec[k, REC_FE] = fe
        rec[k, REC_FN] = fn
        rec[k, REC_VOLTS] = volts
        mode[k] = int(c[C_MODE])
        if snap_every > 0 and k % snap_every == 0:
            snap, n_snap = _snapshot(snap, n_snap, k, fx, fy, ft, nf, t, kp[K_R0SQ],
                                     kp[K_GAMMA])
            grids, n_grids = _flow_snapshot(grids, n_grids, u, v)
        if c[C_DONE] > 0.5:
            n_steps = k + 1
            break
        h_cmd, w_cmd = guidance(course, v_cmd, fe, fn, kp[K_VMAX], kp[K_SOG] > 0.5,
                                veh[HEADING])
        vehicle_step(veh, h_cmd, w_cmd, ce, cn, dt, kp[K_TAU], kp[K_VMAX], kp[K_RATE_MAX],
                     kp[K_HGAIN])
        fx, fy, ft, nf, released = _plume_step(kp, fx, fy, ft, nf, u, v, t, released, s)
        work += nf
        u, v, un, vn = _flow_step(kp, u, v, un, vn, noise, s)
    n_lcdp = int(c[C_N_LCDP])
    return (rec, mode, n_steps, c[C_DONE] > 0.5, lx, ly, lk, le, lf, lr, ld, n_lcdp, snap,
            n_snap, grids, n_grids, work)
