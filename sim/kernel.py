"""One whole simulated mission in one compiled kernel: flow, plume, sensors, controller, vehicle.

:func:`run_kernel` steps the flow field and plume through the spin-up, then, per
step ``k`` (time ``k dt`` since the vehicle started): samples the sensors at the
vehicle, runs the declarer on the sample (:func:`cptlogs.replay.dispatch.online_step`),
runs the controller, records the step, and advances vehicle, plume and flow by
``dt``.  Every random draw comes from the xoshiro256++ state ``s``
(:mod:`cptlogs.sim.rng`), in a fixed order, so the output is a function of the inputs.

Numba caches each function with its own file only; :mod:`cptlogs.jit.cache` (run on
``import sim``) flushes the caches when any source of this kernel changes.
"""

import math
from typing import Any, NamedTuple

import numba
import numpy as np

from cptlogs.replay.dispatch import online_step
from cptlogs.replay.method import OnlineState
from cptlogs.sim.behaviours import control, control_init
from cptlogs.sim.flowfield import FlowParams, flow_advance, flow_init, flow_params, velocity_at
from cptlogs.sim.plume import (
    AdvectParams,
    advect,
    advect_params,
    advect_work,
    concentration,
    release,
)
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
from cptlogs.sim.vehicle import VehicleParams, guidance, vehicle_init, vehicle_step


class KernelParams(NamedTuple):
    """The physical parameters the kernel reads, as float64 (units in the names; flags 0 or
    1), with the flow field's, the filament advection's and the vehicle's own records."""

    dt_s: float
    grid_n: float
    source_x_m: float
    source_y_m: float
    release_rate_hz: float
    filament_q: float
    r0_sq_m2: float
    gamma_m2ps: float
    cutoff_radii: float
    gain_v_m3: float
    full_scale_v: float
    threshold_v: float
    chem_noise_v: float
    flow_dir_sigma_rad: float
    pos_sigma_m: float
    nav_drift_sigma_m: float
    nav_drift_decay: float
    start_x_m: float
    start_y_m: float
    start_psi_rad: float
    sensor_blend: float
    step_ns: float
    flow: FlowParams
    advect: AdvectParams
    vehicle: VehicleParams


class KernelOutput(NamedTuple):
    """What :func:`run_kernel` returns.

    ``rec`` (:data:`STEP_RECORD`) and ``mode`` per step, the first ``n_steps`` valid;
    ``returned``: the run ended back at the start; ``declarer``: the declarer's state
    (:class:`~cptlogs.replay.method.OnlineState`, its evaluations in its rows); the
    filament rows ``(k, x, y, r)`` in ``snapshots[:n_snapshot_rows]`` and the flow grids
    in ``flow_grids[:n_flow_grids]`` (``[m, 0]`` u, ``[m, 1]`` v, m/s, node ``[i, j]`` as
    in :mod:`cptlogs.sim.flowfield`); ``filament_steps``: filament advections (for benchmarks).
    """

    rec: np.ndarray
    mode: np.ndarray
    n_steps: int
    returned: bool
    declarer: OnlineState
    snapshots: np.ndarray
    n_snapshot_rows: int
    flow_grids: np.ndarray
    n_flow_grids: int
    filament_steps: int


STEP_RECORD = np.dtype([(name, np.float64) for name in (
    "x_m", "y_m", "nav_x_m", "nav_y_m", "heading_rad", "water_speed_mps", "flow_east_mps",
    "flow_north_mps", "chem_v")])
"""What the kernel records at each step: the true position (m), the nav fix (m), the body
heading (math rad) and speed through the water (m/s), the measured flow (m/s) and the
fluorometer (V)."""


def kernel_params(params) -> KernelParams:
    """The kernel's physical parameters from ``params`` (:class:`cptlogs.sim.params.SimParams`)."""
    p = params
    values = {
        "dt_s": p.dt_s, "grid_n": p.grid_n,
        "source_x_m": p.source_x_m, "source_y_m": p.source_y_m,
        "release_rate_hz": p.release_rate_hz, "filament_q": p.filament_q,
        "r0_sq_m2": p.r0_sq_m2,
        "gamma_m2ps": p.gamma_m2ps, "cutoff_radii": p.cutoff_radii, "gain_v_m3": p.gain_v_m3,
        "full_scale_v": p.full_scale_v, "threshold_v": p.threshold_v,
        "chem_noise_v": p.chem_noise_v, "flow_dir_sigma_rad": math.radians(p.flow_dir_sigma_deg),
        "pos_sigma_m": p.pos_sigma_m, "nav_drift_sigma_m": p.nav_drift_sigma_m,
        "nav_drift_decay": nav_drift_decay(p.nav_drift_tau_s, p.dt_s),
        "start_x_m": p.start_x_m, "start_y_m": p.start_y_m,
        "start_psi_rad": math.radians(90.0 - p.start_heading_deg),
        "sensor_blend": response_blend(p.sensor_tau_s, p.dt_s),
        "step_ns": step_ns(p),
    }
    vehicle = VehicleParams(
        max_speed_mps=float(p.max_speed_mps), speed_tau_s=float(p.speed_tau_s),
        max_turn_rate_radps=math.radians(min(p.max_turn_rate_dps, p.hard_turn_rate_dps)),
        heading_gain_ps=float(p.heading_gain_ps), over_ground=float(p.speed_over_ground))
    records = {"flow": flow_params(p), "advect": advect_params(p), "vehicle": vehicle}
    fields: dict[str, Any] = {name: records[name] if name in records else float(values[name])
                              for name in KernelParams._fields}
    return KernelParams(**fields)


def step_ns(params) -> int:
    """One step in integer nanoseconds: the spacing of a simulated mission's samples."""
    return round(params.dt_s * 1e9)


@numba.njit(cache=True)
def _plume_step(kp, fx, fy, ft, nf, u, v, t, released, s, work, cells):
    """Release due filaments at the source, then advect all (``work``, ``cells``: the
    advection's scratch); returns the new state and scratch."""
    released += kp.release_rate_hz * kp.dt_s
    while released >= 1.0:
        fx, fy, ft, nf = release(fx, fy, ft, nf, kp.source_x_m, kp.source_y_m, t)
        released -= 1.0
    nf, work, cells = advect(fx, fy, ft, nf, u, v, kp.advect, s, work, cells)
    return fx, fy, ft, nf, released, work, cells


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
def run_kernel(kp, q, s, n_spin, n_max, snap_every, method_id, dstate, dq, d_threshold):
    """Simulate ``n_spin`` spin-up steps and at most ``n_max`` mission steps.

    ``kp``: :func:`kernel_params`; ``q``: :func:`cptlogs.sim.behaviours.control_params`;
    ``s``: rng state; ``snap_every``: steps between snapshots (0 = none).  The
    declarer: ``method_id``, its state ``dstate`` and parameters ``dq``
    (:class:`~cptlogs.replay.method.Method`), fed every sample at time ``k`` steps
    (int ns) with a hit above ``d_threshold`` (V).
    Returns a :class:`KernelOutput`; a snapshot at step ``k`` appends the live filaments'
    ``(k, x, y, r)`` rows and the flow grid of that step (the field the sensors sampled,
    before the advance).
    """
    dt = kp.dt_s
    u, v, un, vn, noise = flow_init(int(kp.grid_n), kp.flow, s)
    fx = np.empty(1024)
    fy = np.empty(1024)
    ft = np.empty(1024)
    scratch, cells = advect_work(1024)
    nf = 0
    work = 0  # filament-steps advected
    released = 1.0 - 1e-12  # the first filament leaves the source at the first step
    for k in range(n_spin):
        fx, fy, ft, nf, released, scratch, cells = _plume_step(
            kp, fx, fy, ft, nf, u, v, k * dt, released, s, scratch, cells)
        work += nf
        u, v, un, vn = flow_advance(u, v, un, vn, noise, kp.flow, s)
    vehicle = vehicle_init(kp.start_x_m, kp.start_y_m, kp.start_psi_rad)
    state = control_init(q, kp.start_x_m, kp.start_y_m)
    dt_ns = np.int64(kp.step_ns)
    rec = np.empty(n_max, dtype=STEP_RECORD)
    mode = np.empty(n_max, dtype=np.int8)
    snap = np.empty((4096 if snap_every > 0 else 0, 4))
    n_snap = 0
    grids = np.empty((0, 2, u.shape[0], u.shape[1]))
    n_grids = 0
    n_steps = n_max
    sensed = 0.0  # the fluorometer's lagged concentration
    drift_x, drift_y = nav_drift_init(kp.nav_drift_sigma_m, s)
    for k in range(n_max):
        veh = vehicle[0]  # a record holds no reference: ``vehicle`` stays live in the loop
        t = (n_spin + k) * dt
        ce, cn = velocity_at(u, v, veh.x_m, veh.y_m, kp.advect.x_min_m, kp.advect.y_min_m,
                             kp.advect.dx_m, kp.advect.dy_m)
        conc = concentration(fx, fy, ft, nf, t, veh.x_m, veh.y_m, kp.r0_sq_m2, kp.gamma_m2ps,
                             kp.filament_q, kp.cutoff_radii)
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
        mode[k] = int(state[0].mode)
        if snap_every > 0 and k % snap_every == 0:
            snap, n_snap = _snapshot(snap, n_snap, k, fx, fy, ft, nf, t, kp.r0_sq_m2,
                                     kp.gamma_m2ps)
            grids, n_grids = _flow_snapshot(grids, n_grids, u, v)
        if state[0].done > 0.5:
            n_steps = k + 1
            break
        h_cmd, w_cmd = guidance(course, v_cmd, fe, fn, kp.vehicle, veh.heading_rad)
        vehicle_step(veh, h_cmd, w_cmd, ce, cn, dt, kp.vehicle)
        drift_x, drift_y = nav_drift_step(drift_x, drift_y, kp.nav_drift_sigma_m,
                                          kp.nav_drift_decay, s)
        fx, fy, ft, nf, released, scratch, cells = _plume_step(
            kp, fx, fy, ft, nf, u, v, t, released, s, scratch, cells)
        work += nf
        u, v, un, vn = flow_advance(u, v, un, vn, noise, kp.flow, s)
    return KernelOutput(rec, mode, n_steps, state[0].done > 0.5, dstate, snap, n_snap, grids,
                        n_grids, work)
