"""Measurements of one run's streams that the fidelity table compares with the paper.

Pure functions on arrays (a mission's ``nav`` and ``flow`` columns, or a simulated
run's samples at the same rates); ``docs/montecarlo.md`` defines each:

- :func:`heading_rates`: the turn rate between consecutive nav fixes (the paper's
  REMUS: guidance limit :data:`cptlogs.evaluation.paper.GUIDANCE_TURN_RATE_DPS`, hard maximum
  :data:`cptlogs.evaluation.paper.MAX_TURN_RATE_DPS`);
- :func:`flow_speed_range`: the 5th and 95th percentiles of the measured flow speed
  in the window of the paper's Fig. 5(a), :data:`cptlogs.evaluation.paper.PAPER_FLOW_WINDOW_S`.
"""

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from cptlogs.errors import DatasetError
from cptlogs.evaluation.paper import GUIDANCE_TURN_RATE_DPS, PAPER_FLOW_WINDOW_S

TURN_RATE_TOLERANCE_DPS = 1e-6
"""A rate counts as above a limit only when it exceeds it by more than this (deg/s), so
that a vehicle turning exactly at its limit is not counted through float rounding."""
FLOW_PERCENTILES = (5.0, 95.0)
"""The flow-speed percentiles that stand for Fig. 5(a)'s range 0.86-1.17 m/s."""


@dataclass(frozen=True)
class HeadingRates:
    """Turn rates between consecutive fixes: the largest (deg/s, NaN with no interval),
    the number of intervals and how many exceeded ``limit_dps``."""

    max_dps: float
    n_intervals: int
    n_over_limit: int
    limit_dps: float


def heading_rates(t_s: npt.ArrayLike, heading_deg: npt.ArrayLike,
                  limit_dps: float = GUIDANCE_TURN_RATE_DPS) -> HeadingRates:
    """The turn rates of a heading series: ``|wrapped difference| / time step`` per interval.

    ``t_s`` strictly increasing (s), ``heading_deg`` compass degrees; the difference is
    wrapped into [-180, 180), so 359 -> 1 deg is a 2 deg turn.  An interval is over the
    limit when its rate exceeds ``limit_dps`` by more than :data:`TURN_RATE_TOLERANCE_DPS`.
    """
    t = np.asarray(t_s, dtype=float)
    heading = np.asarray(heading_deg, dtype=float)
    if t.shape != heading.shape or t.ndim != 1:
        raise DatasetError(f"heading series: {t.size} times for {heading.size} headings")
    dt = np.diff(t)
    if np.any(~(dt > 0)):
        raise DatasetError("heading series: times must be finite and strictly increasing")
    with np.errstate(invalid="ignore"):
        turn = np.mod(np.diff(heading) + 180.0, 360.0) - 180.0
    rate = np.abs(turn) / dt
    if np.any(np.isnan(rate)):
        raise DatasetError("heading series: a heading is NaN or infinite")
    return HeadingRates(
        max_dps=float(rate.max()) if len(rate) else math.nan, n_intervals=len(rate),
        n_over_limit=int(np.count_nonzero(rate > limit_dps + TURN_RATE_TOLERANCE_DPS)),
        limit_dps=limit_dps)


def flow_speed_range(t_s: npt.ArrayLike, east_mps: npt.ArrayLike, north_mps: npt.ArrayLike,
                     window_s: tuple[float, float] = PAPER_FLOW_WINDOW_S,
                     percentiles: tuple[float, float] = FLOW_PERCENTILES,
                     ) -> tuple[float, float]:
    """The ``percentiles`` (linear interpolation, numpy's default) of the measured flow
    speed ``hypot(east, north)`` (m/s) over the samples with ``t_s`` in ``window_s``
    (inclusive); NaN, NaN when no finite sample falls in the window."""
    t = np.asarray(t_s, dtype=float)
    east, north = np.asarray(east_mps, dtype=float), np.asarray(north_mps, dtype=float)
    if not t.shape == east.shape == north.shape:
        raise DatasetError(f"flow series: {t.size} times for {east.size} east and "
                           f"{north.size} north velocities")
    speed = np.hypot(east, north)
    inside = speed[(t >= window_s[0]) & (t <= window_s[1]) & np.isfinite(speed)]
    if not len(inside):
        return math.nan, math.nan
    low, high = np.percentile(inside, percentiles)
    return float(low), float(high)
