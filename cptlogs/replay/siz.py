"""SIZ_M, the source-declaration rule of the paper (section II.D, Table I): the one
implementation, and the ``siz_m`` method (:data:`METHOD`, ``docs/declarers.md``).

:func:`siz_evaluate` is a numba kernel on plain arrays, called once per new
LCDP.  The offline replay (:func:`replay`, through ``cptlogs.replay.declare``; a short one
runs the same kernels interpreted, :data:`EVALUATE_ALL`), the
parameter sweep (``cptlogs.replay.sweep``) and the simulated vehicle (through
:func:`online_step`, dispatched by ``cptlogs.replay.online``) all call it;
``docs/algorithm.md`` defines the rule and the flow frame.  Its parameters,
:class:`~cptlogs.replay.sizparams.SizParams`, are in a light module of their own (the
command line's help shows their defaults without loading numba).
"""

import math
from collections.abc import Mapping

import numba
import numpy as np

from cptlogs.jit.tiered import Tiered
from cptlogs.replay import announce_if_stale
from cptlogs.replay.lcdp import LCDP_COLUMNS
from cptlogs.replay.lcdpmethod import (
    N_COMMON,
    ONLINE_LCDP_COLUMNS,
    lcdp_done,
    lcdp_online_state,
    lcdp_slots,
    lcdp_step,
    lcdp_table,
    lcdp_vector,
)
from cptlogs.replay.method import Evaluations, Method, OnlineState, Streams
from cptlogs.replay.sizparams import SizParams


@numba.njit(cache=True)
def siz_evaluate(lcdp_x, lcdp_y, k, flow_east, flow_north, eps_m, n_dec, n_m, n_ini, upflow):
    """SIZ_M at LCDP ``k``: :func:`siz_evaluate_box` without the box's members."""
    return siz_evaluate_box(lcdp_x, lcdp_y, k, flow_east, flow_north, eps_m, n_dec, n_m,
                            n_ini, upflow, np.empty(max(n_dec, 1), dtype=np.int64))


@numba.njit(cache=True)
def siz_evaluate_box(lcdp_x, lcdp_y, k, flow_east, flow_north, eps_m, n_dec, n_m, n_ini,
                     upflow, members):
    """Evaluate SIZ_M when LCDP ``k`` (0-based) has just become known.

    ``lcdp_x``, ``lcdp_y``: float64 arrays of LCDP positions (m east, north), oldest
    first; only indices ``max(0, k - n_m + 1) .. k`` are read.  ``flow_east``,
    ``flow_north``: the current flow (m/s).  Returns ``(declared, r_m, est_x, est_y,
    xf_min, xf_max, yf_min, yf_max)``: the box is in the flow frame (x downstream,
    y 90 degrees to its left, origin at the local frame's origin).  Fewer than
    ``n_ini`` kept LCDPs, or a zero or non-finite flow vector, give ``declared=False``
    and NaN for everything else.  ``members`` (int64, room for ``n_dec``) receives the
    indices of the box's LCDPs, most up-flow first, -1 after them (all -1 when not
    evaluated).
    """
    members[:] = -1
    nan = np.nan
    start = max(0, k - n_m + 1)
    count = k - start + 1
    speed = np.hypot(flow_east, flow_north)
    if count < n_ini or not (speed > 0.0 and math.isfinite(speed)):
        return False, nan, nan, nan, nan, nan, nan, nan
    ux = flow_east / speed
    uy = flow_north / speed
    xf = np.empty(count)
    yf = np.empty(count)
    order = np.empty(count, dtype=np.int64)
    for j in range(count):
        i = start + j
        xf[j] = lcdp_x[i] * ux + lcdp_y[i] * uy
        yf[j] = -lcdp_x[i] * uy + lcdp_y[i] * ux
        order[j] = j
    for j in range(1, count):  # stable insertion sort of the kept LCDPs by x_flow
        o = order[j]
        m = j - 1
        while m >= 0 and xf[order[m]] > xf[o]:
            order[m + 1] = order[m]
            m -= 1
        order[m + 1] = o
    used = min(n_dec, count)
    xf_min = xf_max = xf[order[0]]
    yf_min = yf_max = yf[order[0]]
    sum_x = 0.0
    sum_y = 0.0
    for j in range(used):
        o = order[j]
        xf_min = min(xf_min, xf[o])
        xf_max = max(xf_max, xf[o])
        yf_min = min(yf_min, yf[o])
        yf_max = max(yf_max, yf[o])
        sum_x += lcdp_x[start + o]
        sum_y += lcdp_y[start + o]
        members[j] = start + o
    r_m = np.hypot(xf_max - xf_min, yf_max - yf_min)
    if upflow:
        est_x = lcdp_x[start + order[0]]
        est_y = lcdp_y[start + order[0]]
    else:
        est_x = sum_x / used
        est_y = sum_y / used
    return r_m <= eps_m, r_m, est_x, est_y, xf_min, xf_max, yf_min, yf_max


@numba.njit(cache=True)
def box_corners(xf_min, xf_max, yf_min, yf_max, flow_east, flow_north):
    """The SIZ box's corners in the local frame (m east, north), ``x0, y0, .. x3, y3``:
    ``(xf_min, yf_min), (xf_max, yf_min), (xf_max, yf_max), (xf_min, yf_max)`` turned back
    from the frame of the flow ``flow_east``, ``flow_north`` (NaN when none)."""
    out = np.full(8, np.nan)
    speed = np.hypot(flow_east, flow_north)
    if not (speed > 0.0 and math.isfinite(speed)) or math.isnan(xf_min):
        return out
    ue = flow_east / speed
    un = flow_north / speed
    xs = (xf_min, xf_max, xf_max, xf_min)
    ys = (yf_min, yf_min, yf_max, yf_max)
    for j in range(4):
        out[2 * j] = xs[j] * ue - ys[j] * un
        out[2 * j + 1] = xs[j] * un + ys[j] * ue
    return out


EVALUATION_COLUMNS = (
    "r_m", "est_x_m", "est_y_m", "xf_min_m", "xf_max_m", "yf_min_m", "yf_max_m",
    "box_x0_m", "box_y0_m", "box_x1_m", "box_y1_m", "box_x2_m", "box_y2_m", "box_x3_m",
    "box_y3_m",
)
"""The offline evaluation's columns after the LCDP's and ``declared``: the box diagonal R,
the estimate, the box in the flow frame and its corners in the local frame (m); the
``box_members`` column (LCDP indices, most up-flow first) follows them."""


@numba.njit(cache=True)
def evaluate_all(x, y, flow_east, flow_north, eps_m, n_dec, n_m, n_ini, upflow):
    """SIZ_M at every LCDP: a bool array ``declared``, an (n, 15) array of
    :data:`EVALUATION_COLUMNS` and an (n, n_dec) array of box members (-1 padded)."""
    n = len(x)
    declared = np.zeros(n, dtype=np.bool_)
    values = np.empty((n, 15))
    members = np.full((n, max(n_dec, 1)), -1, dtype=np.int64)
    for k in range(n):
        declared[k], r, ex, ey, x0, x1, y0, y1 = siz_evaluate_box(
            x, y, k, flow_east[k], flow_north[k], eps_m, n_dec, n_m, n_ini, upflow, members[k])
        values[k, :7] = (r, ex, ey, x0, x1, y0, y1)
        values[k, 7:] = box_corners(x0, x1, y0, y1, flow_east[k], flow_north[k])
    return declared, values, members


def lcdp_arrays(
    lcdps: Mapping[str, np.ndarray],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The kernels' inputs: contiguous float64 ``x, y, eval_east, eval_north`` arrays of
    the LCDP columns (``lcdp.lcdp_columns``)."""
    x, y, east, north = (np.ascontiguousarray(lcdps[c], dtype=float)
                         for c in ("x_m", "y_m", "eval_east_mps", "eval_north_mps"))
    return x, y, east, north


INTERPRETED_BUDGET_US = 250_000.0
"""How much interpreted :func:`evaluate_all` work (us, as :func:`interpreted_cost_us`
estimates it) a process does before it loads the compiled kernel: less than the 0.4 s
that loading costs a fresh process (``cptlogs.jit.tiered``)."""

EVALUATE_ALL = Tiered(evaluate_all, INTERPRETED_BUDGET_US, announce_if_stale)
"""The offline replay's kernel, interpreted for short replays (``cptlogs.jit.tiered``)."""


def interpreted_cost_us(n_lcdps: int, n_m: int) -> float:
    """An upper estimate of :func:`evaluate_all`'s interpreted time (us) on ``n_lcdps``
    LCDPs: per LCDP 5 + 4 m + 0.2 m**2 with m = min(n_m, n_lcdps) kept LCDPs (the
    insertion sort's m**2 at its worst, every new LCDP the most up-flow), measured on the
    development machine of docs/results.md (``benchmarks/startup.py --tiers``)."""
    m = min(n_m, n_lcdps)
    return n_lcdps * (5.0 + 4.0 * m + 0.2 * m * m)


def replay(streams: Streams, params: SizParams) -> Evaluations:
    """SIZ_M at every LCDP of ``streams`` (``params.lam_s``): the LCDP columns with
    ``declared``, :data:`EVALUATION_COLUMNS` and ``box_members``."""
    lcdps = lcdp_table(streams, params.lam_s)
    x, y, east, north = lcdp_arrays(lcdps)
    declared, values, members = EVALUATE_ALL(interpreted_cost_us(len(x), params.n_m), x, y,
                                             east, north, params.eps_m, params.n_dec,
                                             params.n_m, params.n_ini, params.upflow)
    return Evaluations({**lcdps, "declared": declared,
                        **dict(zip(EVALUATION_COLUMNS, values.T, strict=True)),
                        "box_members": [tuple(int(i) for i in row if i >= 0)
                                        for row in members]})


ONLINE_COLUMNS = (*ONLINE_LCDP_COLUMNS, "r_m", "xf_min_m", "xf_max_m", "yf_min_m", "yf_max_m")
"""The online rows' columns after the common ones."""


def online_vector(params: SizParams) -> np.ndarray:
    """The step's ``q``: ``lam`` (ns), ``eps_m``, ``n_dec``, ``n_m``, ``n_ini``, ``upflow``."""
    return lcdp_vector(params.lam_s, params.eps_m, params.n_dec, params.n_m, params.n_ini,
                       float(params.upflow))


def online_init(params: SizParams, n_samples: int, dt_ns: int) -> OnlineState:
    """An empty online state for ``n_samples`` samples ``dt_ns`` apart."""
    return lcdp_online_state(params.lam_s, n_samples, dt_ns, N_COMMON + len(ONLINE_COLUMNS))


@numba.njit(cache=True)
def online_step(s, q, t_ns, hit, value, x, y, fe, fn):
    """One sample online: at a new LCDP, SIZ_M on the LCDPs so far with this sample's
    flow; returns True on the first declaration."""
    if not lcdp_step(s, q, t_ns, hit, x, y, fe, fn):
        return False
    k, lx, ly, out = lcdp_slots(s)
    declared, r, ex, ey, x0, x1, y0, y1 = siz_evaluate(lx, ly, k, fe, fn, q[1], int(q[2]),
                                                       int(q[3]), int(q[4]), q[5] > 0.5)
    out[0] = r
    out[1] = x0
    out[2] = x1
    out[3] = y0
    out[4] = y1
    return lcdp_done(s, declared, ex, ey)


METHOD = Method(
    name="siz_m", params=SizParams,
    summary="SIZ_M (the paper's rule): declare when the n_dec most up-flow of the last n_m "
            "LCDPs fit in a box of diagonal eps_m in the flow frame",
    replay=replay, columns=LCDP_COLUMNS + EVALUATION_COLUMNS + ("box_members",),
    online_columns=ONLINE_COLUMNS, online_kernel=__name__, online_init=online_init,
    online_vector=online_vector, per_lcdp=True,
)
"""The ``siz_m`` declarer (registered in :data:`~cptlogs.replay.methods.METHOD_MODULES`)."""
