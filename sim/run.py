"""One simulated CPT run: a pure function of ``(params, seed)``, returning plain arrays.

:func:`run` is what a Monte Carlo worker calls: it builds the run's
:class:`numpy.random.Generator` from the seed, draws the kernel's RNG state from
it (:mod:`cptlogs.sim.rng`) and steps the whole mission in :func:`cptlogs.sim.kernel.run_kernel`.
:func:`simulate` takes the Generator itself.  :func:`cptlogs.sim.mission.to_mission`
turns a :class:`SimResult` into a mission dataset.
"""

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from cptlogs import sim
from cptlogs.angles import compass_from_math_deg
from cptlogs.jit.cache import announce_compiling
from cptlogs.sim import kernel
from cptlogs.sim.behaviours import MODE_NAMES, control_params
from cptlogs.sim.errors import SimError
from cptlogs.sim.params import SimParams
from cptlogs.sim.rng import kernel_state

MAX_SNAPSHOT_ROWS = 10_000_000
"""Most filament rows in the snapshots of one run (about 32 bytes each, 320 MB at the limit)."""
MAX_SEED = 2**63 - 1
"""The largest seed: seeds are stored as int64 (the Monte Carlo per-run table, ``mission.json``)."""
FLOW_COLUMNS = ("t_s", "x_m", "y_m", "east_mps", "north_mps")
"""Columns of :attr:`SimResult.flow_snapshots`: snapshot time (s), node position (m), velocity
(m/s); per snapshot the nodes ``[i, j]`` of :mod:`cptlogs.sim.flowfield` with ``j`` (y) fastest."""


@dataclass(frozen=True)
class SimResult:
    """The record of one run; times are seconds since the vehicle started (step ``k * dt_s``).

    Per step: true position ``x_m``, ``y_m``; measured (nav) position ``nav_x_m``,
    ``nav_y_m``; compass ``heading_deg``; ``speed_mps`` through the water; measured
    flow ``flow_east_mps``, ``flow_north_mps``; fluorometer ``chem_v``; controller
    ``mode`` (index into :data:`cptlogs.sim.behaviours.MODE_NAMES`).  ``lcdps``: the online
    declarer's evaluations (``params.declarer``; for an LCDP method one row per LCDP),
    the columns of its :meth:`~cptlogs.replay.method.Method.online_table`: ``t_eval_s``,
    ``declared``, ``est_x_m``, ``est_y_m`` and the method's (``siz_m``: the LCDP's
    ``t_last_s``, ``x_m``, ``y_m``, flow at the evaluation, ``r_m`` and the flow-frame
    box).  ``declared``, ``decl_t_s``, ``decl_x_m``, ``decl_y_m``, ``decl_r_m`` (NaN for
    a method without R), ``decl_n_lcdps`` (evaluations up to it): the first
    declaration (NaN / 0 when none).  ``end``: ``"returned"`` (back at the start after a
    declaration) or ``"t_max"``.  ``snapshots``: filament rows ``t_s, x_m, y_m, r_m``
    when requested, else ``None``.  ``flow_snapshots``: at the same times, the flow grid
    the sensors sampled, one row per node (:data:`FLOW_COLUMNS`: time, node position,
    velocity m/s), else ``None``.  ``filament_steps``: filament advections done, spin-up
    included (a measure of work for benchmarks).
    """

    params: SimParams
    seed: int | None
    observe: bool
    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    nav_x_m: np.ndarray
    nav_y_m: np.ndarray
    heading_deg: np.ndarray
    speed_mps: np.ndarray
    flow_east_mps: np.ndarray
    flow_north_mps: np.ndarray
    chem_v: np.ndarray
    mode: np.ndarray
    lcdps: pd.DataFrame
    declared: bool
    decl_t_s: float
    decl_x_m: float
    decl_y_m: float
    decl_r_m: float
    decl_n_lcdps: int
    end: str
    snapshots: pd.DataFrame | None
    flow_snapshots: pd.DataFrame | None
    filament_steps: int

    @property
    def hits(self) -> np.ndarray:
        """Boolean per step: the fluorometer sample is above the threshold."""
        return self.chem_v > self.params.threshold_v

    @property
    def n_hits(self) -> int:
        """Number of odor-hit samples in the whole run."""
        return int(self.hits.sum())

    @property
    def error_m(self) -> float:
        """Distance (m) of the declared position from the true source (NaN if none)."""
        p = self.params
        return math.hypot(self.decl_x_m - p.source_x_m, self.decl_y_m - p.source_y_m)

    def first_time_within_s(self, radius_m: float) -> float:
        """First time (s) the vehicle's true position was within ``radius_m`` of the source."""
        d = np.hypot(self.x_m - self.params.source_x_m, self.y_m - self.params.source_y_m)
        inside = np.flatnonzero(d <= radius_m)
        return float(self.t_s[inside[0]]) if len(inside) else math.nan

    def summary(self) -> str:
        """A few lines for people: counts, the declaration and how the run ended."""
        head = (f"seed {self.seed}: {self.t_s[-1]:.2f} s simulated, {self.n_hits} hit samples, "
                f"{len(self.lcdps)} {self.unit}")
        if not self.declared:
            return f"{head}\nno declaration by t_max ({self.params.t_max_s:g} s): over-time"
        r = "" if math.isnan(self.decl_r_m) else (
            f", SIZ box diagonal R {self.decl_r_m:.2f} m <= eps_m "
            f"{self.params.declarer_spec()[1].eps_m:g} m")
        return (f"{head}\ndeclared by {self.params.declarer} at t {self.decl_t_s:.2f} s after "
                f"{self.decl_n_lcdps} {self.unit}: x {self.decl_x_m:.2f} m, "
                f"y {self.decl_y_m:.2f} m (error {self.error_m:.2f} m{r})\nend: {self.end}")

    @property
    def unit(self) -> str:
        """What the declarer's evaluations count: ``LCDPs`` or ``evaluations``."""
        return "LCDPs" if self.params.declarer_spec()[0].per_lcdp else "evaluations"

    def mode_names(self) -> np.ndarray:
        """The mode of each step as text."""
        return np.asarray(MODE_NAMES, dtype=object)[self.mode]


def run(params: SimParams, seed: int, observe: bool = False,
        snapshot_every_s: float | None = None) -> SimResult:
    """Simulate one run; the result is determined by ``params`` and ``seed`` alone.

    ``observe``: never stop on a declaration (record the first one and keep tracing
    until ``t_max_s``).  ``snapshot_every_s``: also keep every filament's state and the
    flow grid at this interval.
    """
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise SimError(f"seed must be a non-negative integer, got {seed!r}")
    if seed > MAX_SEED:
        raise SimError(f"seed {seed} is too large: seeds must be at most {MAX_SEED} (2^63 - 1)")
    return simulate(params, np.random.default_rng(int(seed)), observe, snapshot_every_s,
                    seed=int(seed))


def simulate(params: SimParams, rng: np.random.Generator, observe: bool = False,
             snapshot_every_s: float | None = None, seed: int | None = None) -> SimResult:
    """Simulate one run drawing every random number from ``rng`` (see :func:`run`).

    ``seed`` is only recorded in the result (the seed ``rng`` was made from, if any).
    """
    snap_every = _snapshot_steps(params, snapshot_every_s)
    if sim.KERNELS_STALE:
        announce_compiling("simulator")
    out = kernel.run_kernel(*kernel_args(params, rng, observe, snap_every))
    method = params.declarer_spec()[0]
    n_steps = out.n_steps
    rec = out.rec[:n_steps]
    dt = params.dt_s
    lcdps = method.online_table(out.declarer)
    first = np.flatnonzero(lcdps["declared"].to_numpy(bool))
    declared = len(first) > 0
    row = lcdps.iloc[first[0]] if declared else None
    return SimResult(
        params=params, seed=seed, observe=observe, t_s=np.arange(n_steps) * dt,
        x_m=rec["x_m"].copy(), y_m=rec["y_m"].copy(), nav_x_m=rec["nav_x_m"].copy(),
        nav_y_m=rec["nav_y_m"].copy(),
        heading_deg=compass_from_math_deg(np.degrees(rec["heading_rad"])),
        speed_mps=rec["water_speed_mps"].copy(), flow_east_mps=rec["flow_east_mps"].copy(),
        flow_north_mps=rec["flow_north_mps"].copy(), chem_v=rec["chem_v"].copy(),
        mode=out.mode[:n_steps].copy(), lcdps=lcdps, declared=declared,
        decl_t_s=float(row.t_eval_s) if row is not None else math.nan,
        decl_x_m=float(row.est_x_m) if row is not None else math.nan,
        decl_y_m=float(row.est_y_m) if row is not None else math.nan,
        decl_r_m=float(row.r_m) if row is not None and "r_m" in lcdps else math.nan,
        decl_n_lcdps=int(first[0]) + 1 if declared else 0,
        end="returned" if out.returned else "t_max",
        snapshots=_snapshots(out.snapshots[:out.n_snapshot_rows], dt) if snap_every else None,
        flow_snapshots=_flow_snapshots(params, out.flow_grids[:out.n_flow_grids], snap_every)
        if snap_every else None,
        filament_steps=int(out.filament_steps),
    )


def kernel_args(params: SimParams, rng: np.random.Generator, observe: bool = False,
                snap_every: int = 0) -> tuple[Any, ...]:
    """The arguments of :func:`cptlogs.sim.kernel.run_kernel` for one run of ``params`` drawing from
    ``rng`` (``snap_every``: steps between snapshots, 0 for none)."""
    n_spin = round(params.spinup_s / params.dt_s)
    n_max = round(params.t_max_s / params.dt_s) + 1
    method, dparams = params.declarer_spec()
    if method.online_init is None or method.online_vector is None:
        raise ValueError(f"method {method.name} has no online step")
    return (kernel.kernel_params(params), control_params(params, observe), kernel_state(rng),
            n_spin, n_max, snap_every, method.online_id,
            method.online_init(dparams, n_max, kernel.step_ns(params)),
            method.online_vector(dparams),
            float(getattr(dparams, "threshold", params.threshold_v)))


def _snapshot_steps(params: SimParams, every_s: float | None) -> int:
    if every_s is None:
        return 0
    if not (isinstance(every_s, int | float) and math.isfinite(every_s) and every_s > 0):
        raise SimError(f"snapshot interval must be a positive number of seconds, got {every_s!r}")
    steps = max(1, round(min(every_s, params.spinup_s + params.t_max_s) / params.dt_s))
    rows = (params.spinup_s + params.t_max_s) / (steps * params.dt_s) * \
        params.release_rate_hz * params.filament_lifetime_s
    if rows > MAX_SNAPSHOT_ROWS:
        raise SimError(f"snapshots every {every_s:g} s would hold about {rows:.3g} filament rows, "
                       f"more than the limit of {MAX_SNAPSHOT_ROWS}: take them less often")
    return steps


def _snapshots(snap: np.ndarray, dt: float) -> pd.DataFrame:
    return pd.DataFrame({"t_s": snap[:, 0] * dt, "x_m": snap[:, 1], "y_m": snap[:, 2],
                         "r_m": snap[:, 3]})



def _flow_snapshots(params: SimParams, grids: np.ndarray, snap_every: int) -> pd.DataFrame:
    """Grid ``m`` of ``grids`` (``m x 2 x n x n``, taken every ``snap_every`` steps) as
    :data:`FLOW_COLUMNS` rows; node ``[i, j]`` is at ``(x_min + i dx, y_min + j dy)``."""
    m, _, n, _ = grids.shape
    x = params.x_min_m + np.arange(n) * params.grid_dx_m
    y = params.y_min_m + np.arange(n) * params.grid_dy_m
    t = np.arange(m) * snap_every * params.dt_s
    return pd.DataFrame({"t_s": np.repeat(t, n * n), "x_m": np.tile(np.repeat(x, n), m),
                         "y_m": np.tile(y, n * m), "east_mps": grids[:, 0].reshape(-1),
                         "north_mps": grids[:, 1].reshape(-1)})
