"""Last chemical detection points (LCDPs): where the vehicle lost the plume for ``lam`` seconds.

:func:`find_lcdps` is the rule on plain arrays (integer nanoseconds, so the
"gap of exactly lam" edge is exact); :func:`lcdp_columns` applies it to a
mission and attaches position and flow (:func:`extract_lcdps`: the same as a
DataFrame).  ``docs/algorithm.md`` defines both.
"""

import logging
import math
from typing import TYPE_CHECKING

import numba
import numpy as np

from cptlogs.angles import flow_direction_speed
from cptlogs.dataset import Mission
from cptlogs.errors import ReplayError
from cptlogs.geo import LocalFrame
from cptlogs.replay.paramchecks import check_lam
from cptlogs.timefmt import NS_PER_S

if TYPE_CHECKING:
    import pandas as pd

log = logging.getLogger(__name__)

REQUIRED_STREAMS = ("chem", "nav", "flow")

LCDP_COLUMNS = (
    "t_last_s", "x_m", "y_m", "lat", "lon", "value", "f_dir_deg", "f_mag_mps",
    "t_eval_s", "eval_east_mps", "eval_north_mps", "t_last_ns", "t_eval_ns",
)
"""Float64 columns, then the two times again as exact int64 ns since ``t0``."""


def lam_ns(lam_s: float) -> int:
    """``lam_s`` seconds as integer nanoseconds; raises :class:`ReplayError` unless in
    0 .. :data:`~cptlogs.replay.paramchecks.MAX_LAM_S`."""
    check_lam(lam_s)
    return round(lam_s * NS_PER_S)


@numba.njit(cache=True)
def contact_lost(gap: np.ndarray | np.integer | float,
                 lam: np.ndarray | np.integer | float) -> np.ndarray | np.bool_ | bool:
    """The LCDP rule: a hit followed by ``gap`` without another hit ends the contact
    (its hit is an LCDP) when ``gap >= lam`` (same units; scalars or arrays).

    The one statement of the rule: :func:`find_lcdps` applies it offline, the simulated
    vehicle (:mod:`cptlogs.sim.behaviours`) online at every step.
    """
    return gap >= lam


def find_lcdps(
    t_ns: np.ndarray, value: np.ndarray, threshold: float, lam: int, t_end_ns: int
) -> tuple[np.ndarray, int]:
    """Indices into ``t_ns`` of the LCDPs, in time order, and the number of hits.

    ``t_ns``: sorted sample times (int64 ns); a hit is ``value > threshold``.  A hit
    is an LCDP when the next hit comes ``lam`` ns or more after it, or, for the last
    hit, when ``t_end_ns`` (the end of the log) is ``lam`` ns or more after it.
    """
    hits = np.flatnonzero(np.asarray(value, dtype=float) > threshold)
    if len(hits) == 0:
        return hits, 0
    t_hit = np.asarray(t_ns, dtype=np.int64)[hits]
    following = np.append(t_hit[1:], np.int64(t_end_ns))  # the last hit's: the log's end
    ends = contact_lost.py_func(following - t_hit, np.int64(lam))  # numpy does it at once
    return hits[ends], len(hits)


def lcdp_times(mission: Mission, threshold: float,
               lam: int) -> tuple[np.ndarray, np.ndarray, int]:
    """The LCDPs of the mission's chem stream by :func:`find_lcdps`, the log's end being
    its last sample: their row indices, their times (int64 ns since the mission's ``t0``)
    and the number of hits.  An empty table has none."""
    t_ns = mission.column("chem", "time")
    value = np.asarray(mission.column("chem", "value"), dtype=float)
    t_end_ns = int(t_ns[-1]) if len(t_ns) else 0
    index, n_hits = find_lcdps(t_ns, value, threshold, lam, t_end_ns)
    return index, t_ns[index] - np.int64(mission.meta.t0_ns), n_hits


def check_streams(mission: Mission) -> None:
    """Raise :class:`ReplayError` naming the missing streams a replay needs."""
    missing = [s for s in REQUIRED_STREAMS if s not in mission.streams]
    if missing:
        raise ReplayError(
            f"mission {mission.meta.mission_id!r} has no {' or '.join(missing)} stream: "
            "a replay needs chem, nav and flow (see docs/dataset.md)"
        )


def _warn_outside(mission: Mission, stream: str, t_s: np.ndarray, what: str) -> None:
    span = mission.t_s(stream)
    outside = int(np.count_nonzero((t_s < span[0]) | (t_s > span[-1]))) if len(span) else 0
    if outside:
        log.warning("mission %r: %d LCDP %s fall outside the %s stream (%.3f..%.3f s); "
                    "its first or last sample is held", mission.meta.mission_id, outside,
                    what, stream, span[0], span[-1])


def _latlon(mission: Mission, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    origin = mission.meta.origin
    if origin is None:
        return np.full(len(x), np.nan), np.full(len(x), np.nan)
    return LocalFrame(origin.lat, origin.lon).to_latlon(x, y)


def extract_lcdps(
    mission: Mission, lam_s: float, threshold: float | None = None
) -> tuple["pd.DataFrame", int]:
    """The LCDPs of ``mission`` as a DataFrame of :data:`LCDP_COLUMNS` (:func:`lcdp_columns`),
    and the number of hits."""
    import pandas as pd

    columns, n_hits = lcdp_columns(mission, lam_s, threshold)
    return pd.DataFrame(columns), n_hits


def lcdp_columns(
    mission: Mission, lam_s: float, threshold: float | None = None
) -> tuple[dict[str, np.ndarray], int]:
    """The LCDPs of ``mission``, each of :data:`LCDP_COLUMNS` an array (one value per LCDP,
    in time order), and the number of hits.

    Times are seconds since the mission's ``t0``; ``t_eval_s = t_last_s + lam_s``;
    ``t_last_ns`` and ``t_eval_ns`` are the same times in exact int64 ns since ``t0``
    (float seconds since a ``t0`` years earlier are off by tens of ns).
    Position is nav interpolated at ``t_last`` (``lat``, ``lon``: its projection when
    the mission has an origin, else NaN); ``f_dir_deg`` (compass, toward) and
    ``f_mag_mps`` are the flow at ``t_last``; ``eval_east_mps``, ``eval_north_mps``
    the flow at ``t_eval``.  ``threshold`` defaults to ``mission.meta.chem.threshold``.
    """
    check_streams(mission)
    lam = lam_ns(lam_s)
    threshold = mission.meta.chem.threshold if threshold is None else threshold
    if not math.isfinite(threshold):
        raise ReplayError(f"threshold must be a finite number, got {threshold!r}")
    value = np.asarray(mission.column("chem", "value"), dtype=float)
    if len(value) == 0:
        raise ReplayError(f"mission {mission.meta.mission_id!r}: the chem stream is empty")
    index, t_last_ns, n_hits = lcdp_times(mission, threshold, lam)
    t_last, t_eval = t_last_ns / NS_PER_S, (t_last_ns + lam) / NS_PER_S
    _warn_outside(mission, "nav", t_last, "positions")
    _warn_outside(mission, "flow", np.concatenate([t_last, t_eval]), "flows")
    x, y = mission.position_at(t_last)
    lat, lon = _latlon(mission, x, y)
    east, north = mission.flow_at(t_last)
    f_dir, f_mag = flow_direction_speed(east, north)
    eval_east, eval_north = mission.flow_at(t_eval)
    columns = (t_last, x, y, lat, lon, value[index], f_dir, f_mag, t_eval, eval_east,
               eval_north)
    table = {name: np.asarray(c, dtype=float)
             for name, c in zip(LCDP_COLUMNS[:-2], columns, strict=True)}
    return table | {"t_last_ns": t_last_ns, "t_eval_ns": t_last_ns + lam}, n_hits
