"""The ``likelihood`` declarer: a Bayesian source-likelihood map (after Pang & Farrell 2006).

A grid over the area holds the log-posterior of "the source is in this cell"; every
observation bin of the chemical stream, a detection or a non-detection, updates it by
back-tracking the measured flow history (spatially uniform) with a spread growing with
travel time; the method declares when the posterior mass within ``radius_m`` of the
mode reaches ``p_declare`` after ``min_hits`` detections, at the posterior mean there.
The kernels are in :mod:`cptlogs.replay.likelihood_kernel` (one step per chem sample,
the same online and offline); ``docs/declarers.md`` (``## likelihood``) has the
equations and where every default comes from.
"""

import math
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, replace
from numbers import Real
from typing import Any, cast

import numba
import numpy as np

from cptlogs.errors import ReplayError
from cptlogs.replay import announce_if_stale
from cptlogs.replay import likelihood_kernel as lk
from cptlogs.replay.method import Evaluations, Method, OnlineState, Streams, online_state
from cptlogs.replay.paramchecks import check_threshold
from cptlogs.timefmt import NS_PER_S

MAX_CELLS = 4_000_000
"""The largest grid (cells): 1 km x 1 km at 0.5 m, 32 MB for the map."""
MAX_RELEASES = 100_000
"""The most release times one observation back-tracks (``window_s / release_step_s``)."""
MAX_MIN_HITS = 1_000_000
"""The largest ``min_hits``."""
BOUNDS = ("x_min_m", "x_max_m", "y_min_m", "y_max_m")
"""The grid's bound fields of :class:`LikelihoodParams` (named as the simulator's OpArea)."""


def _number(name: str, value: object, low: float, strict: bool) -> None:
    real = cast(float, value)  # compared once a Real (numbers.Real's stub has no operators)
    ok = (not isinstance(value, bool) and isinstance(value, Real) and math.isfinite(real)
          and (real > low if strict else real >= low))
    if not ok:
        bound = "" if low == -math.inf else f" {'>' if strict else '>='} {low:g}"
        raise ReplayError(f"{name} must be a finite number{bound}, got {value!r}", option=name)


def _probability(name: str, value: object, closed_top: bool) -> None:
    real = cast(float, value)  # compared once a Real (numbers.Real's stub has no operators)
    ok = (not isinstance(value, bool) and isinstance(value, Real) and real > 0
          and (real <= 1 if closed_top else real < 1))
    if not ok:
        top = "1]" if closed_top else "1)"
        raise ReplayError(f"{name} must be a probability in (0, {top}, got {value!r}",
                          option=name)


@dataclass(frozen=True)
class LikelihoodParams:
    """Parameters of the ``likelihood`` declarer (origins in ``docs/declarers.md``).

    ``cell_m``: grid cell side (m).  ``x_min_m``, ``x_max_m``, ``y_min_m``, ``y_max_m``:
    the grid's bounds (m, local frame); each one ``None`` comes from the mission's nav
    track plus ``margin_m`` (m); online (the simulator) they must be given.
    ``radius_m``: radius (m) of the declaration disc around the map's mode.
    ``p_declare``: posterior mass in that disc that declares.  ``min_hits``: detections
    (observation bins with a hit) before the test is evaluated.  ``obs_period_s``: length
    of an observation bin (s).  ``flow_period_s``: period (s) of the resampled flow
    history.  ``window_s``: oldest release time back-tracked (s before the observation).
    ``release_step_s``: spacing of the back-tracked release times (s).  ``sigma0_m``:
    spread (m) of a filament released just now; ``sigma_mps05``: spread growth
    (m/sqrt(s)): variance ``sigma0_m**2 + sigma_mps05**2 * age``.  ``kappa_m2ps``:
    detection intensity (m^2/s): the expected detections in a bin are ``kappa_m2ps``
    times the time integral of the back-tracked density (1/m^2) over release times.
    ``p_false``: probability that a bin holds a hit the source cannot explain (false
    alarm or unmodelled transport).  ``threshold``: a hit is a chem value above it;
    ``None`` for the mission's own.
    """

    cell_m: float = 0.5
    x_min_m: float | None = None
    x_max_m: float | None = None
    y_min_m: float | None = None
    y_max_m: float | None = None
    margin_m: float = 10.0
    radius_m: float = 4.0
    p_declare: float = 0.9
    min_hits: int = 20
    obs_period_s: float = 3.0
    flow_period_s: float = 1.0
    window_s: float = 60.0
    release_step_s: float = 0.5
    sigma0_m: float = 1.0
    sigma_mps05: float = 0.5
    kappa_m2ps: float = 2.0
    p_false: float = 0.07
    threshold: float | None = None

    def __post_init__(self) -> None:
        for name in ("cell_m", "radius_m", "obs_period_s", "flow_period_s", "window_s",
                     "release_step_s", "sigma0_m", "kappa_m2ps"):
            _number(name, getattr(self, name), 0.0, strict=True)
        _number("margin_m", self.margin_m, 0.0, strict=False)
        _number("sigma_mps05", self.sigma_mps05, 0.0, strict=False)
        _probability("p_declare", self.p_declare, closed_top=True)
        _probability("p_false", self.p_false, closed_top=False)
        hits = self.min_hits
        if isinstance(hits, bool) or not isinstance(hits, int | np.integer) or not (
                1 <= hits <= MAX_MIN_HITS):
            raise ReplayError(f"min_hits must be an integer in 1 .. {MAX_MIN_HITS}, got {hits!r}",
                              option="min_hits")
        for name in ("obs_period_s", "flow_period_s"):
            if round(getattr(self, name) * NS_PER_S) < 1:
                raise ReplayError(f"{name} = {getattr(self, name)!r} s is shorter than a "
                                  "nanosecond", option=name)
        if self.window_s < self.release_step_s:
            raise ReplayError(f"window_s ({self.window_s:g} s) must be at least "
                              f"release_step_s ({self.release_step_s:g} s)",
                              option=("window_s", "release_step_s"))
        if self.n_release > MAX_RELEASES:
            raise ReplayError(f"window_s / release_step_s = {self.n_release} release times is "
                              f"more than the limit of {MAX_RELEASES}: use a longer release_step_s",
                              option="release_step_s")
        for name in BOUNDS:
            if getattr(self, name) is not None:
                _number(name, getattr(self, name), -math.inf, strict=True)
        for low, high in (("x_min_m", "x_max_m"), ("y_min_m", "y_max_m")):
            a, b = getattr(self, low), getattr(self, high)
            if a is not None and b is not None and not a < b:
                raise ReplayError(f"{low} ({a:g} m) must be less than {high} ({b:g} m)",
                                  option=(low, high))
        check_threshold(self.threshold)

    @property
    def n_release(self) -> int:
        """Number of back-tracked release times per observation."""
        return max(1, round(self.window_s / self.release_step_s))

    @property
    def bounded(self) -> bool:
        """Whether every grid bound is given (as it must be online)."""
        return all(getattr(self, name) is not None for name in BOUNDS)


def with_track_bounds(params: LikelihoodParams, x_m: np.ndarray,
                      y_m: np.ndarray) -> LikelihoodParams:
    """``params`` with each missing grid bound set from the track ``x_m``, ``y_m`` (m)
    plus ``margin_m``; :class:`ReplayError` when the track has no finite position."""
    if params.bounded:
        return params
    ok = np.isfinite(x_m) & np.isfinite(y_m)
    if not ok.any():
        raise ReplayError("no finite nav position to bound the likelihood grid: give "
                          f"{', '.join(BOUNDS)}")
    m = params.margin_m
    track = {"x_min_m": x_m[ok].min() - m, "x_max_m": x_m[ok].max() + m,
             "y_min_m": y_m[ok].min() - m, "y_max_m": y_m[ok].max() + m}
    bounds: dict[str, Any] = {name: float(track[name]) for name in BOUNDS
                              if getattr(params, name) is None}
    return replace(params, **bounds)


def grid_shape(params: LikelihoodParams) -> tuple[int, int]:
    """Cells ``(nx, ny)`` of the grid of ``params`` (bounds given); :class:`ReplayError`
    above :data:`MAX_CELLS`."""
    x_min, x_max, y_min, y_max = params.x_min_m, params.x_max_m, params.y_min_m, params.y_max_m
    if x_min is None or x_max is None or y_min is None or y_max is None:  # not bounded
        raise ReplayError(f"the likelihood grid needs its bounds {', '.join(BOUNDS)} "
                          "(offline they default to the track plus margin_m)")
    nx = (x_max - x_min) / params.cell_m
    ny = (y_max - y_min) / params.cell_m
    if not nx * ny <= MAX_CELLS:  # also an infinite span (huge bounds or margin_m)
        raise ReplayError(f"the likelihood grid would have {nx:.3g} x {ny:.3g} cells, more "
                          f"than the limit of {MAX_CELLS}: use a larger cell_m or tighter "
                          "bounds")
    return max(1, math.ceil(nx - 1e-9)), max(1, math.ceil(ny - 1e-9))


def online_vector(params: LikelihoodParams) -> np.ndarray:
    """The step's ``q`` (:data:`lk.Q_X0` ...) for ``params`` (bounds given)."""
    nx, ny = grid_shape(params)
    p = params
    q = np.empty(lk.N_Q)
    q[lk.Q_X0] = p.x_min_m
    q[lk.Q_Y0] = p.y_min_m
    q[lk.Q_CELL] = p.cell_m
    q[lk.Q_NX] = nx
    q[lk.Q_NY] = ny
    q[lk.Q_RADIUS] = p.radius_m
    q[lk.Q_P_DECLARE] = p.p_declare
    q[lk.Q_MIN_HITS] = p.min_hits
    q[lk.Q_OBS_NS] = round(p.obs_period_s * NS_PER_S)
    q[lk.Q_FLOW_NS] = round(p.flow_period_s * NS_PER_S)
    q[lk.Q_N_RELEASE] = p.n_release
    q[lk.Q_RELEASE_STEP] = p.release_step_s
    q[lk.Q_SIGMA0_SQ] = p.sigma0_m ** 2
    q[lk.Q_SIGMA_SQ] = p.sigma_mps05 ** 2
    q[lk.Q_KAPPA_DTAU] = p.kappa_m2ps * p.release_step_s
    q[lk.Q_P_FALSE] = p.p_false
    return q


def new_state(params: LikelihoodParams, n_rows: int) -> OnlineState:
    """A fresh map (uniform prior, no flow) with room for ``n_rows`` evaluations."""
    nx, ny = grid_shape(params)
    state = online_state(lk.N_INTS, lk.N_FLOATS, max(int(n_rows), 1), lk.N_COLUMNS,
                         grid=(nx, ny), history=(lk.history_length(online_vector(params)),
                                                 lk.N_HISTORY))
    state.n[lk.N_FIRST] = -1
    return state


def online_init(params: LikelihoodParams, n_samples: int, dt_ns: int) -> OnlineState:
    """The state for ``n_samples`` samples ``dt_ns`` apart: one row per observation bin."""
    span_ns = max(int(n_samples) - 1, 0) * max(int(dt_ns), 0)
    return new_state(params, span_ns // round(params.obs_period_s * NS_PER_S) + 2)


@numba.njit(cache=True)
def _replay(s, q, t_ns, hit, x, y, fe, fn):
    for i in range(len(t_ns)):
        lk.online_step(s, q, t_ns[i], hit[i], 0.0, x[i], y[i], fe[i], fn[i])


def replay_state(streams: Streams, params: LikelihoodParams) -> OnlineState:
    """The map after every sample of ``streams`` (the online step on each, with the
    position and flow there); missing bounds come from the track (:func:`with_track_bounds`)."""
    state, q = _fresh(streams, params)
    _replay(state, q, *_arrays(streams))
    return state


def _fresh(streams: Streams, params: LikelihoodParams) -> tuple[OnlineState, np.ndarray]:
    """A fresh state sized for ``streams`` and the step's ``q`` (bounds from the track)."""
    announce_if_stale()
    params = with_track_bounds(params, streams.x_m, streams.y_m)
    span_ns = int(streams.t_ns[-1] - streams.t_ns[0])
    state = new_state(params, min(len(streams.t_ns),
                                  span_ns // round(params.obs_period_s * NS_PER_S) + 2))
    return state, online_vector(params)


def _arrays(streams: Streams) -> tuple[np.ndarray, ...]:
    return (streams.t_ns, streams.hit, streams.x_m, streams.y_m, streams.east_mps,
            streams.north_mps)


@numba.njit(cache=True)
def _replay_until(s, q, start, rows, t_ns, hit, x, y, fe, fn):
    """The online step from sample ``start`` on until the state holds ``rows``
    evaluations; returns the index of the next sample (``len(t_ns)`` at the end)."""
    i = start
    while i < len(t_ns) and s.n[lk.N_ROWS] < rows:
        lk.online_step(s, q, t_ns[i], hit[i], 0.0, x[i], y[i], fe[i], fn[i])
        i += 1
    return i


def posterior(log_map: np.ndarray) -> np.ndarray:
    """The normalised posterior (probability per cell, summing to 1) of a log-posterior map,
    as :func:`~cptlogs.replay.likelihood_kernel.evaluate` normalises it: cells more than
    :data:`~cptlogs.replay.likelihood_kernel.NEGLIGIBLE_LOG` below the maximum count as 0."""
    best = np.max(log_map)
    if not math.isfinite(best):  # every cell ruled out (an absurd kappa): no posterior
        return np.zeros_like(log_map)
    p = np.exp(log_map - best)
    p[log_map <= best - lk.NEGLIGIBLE_LOG] = 0.0
    return p / p.sum()


def posterior_maps(streams: Streams, params: LikelihoodParams,
                   rows: Iterable[int]) -> Iterator[tuple[int, np.ndarray]]:
    """The posterior map (:func:`posterior` of the grid, ``[i, j]`` = cell ``i`` east,
    ``j`` north of the grid's origin) right after each evaluation ``rows`` names (0-based,
    in the order of :func:`replay`'s), as ``(row, map)``, from the same online step as
    :func:`replay`.  An evaluation the next one's sample also makes (a bin closed late by
    a sample that closes its own bin) has no map of its own and is left out.  The grid's
    bounds are those of :func:`with_track_bounds` (:func:`grid_bounds`)."""
    state, q = _fresh(streams, params)
    arrays = _arrays(streams)
    start = 0
    for row in sorted(set(rows)):
        start = _replay_until(state, q, start, row + 1, *arrays)
        if state.n[lk.N_ROWS] == row + 1:
            yield row, posterior(state.grid)
        elif state.n[lk.N_ROWS] <= row:
            return


def grid_bounds(streams: Streams, params: LikelihoodParams) -> tuple[float, float, float]:
    """The grid's origin ``(x_min_m, y_min_m)`` (its first cell's lower-left corner, m) and
    ``cell_m`` as the replay of ``params`` over ``streams`` uses them."""
    bounded = with_track_bounds(params, streams.x_m, streams.y_m)
    x_min, y_min = bounded.x_min_m, bounded.y_min_m
    if x_min is None or y_min is None:  # with_track_bounds sets every bound
        raise ReplayError("the likelihood grid has no bounds")
    return x_min, y_min, bounded.cell_m


def replay(streams: Streams, params: LikelihoodParams) -> Evaluations:
    """The offline replay: one evaluation per observation bin after ``min_hits`` detections."""
    return METHOD.online_evaluations(replay_state(streams, params))


METHOD = Method(
    name="likelihood", params=LikelihoodParams,
    summary="Bayesian source-likelihood map: declares when the posterior mass within "
            "radius_m of its mode reaches p_declare",
    replay=replay, columns=lk.ONLINE_COLUMNS, online_columns=lk.ONLINE_COLUMNS,
    online_kernel=lk.__name__, online_init=online_init, online_vector=online_vector,
    every_sample=True,
)
