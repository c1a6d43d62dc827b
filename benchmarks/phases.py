"""The cost of each phase of a simulator step, for ``benchmarks/sim.py --phases``.

A plume is spun up (seed 0) to its steady state; then each phase runs alone, many
times, in CPU time: the flow field's update, the filament step (release and advection)
and its passes (velocities, normal pairs: their candidates, and by difference their
scaling), and the concentration at a point; a whole
observe run is split by these costs, the rest being sensors, declarer, controller,
vehicle and the step record.
"""

import time

import numba
import numpy as np


def _kernels():
    """The timing loops, compiled on first use (imported here: ``sim`` must be importable)."""
    from cptlogs.sim.flowfield import flow_advance, flow_init, velocities
    from cptlogs.sim.kernel import _plume_step
    from cptlogs.sim.plume import advect_work, concentration
    from cptlogs.sim.rng import candidates, normal_pairs

    @numba.njit
    def spin(kp, s, n_spin):
        u, v, un, vn, noise = flow_init(int(kp.grid_n), kp.flow, s)
        fx, fy, ft = np.empty(1024), np.empty(1024), np.empty(1024)
        work, cells = advect_work(1024)
        nf, released, steps = 0, 1.0 - 1e-12, 0
        for k in range(n_spin):
            fx, fy, ft, nf, released, work, cells = _plume_step(
                kp, fx, fy, ft, nf, u, v, k * kp.dt_s, released, s, work, cells)
            steps += nf
            u, v, un, vn = flow_advance(u, v, un, vn, noise, kp.flow, s)
        return u, v, un, vn, noise, fx, fy, ft, nf, released, steps

    @numba.njit
    def flow(kp, s, u, v, un, vn, noise, m):
        for _ in range(m):
            u, v, un, vn = flow_advance(u, v, un, vn, noise, kp.flow, s)

    @numba.njit
    def plume(kp, s, u, v, fx, fy, ft, nf, released, t0, m):
        work, cells = advect_work(fx.shape[0])
        steps = 0
        for k in range(m):
            fx, fy, ft, nf, released, work, cells = _plume_step(
                kp, fx, fy, ft, nf, u, v, t0 + k * kp.dt_s, released, s, work, cells)
            steps += nf
        return steps

    @numba.njit
    def passes(kp, s, u, v, fx, fy, nf, m, which):
        work, cells = advect_work(nf)
        ap = kp.advect
        for _ in range(m):
            if which == 0:
                velocities(u, v, fx, fy, nf, ap.x_min_m, ap.y_min_m, ap.dx_m, ap.dy_m,
                           work[0], work[1], work[6:], cells)
            elif which == 1:
                normal_pairs(s, work[2], work[3], work[6:], nf)
            else:
                candidates(s, work[2], work[3], work[6], nf)

    @numba.njit
    def conc(kp, fx, fy, ft, nf, t, xs, ys):
        total = 0.0
        for k in range(xs.shape[0]):
            total += concentration(fx, fy, ft, nf, t, xs[k], ys[k], kp.r0_sq_m2,
                                   kp.gamma_m2ps, kp.filament_q, kp.cutoff_radii)
        return total

    return spin, flow, plume, passes, conc


def _cpu(fn, *args):
    """Least CPU seconds of three calls (after one to compile) and the last result."""
    fn(*args)
    best, out = np.inf, None
    for _ in range(3):
        start = time.process_time()
        out = fn(*args)
        best = min(best, time.process_time() - start)
    return best, out


def print_phases(params) -> None:
    """Print each phase's cost and the split of a whole observe run of ``params``."""
    from cptlogs.sim.kernel import kernel_params
    from cptlogs.sim.rng import kernel_state
    from cptlogs.sim.run import run

    spin, flow, plume, passes, conc = _kernels()
    kp = kernel_params(params)
    s = kernel_state(np.random.default_rng(0))
    n_spin = round(params.spinup_s / params.dt_s)
    spin_s, state = _cpu(spin, kp, s.copy(), n_spin)
    u, v, un, vn, noise, fx, fy, ft, nf, released, spin_work = state
    m = 2000
    flow_s, _ = _cpu(flow, kp, s.copy(), u.copy(), v.copy(), un.copy(), vn.copy(),
                     noise.copy(), 10 * m)
    plume_s, plume_work = _cpu(lambda: plume(kp, s.copy(), u, v, fx.copy(), fy.copy(),
                                             ft.copy(), nf, released, params.spinup_s, m))
    vel_s, _ = _cpu(passes, kp, s.copy(), u, v, fx, fy, nf, m, 0)
    rng_s, _ = _cpu(passes, kp, s.copy(), u, v, fx, fy, nf, m, 1)
    cand_s, _ = _cpu(passes, kp, s.copy(), u, v, fx, fy, nf, m, 2)
    rng = np.random.default_rng(1)
    xs, ys = rng.uniform(15.0, 45.0, 20_000), rng.uniform(-5.0, 5.0, 20_000)
    conc_s, _ = _cpu(conc, kp, fx, fy, ft, nf, params.spinup_s, xs, ys)
    per_filament = plume_s / plume_work
    print(f"phases, each alone on the plume after the {params.spinup_s:g} s spin-up "
          f"({nf} filaments), CPU time:")
    print(f"  flow field update: {flow_s / (10 * m) * 1e6:.2f} us per step")
    print(f"  filament step (release, advection): {per_filament * 1e9:.1f} ns per "
          f"filament-step, of which velocities {vel_s / (m * nf) * 1e9:.1f} ns and normal "
          f"pairs {rng_s / (m * nf) * 1e9:.1f} ns (candidates {cand_s / (m * nf) * 1e9:.1f} ns, "
          f"their scaling: logarithm, division, square root "
          f"{(rng_s - cand_s) / (m * nf) * 1e9:.1f} ns)")
    print(f"  concentration at a point 15-45 m down-flow: {conc_s / len(xs) * 1e6:.2f} us "
          f"per step ({conc_s / (len(xs) * nf) * 1e9:.2f} ns per filament)")
    start = time.process_time()
    result = run(params, 0, observe=True)
    whole = time.process_time() - start
    steps = len(result.t_s)
    split = {"spin-up (flow and plume)": spin_s,
             "flow field update": flow_s / (10 * m) * steps,
             "filament step": per_filament * (result.filament_steps - spin_work),
             "concentration": conc_s / len(xs) * steps}
    split["the rest (sensors, declarer, controller, vehicle, record)"] = \
        whole - sum(split.values())
    print(f"  a whole {params.t_max_s:g} s observe run (seed 0, {n_spin} + {steps} steps): "
          f"{whole:.3f} s CPU, split by these costs:")
    for name, cost in split.items():
        print(f"    {name}: {cost:.3f} s ({cost / whole:.0%})")
