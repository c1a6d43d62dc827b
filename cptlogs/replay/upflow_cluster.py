"""``upflow_cluster``, a cheap baseline declarer (``docs/declarers.md``).

At each new LCDP, with every LCDP known so far and the flow measured at the evaluation:
an LCDP is *clustered* when at least ``k`` LCDPs, itself included, lie within
``radius_m`` of it (the distance is the same in the flow frame and the local frame).
The method declares as soon as one is; the estimate is the most up-flow clustered LCDP
(the smallest flow-frame x; the earliest on a tie).  A zero or non-finite flow is not
evaluated.  :func:`cluster_evaluate` is the one implementation, offline and online.
"""

import math
from dataclasses import dataclass
from numbers import Real

import numba
import numpy as np

from cptlogs.errors import ReplayError
from cptlogs.replay import announce_if_stale
from cptlogs.replay.lcdp import LCDP_COLUMNS, lam_ns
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
from cptlogs.replay.paramchecks import check_count, check_threshold
from cptlogs.replay.siz import lcdp_arrays

CLUSTER_COLUMNS = ("cluster_lcdp", "cluster_size", "xf_m")
"""Per evaluation: the index of the estimate's LCDP (-1 when none is clustered), how many
LCDPs lie within ``radius_m`` of it, and its flow-frame x (m; NaN when not evaluated)."""


@dataclass(frozen=True)
class ClusterParams:
    """``upflow_cluster`` parameters.

    ``k``: LCDPs (the candidate included) within ``radius_m`` that declare.
    ``radius_m``: the cluster radius (m).
    ``lam_s``, ``threshold``: the LCDP rule's wait (s) and hit threshold (``None``: the
    mission's), as for ``siz_m``.
    """

    k: int = 3
    radius_m: float = 4.0
    lam_s: float = 5.0
    threshold: float | None = None

    def __post_init__(self) -> None:
        check_count("k", self.k)
        r = self.radius_m
        if isinstance(r, bool) or not (isinstance(r, Real) and math.isfinite(r) and r > 0):
            raise ReplayError(f"radius_m must be a positive number of metres, got {r!r}",
                              option="radius_m")
        lam_ns(self.lam_s)
        check_threshold(self.threshold)


@numba.njit(cache=True)
def cluster_evaluate(lcdp_x, lcdp_y, k, flow_east, flow_north, n_near, radius_m):
    """Evaluate at LCDP ``k`` (0-based) over LCDPs ``0 .. k``.

    Returns ``(declared, est_x, est_y, index, size, xf)``: the most up-flow LCDP with at
    least ``n_near`` LCDPs within ``radius_m`` (``index`` -1 and NaN when none), the
    number within ``radius_m`` of it, its flow-frame x.
    """
    nan = np.nan
    speed = math.hypot(flow_east, flow_north)
    if not (speed > 0.0 and math.isfinite(speed)):
        return False, nan, nan, -1, 0, nan
    ux = flow_east / speed
    uy = flow_north / speed
    best = -1
    best_xf = nan
    best_size = 0
    for i in range(k + 1):
        size = 0
        for j in range(k + 1):
            if math.hypot(lcdp_x[j] - lcdp_x[i], lcdp_y[j] - lcdp_y[i]) <= radius_m:
                size += 1
        if size < n_near:
            continue
        xf = lcdp_x[i] * ux + lcdp_y[i] * uy
        if best < 0 or xf < best_xf:
            best, best_xf, best_size = i, xf, size
    if best < 0:
        return False, nan, nan, -1, 0, nan
    return True, lcdp_x[best], lcdp_y[best], best, best_size, best_xf


@numba.njit(cache=True)
def _evaluate_all(x, y, flow_east, flow_north, n_near, radius_m):
    n = len(x)
    declared = np.zeros(n, dtype=np.bool_)
    values = np.empty((n, 5))
    for k in range(n):
        declared[k], ex, ey, index, size, xf = cluster_evaluate(
            x, y, k, flow_east[k], flow_north[k], n_near, radius_m)
        values[k, :] = (ex, ey, float(index), float(size), xf)
    return declared, values


def replay(streams: Streams, params: ClusterParams) -> Evaluations:
    """:func:`cluster_evaluate` at every LCDP of ``streams`` (``params.lam_s``)."""
    lcdps = lcdp_table(streams, params.lam_s)
    announce_if_stale()
    declared, values = _evaluate_all(*lcdp_arrays(lcdps), params.k, params.radius_m)
    return Evaluations({**lcdps, "declared": declared, "est_x_m": values[:, 0],
                        "est_y_m": values[:, 1], "cluster_lcdp": values[:, 2].astype(np.int64),
                        "cluster_size": values[:, 3].astype(np.int64), "xf_m": values[:, 4]})


def online_vector(params: ClusterParams) -> np.ndarray:
    """The step's ``q``: ``lam`` (ns), ``k``, ``radius_m``."""
    return lcdp_vector(params.lam_s, params.k, params.radius_m)


def online_init(params: ClusterParams, n_samples: int, dt_ns: int) -> OnlineState:
    """An empty online state for ``n_samples`` samples ``dt_ns`` apart."""
    return lcdp_online_state(params.lam_s, n_samples, dt_ns,
                             N_COMMON + len(ONLINE_LCDP_COLUMNS) + len(CLUSTER_COLUMNS))


@numba.njit(cache=True)
def online_step(s, q, t_ns, hit, value, x, y, fe, fn):
    """One sample online: at a new LCDP, :func:`cluster_evaluate` with this sample's
    flow; returns True on the first declaration."""
    if not lcdp_step(s, q, t_ns, hit, x, y, fe, fn):
        return False
    k, lx, ly, out = lcdp_slots(s)
    declared, ex, ey, index, size, xf = cluster_evaluate(lx, ly, k, fe, fn, int(q[1]), q[2])
    out[0] = index
    out[1] = size
    out[2] = xf
    return lcdp_done(s, declared, ex, ey)


METHOD = Method(
    name="upflow_cluster", params=ClusterParams,
    summary="the most up-flow LCDP once k LCDPs lie within radius_m of it",
    replay=replay, columns=LCDP_COLUMNS + CLUSTER_COLUMNS,
    online_columns=ONLINE_LCDP_COLUMNS + CLUSTER_COLUMNS, online_kernel=__name__,
    online_init=online_init, online_vector=online_vector, per_lcdp=True,
)
