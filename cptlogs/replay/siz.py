"""SIZ_M, the source-declaration rule of the paper (section II.D, Table I): the one implementation.

:func:`siz_evaluate` is a numba kernel on plain arrays, called once per new
LCDP.  The offline replay (``cptlogs.replay.declare``), the parameter sweep
(``cptlogs.replay.sweep``) and the simulated vehicle (from its own ``@njit``
code) all call it; ``docs/algorithm.md`` defines the rule and the flow frame.
"""

import math
from dataclasses import dataclass
from numbers import Real

import numba
import numpy as np

from cptlogs.errors import ReplayError

ESTIMATES = ("mean", "upflow")
MAX_COUNT = 1_000_000
"""The largest ``n_dec``, ``n_m`` and ``n_ini``: far more LCDPs than any mission makes,
and small enough for the kernels' int64 arithmetic."""


def check_count(name: str, value: object) -> None:
    """Raise :class:`ReplayError` unless ``value`` is an integer in 1 .. :data:`MAX_COUNT`
    (a count of LCDPs)."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise ReplayError(f"{name} must be a positive integer, got {value!r}")
    if value > MAX_COUNT:
        raise ReplayError(f"{name} = {value} is more than the limit of {MAX_COUNT} LCDPs")


@dataclass(frozen=True)
class SizParams:
    """SIZ_M parameters; the defaults are the paper's Table II.

    ``eps_m``: largest SIZ box diagonal R (m) that declares (``R <= eps_m``).
    ``n_dec``: number of most up-flow LCDPs forming the box.
    ``n_m``: number of most recent LCDPs kept.
    ``n_ini``: least number of kept LCDPs before SIZ_M is evaluated at all.
    ``estimate``: ``"mean"`` of the ``n_dec`` box LCDPs or the most ``"upflow"`` one.
    """

    eps_m: float = 4.0
    n_dec: int = 3
    n_m: int = 6
    n_ini: int = 3
    estimate: str = "mean"

    def __post_init__(self) -> None:
        eps = self.eps_m
        if isinstance(eps, bool) or not (isinstance(eps, Real) and math.isfinite(eps) and eps > 0):
            raise ReplayError(f"eps_m must be a positive number of metres, got {self.eps_m!r}")
        for name in ("n_dec", "n_m", "n_ini"):
            check_count(name, getattr(self, name))
        if self.n_dec > self.n_m:
            raise ReplayError(f"n_dec ({self.n_dec}) must not exceed n_m ({self.n_m})")
        if self.n_ini > self.n_m:
            raise ReplayError(f"n_ini ({self.n_ini}) must not exceed n_m ({self.n_m})")
        if self.estimate not in ESTIMATES:
            raise ReplayError(
                f"estimate must be one of {', '.join(ESTIMATES)}, got {self.estimate!r}"
            )

    @property
    def upflow(self) -> bool:
        """The ``upflow`` flag of :func:`siz_evaluate`: True for the most up-flow estimate."""
        return self.estimate == "upflow"


@numba.njit(cache=True)
def siz_evaluate(lcdp_x, lcdp_y, k, flow_east, flow_north, eps_m, n_dec, n_m, n_ini, upflow):
    """Evaluate SIZ_M when LCDP ``k`` (0-based) has just become known.

    ``lcdp_x``, ``lcdp_y``: float64 arrays of LCDP positions (m east, north), oldest
    first; only indices ``max(0, k - n_m + 1) .. k`` are read.  ``flow_east``,
    ``flow_north``: the current flow (m/s).  Returns ``(declared, r_m, est_x, est_y,
    xf_min, xf_max, yf_min, yf_max)``: the box is in the flow frame (x downstream,
    y 90 degrees to its left, origin at the local frame's origin).  Fewer than
    ``n_ini`` kept LCDPs, or a zero or non-finite flow vector, give ``declared=False``
    and NaN for everything else.
    """
    nan = np.nan
    start = max(0, k - n_m + 1)
    count = k - start + 1
    speed = math.hypot(flow_east, flow_north)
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
    r_m = math.hypot(xf_max - xf_min, yf_max - yf_min)
    if upflow:
        est_x = lcdp_x[start + order[0]]
        est_y = lcdp_y[start + order[0]]
    else:
        est_x = sum_x / used
        est_y = sum_y / used
    return r_m <= eps_m, r_m, est_x, est_y, xf_min, xf_max, yf_min, yf_max
