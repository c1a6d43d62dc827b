"""The source-likelihood map's compiled kernels: one state record, one step per sample.

The state is the interface's :class:`~cptlogs.replay.method.OnlineState` (``n``:
``N_*`` counters, ``f``: ``F_*`` scalars, ``rows``: the evaluations, ``grid``: the
log-posterior ``L[i, j]``, ``history``: the flow ring, ``H_*`` columns); the parameters
are a float64 vector ``q`` (``Q_*`` indices, from
:func:`cptlogs.replay.likelihood.online_vector`).  :func:`online_step` takes one chem
sample with the flow and position measured then (:func:`flow_sample`, then
:func:`chem_sample`); the simulated vehicle calls it through ``cptlogs.replay.online``
at every step, the offline replay over the mission's samples, so both give the same
evaluations.  Times are int64 nanoseconds since the mission's ``t0``, so both bin the
samples identically.  ``docs/declarers.md`` (``## likelihood``) gives the equations; in
short, with ``L`` the log-posterior of "the source is in cell s":

- flow: resampled on a grid of period ``T_f`` (the sample at a grid time, else the
  latest before it) and integrated as a zero-order hold into a cumulative
  displacement ``X(t)``;
- chemistry: binned into observation periods ``T_o``; a bin with a hit is a
  detection at its first hit, otherwise a non-detection at its last sample;
- expected detections from a source at ``s`` for an observation at ``(t, p)``:
  ``lam(s) = kappa * sum_m dtau * N(s; p - (X(t) - X(t - tau_m)), (sigma0^2 +
  sigma^2 tau_m) I)``, ``tau_m = (m + 1/2) dtau`` over the window;
- a non-detection adds ``-lam(s)`` to ``L``; a detection adds
  ``log(1 - (1 - p_false) exp(-lam(s))) - log(p_false)``;
- after ``min_hits`` detections every closed bin is an evaluation: the mass of the
  posterior within ``radius`` of its mode, and the posterior mean there.
"""

import math

import numba
import numpy as np

FAST = {"reassoc", "contract", "afn", "arcp", "nsz"}
"""numba ``fastmath`` flags of the sums over the grid: reordering and fast ``exp`` (no
assumption that values are finite)."""
NEGLIGIBLE_LOG = 40.0
"""Cells more than this far below the map's maximum log-posterior are left out of its
normalisation (``exp(-40)`` = 4e-18 of the mode's cell)."""
CUTOFF_SD = 4.0
"""A Gaussian footprint is evaluated within this many standard deviations of its centre
(``exp(-8)``, 3e-4 of its peak, is dropped)."""

# The state's counters ``n`` (N_ROWS and N_DECLARED as the interface fixes them).
(N_ROWS, N_DECLARED, N_HAVE_FLOW, N_G0, N_NEXT_G, N_HIST, N_BIN, N_BIN_SAMPLES, N_BIN_HIT,
 N_HIT_T, N_LAST_T, N_DETECTIONS, N_OBSERVATIONS, N_FIRST, N_HIT_SAMPLES) = range(15)
N_INTS = 15
# The state's floats ``f``: latest flow (m/s), first hit and last sample positions (m).
F_LAT_U, F_LAT_V, F_HIT_X, F_HIT_Y, F_LAST_X, F_LAST_Y = range(6)
N_FLOATS = 6
# Columns of ``history``: grid index, flow east, north (m/s), cumulative displacement (m).
H_G, H_U, H_V, H_X, H_Y = range(5)
N_HISTORY = 5
# Columns of a row of ``rows``: the interface's four, then the map's own.
ONLINE_COLUMNS = ("mass", "mode_x_m", "mode_y_m", "n_detections")
R_T, R_DECLARED, R_EST_X, R_EST_Y, R_MASS, R_MODE_X, R_MODE_Y, R_N_DET = range(8)
N_COLUMNS = 8
#: Indices of the parameter vector ``q`` (:data:`N_Q` says what each holds).
(Q_X0, Q_Y0, Q_CELL, Q_NX, Q_NY, Q_RADIUS, Q_P_DECLARE, Q_MIN_HITS, Q_OBS_NS, Q_FLOW_NS,
 Q_N_RELEASE, Q_RELEASE_STEP, Q_SIGMA0_SQ, Q_SIGMA_SQ, Q_KAPPA_DTAU, Q_P_FALSE) = range(16)
N_Q = 16
"""``q``: grid origin ``x0, y0`` (m, the first cell's lower-left corner), cell side (m),
cells ``nx``, ``ny``; radius (m), p_declare, min_hits; bin and flow periods (ns); release
times per observation, their spacing (s); sigma0^2 (m^2), sigma^2 (m^2/s), kappa * dtau
(m^2), p_false."""


def history_length(q: np.ndarray) -> int:
    """Flow grid samples kept: the release window plus the current interval and margin."""
    return math.ceil(q[Q_N_RELEASE] * q[Q_RELEASE_STEP] / (q[Q_FLOW_NS] * 1e-9)) + 3


@numba.njit(cache=True)
def _ceil_div(a, b):
    return -((-a) // b)


@numba.njit(cache=True)
def _append_grid(s, q, g, u, v):
    """Append the flow ``(u, v)`` (m/s) of grid time ``g * T_f``."""
    n = s.n
    h = s.history
    n_slots = h.shape[0]
    if n[N_HIST] == 0:
        n[N_G0] = g
        x = 0.0
        y = 0.0
    else:
        prev = h[(g - 1 - n[N_G0]) % n_slots]
        step_s = q[Q_FLOW_NS] * 1e-9
        x = prev[H_X] + prev[H_U] * step_s
        y = prev[H_Y] + prev[H_V] * step_s
    row = h[(g - n[N_G0]) % n_slots]
    row[H_G] = g
    row[H_U] = u
    row[H_V] = v
    row[H_X] = x
    row[H_Y] = y
    n[N_HIST] += 1


@numba.njit(cache=True)
def flow_sample(s, q, t_ns, fe, fn):
    """Take one flow measurement (east, north m/s) at ``t_ns``; non-finite ones are skipped.

    Grid time ``g T_f`` gets the sample taken exactly then, else the latest before it.
    """
    if not (math.isfinite(fe) and math.isfinite(fn)):
        return
    n = s.n
    period = np.int64(q[Q_FLOW_NS])
    if n[N_HAVE_FLOW] == 0:
        n[N_NEXT_G] = _ceil_div(np.int64(t_ns), period)
    while n[N_NEXT_G] * period <= t_ns:
        g = n[N_NEXT_G]
        if g * period == t_ns:
            _append_grid(s, q, g, fe, fn)
        else:
            _append_grid(s, q, g, s.f[F_LAT_U], s.f[F_LAT_V])
        n[N_NEXT_G] = g + 1
    s.f[F_LAT_U] = fe
    s.f[F_LAT_V] = fn
    n[N_HAVE_FLOW] = 1


@numba.njit(cache=True)
def displacement_at(s, q, t_ns):
    """Cumulative displacement ``X(t)`` (m east, north) of the resampled flow at ``t_ns``;
    outside the kept grid samples the nearest one's flow is held."""
    n = s.n
    h = s.history
    period = np.int64(q[Q_FLOW_NS])
    g_last = n[N_NEXT_G] - 1
    g_first = g_last - min(n[N_HIST], h.shape[0]) + 1
    g = min(max(np.int64(t_ns) // period, g_first), g_last)
    row = h[(g - n[N_G0]) % h.shape[0]]
    dt_s = (t_ns - g * period) * 1e-9
    return row[H_X] + row[H_U] * dt_s, row[H_Y] + row[H_V] * dt_s


@numba.njit(cache=True)
def _index_range(centre, reach, origin, cell, n):
    """Cells ``lo .. hi`` whose centres may lie within ``reach`` of ``centre`` (empty:
    ``lo > hi``), computed in floats first so huge values never overflow."""
    lo = max(math.floor((centre - reach - origin) / cell), 0.0)
    hi = min(math.floor((centre + reach - origin) / cell), n - 1.0)
    if lo > hi:
        return 1, 0
    return int(lo), int(hi)


@numba.njit(cache=True, fastmath=FAST)
def deposit(target, q, cx, cy, var, weight, gx, gy, box):
    """Add ``weight * N(s; (cx, cy), var I)`` to ``target`` at every cell centre within
    :data:`CUTOFF_SD` standard deviations (``gx``, ``gy``: scratch of ``nx``, ``ny``);
    ``box`` (i0, i1, j0, j1) grows to cover it."""
    if not (math.isfinite(cx) and math.isfinite(cy)):
        return
    reach = CUTOFF_SD * math.sqrt(var)
    cell = q[Q_CELL]
    i0, i1 = _index_range(cx, reach, q[Q_X0], cell, q[Q_NX])
    j0, j1 = _index_range(cy, reach, q[Q_Y0], cell, q[Q_NY])
    if i0 > i1 or j0 > j1:
        return
    half = -0.5 / var
    for i in range(i0, i1 + 1):
        d = q[Q_X0] + (i + 0.5) * cell - cx
        gx[i] = math.exp(half * d * d)
    for j in range(j0, j1 + 1):
        d = q[Q_Y0] + (j + 0.5) * cell - cy
        gy[j] = math.exp(half * d * d)
    amp = weight / (2.0 * math.pi * var)
    for i in range(i0, i1 + 1):
        a = amp * gx[i]
        row = target[i]
        for j in range(j0, j1 + 1):
            row[j] += a * gy[j]
    box[0] = min(box[0], i0)
    box[1] = max(box[1], i1)
    box[2] = min(box[2], j0)
    box[3] = max(box[3], j1)


@numba.njit(cache=True)
def expected_detections(target, s, q, t_ns, x, y, scale, box):
    """Add ``scale * lam(s)`` for an observation at ``t_ns``, ``(x, y)`` to ``target``:
    the back-tracked release positions over the window, each a Gaussian of its age."""
    gx = np.empty(int(q[Q_NX]))
    gy = np.empty(int(q[Q_NY]))
    xt, yt = displacement_at(s, q, t_ns)
    dtau = q[Q_RELEASE_STEP]
    for m in range(int(q[Q_N_RELEASE])):
        tau = (m + 0.5) * dtau
        xr, yr = displacement_at(s, q, t_ns - round(tau * 1e9))
        var = q[Q_SIGMA0_SQ] + q[Q_SIGMA_SQ] * tau
        deposit(target, q, x - (xt - xr), y - (yt - yr), var, scale * q[Q_KAPPA_DTAU], gx, gy,
                box)


@numba.njit(cache=True)
def observe(s, q, t_ns, x, y, detected):
    """Bayes update of the map for one observation (a detection or a non-detection)."""
    box = np.array([int(q[Q_NX]), -1, int(q[Q_NY]), -1])
    if not detected:
        expected_detections(s.grid, s, q, t_ns, x, y, -1.0, box)
        return
    lam = np.zeros(s.grid.shape)
    expected_detections(lam, s, q, t_ns, x, y, 1.0, box)
    keep = 1.0 - q[Q_P_FALSE]
    log_pf = math.log(q[Q_P_FALSE])
    for i in range(box[0], box[1] + 1):
        row = s.grid[i]
        for j in range(box[2], box[3] + 1):
            row[j] += math.log1p(-keep * math.exp(-lam[i, j])) - log_pf


@numba.njit(cache=True, fastmath=FAST)
def evaluate(s, q):
    """The declaration test on the current map: ``(mass, mode_x, mode_y, est_x, est_y)``,
    the posterior mass within ``radius`` of the mode and its mean there (m)."""
    logp = s.grid
    nx, ny = logp.shape
    best = -np.inf
    bi = 0
    bj = 0
    for i in range(nx):
        for j in range(ny):
            if logp[i, j] > best:
                best = logp[i, j]
                bi = i
                bj = j
    if not math.isfinite(best):  # every cell ruled out (an absurd kappa): no mode
        return 0.0, np.nan, np.nan, np.nan, np.nan
    total = 0.0
    floor = best - NEGLIGIBLE_LOG
    for i in range(nx):
        row = logp[i]
        for j in range(ny):
            if row[j] > floor:
                total += math.exp(row[j] - best)
    cell = q[Q_CELL]
    mx = q[Q_X0] + (bi + 0.5) * cell
    my = q[Q_Y0] + (bj + 0.5) * cell
    r = q[Q_RADIUS]
    i0, i1 = _index_range(mx, r, q[Q_X0], cell, q[Q_NX])
    j0, j1 = _index_range(my, r, q[Q_Y0], cell, q[Q_NY])
    mass = 0.0
    sx = 0.0
    sy = 0.0
    for i in range(i0, i1 + 1):
        cx = q[Q_X0] + (i + 0.5) * cell
        for j in range(j0, j1 + 1):
            cy = q[Q_Y0] + (j + 0.5) * cell
            if (cx - mx) ** 2 + (cy - my) ** 2 <= r * r:
                w = math.exp(logp[i, j] - best)
                mass += w
                sx += w * cx
                sy += w * cy
    return mass / total, mx, my, sx / mass, sy / mass


@numba.njit(cache=True)
def _close_bin(s, q):
    """Apply the closed observation bin and, after ``min_hits`` detections, evaluate.
    Returns True when this evaluation is the first declaration."""
    n = s.n
    f = s.f
    detected = n[N_BIN_HIT] > 0
    n[N_BIN_SAMPLES] = 0
    n[N_BIN_HIT] = 0
    if n[N_HIST] == 0:
        return False  # no flow yet: nothing to back-track
    if detected:
        observe(s, q, n[N_HIT_T], f[F_HIT_X], f[F_HIT_Y], True)
        n[N_DETECTIONS] += 1
    else:
        observe(s, q, n[N_LAST_T], f[F_LAST_X], f[F_LAST_Y], False)
    n[N_OBSERVATIONS] += 1
    if n[N_DETECTIONS] < q[Q_MIN_HITS]:
        return False
    mass, mx, my, ex, ey = evaluate(s, q)
    declared = mass >= q[Q_P_DECLARE]
    k = n[N_ROWS]
    if k >= s.rows.shape[0]:
        return False  # no room left: the state was sized for a shorter run
    row = s.rows[k]
    row[R_T] = n[N_LAST_T] / 1e9
    row[R_DECLARED] = 1.0 if declared else 0.0
    row[R_EST_X] = ex
    row[R_EST_Y] = ey
    row[R_MASS] = mass
    row[R_MODE_X] = mx
    row[R_MODE_Y] = my
    row[R_N_DET] = n[N_DETECTIONS]
    n[N_ROWS] = k + 1
    first = declared and n[N_DECLARED] == 0
    if first:
        n[N_DECLARED] = 1
        n[N_FIRST] = k
    return first


@numba.njit(cache=True)
def chem_sample(s, q, t_ns, hit, x, y):
    """Take one chemical sample (``hit``: above the threshold) at ``t_ns`` and measured
    position ``(x, y)`` m.  Returns True when it makes the first declaration.

    Bin ``b`` holds the samples with ``(b - 1) T_o < t <= b T_o``; it closes with its
    sample at ``b T_o``, or when a later sample arrives.  An unclosed last bin is never
    applied.
    """
    n = s.n
    f = s.f
    period = np.int64(q[Q_OBS_NS])
    b = _ceil_div(np.int64(t_ns), period)
    first = False
    if n[N_BIN_SAMPLES] > 0 and b != n[N_BIN]:
        first = _close_bin(s, q)
    n[N_BIN] = b
    n[N_BIN_SAMPLES] += 1
    if hit:
        n[N_HIT_SAMPLES] += 1
        if n[N_BIN_HIT] == 0:
            n[N_BIN_HIT] = 1
            n[N_HIT_T] = t_ns
            f[F_HIT_X] = x
            f[F_HIT_Y] = y
    n[N_LAST_T] = t_ns
    f[F_LAST_X] = x
    f[F_LAST_Y] = y
    if b * period == t_ns:
        first = _close_bin(s, q) or first
    return first


@numba.njit(cache=True)
def online_step(s, q, t_ns, hit, value, x, y, fe, fn):
    """One chem sample with the flow and position measured then (the interface's step;
    ``value`` is unused: a hit is all the map needs).  True on the first declaration."""
    flow_sample(s, q, t_ns, fe, fn)
    return chem_sample(s, q, t_ns, hit, x, y)
