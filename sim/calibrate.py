"""Calibration of the simulator to the paper, on training seeds only; rerun it to check.

``python -m cptlogs.sim.calibrate [--stages flow,plume,behaviour] [--workers N] [--runs N]``
prints, per stage, every candidate with its measurements and objective, then the chosen
values.  The stages run in order, each starting from the values the previous stages
chose (and from :class:`~cptlogs.sim.params.SimParams` defaults for the rest):

1. ``flow``: the corner-noise gain ``noise_g_mps05``.  Measured: the flow speed the
   vehicle's ADCP reads in the paper's Fig. 5(a) window ``t`` in [26.69, 234.30] s; per
   run its 5th and 95th percentiles; objective ``(median p5 - 0.86)^2 + (median p95 -
   1.17)^2`` (m/s)^2, the paper's range [0.86, 1.17] m/s.
2. ``plume``: the intermittency — filament growth ``gamma_m2ps`` (the release stays 5
   filaments/s, paper).  Measured: hits and LCDPs of 1000 s runs in observe mode;
   objective
   ``ln(median hits / 4066)^2 + ln(median LCDPs / 38)^2`` (paper Fig. 6(a)).
3. ``behaviour``: the geometry the paper leaves open — leaf length ``d_leaf_m`` and the
   Track-Out offset ``track_out_offset_deg``.  Measured: Table II over whole runs;
   objective: the sum of squared differences from the paper's Table II, each divided by
   its sampling error for a batch of this size (success rate, mean and STD of the
   error, the three error groups, mean and STD of the identification time), plus
   :data:`BEHAVIOUR_WATCH_WEIGHT` times the plume stage's objective on its seeds (the
   geometry also sets how often the vehicle loses contact, hence the LCDPs).
4. ``approach``: what sets where the last hits fall near the source — the
   fluorometer's response time ``sensor_tau_s`` (a lagging sensor misses the thin
   fresh filaments there) and the Track-In offset ``track_in_offset_deg``; the
   behaviour stage's objective.
5. ``intermittency``: the fluorometer's gain ``gain_v_m3``, i.e. the filament amount
   relative to the detection threshold, which sets how far down-flow a filament stays
   detectable and so how often the vehicle loses contact there (the paper's cause of
   spurious identifications).  Objective: the Table II rows of lost contact — success
   rate, spurious and over-time counts as squared z-scores against the paper's 968, 31
   and 1 in 1000 — plus :data:`BEHAVIOUR_WATCH_WEIGHT` times the plume stage's
   objective (the gain also sets the hits of a long run).  The error rows are left
   out: they are set near the source, where every candidate's filaments are
   detectable, and did not move beyond their sampling error.

6. ``navigation`` (optional, not in the default chain: run it with ``--stages
   navigation``): the navigation error ``nav_drift_sigma_m`` (the stationary std per
   axis of a slowly varying error of the measured position, correlation time
   ``nav_drift_tau_s``), which moves the declared position, made of measured LCDP
   positions, away from the true source.  Objective: :func:`error_objective`, the
   error rows of Table II and the identification time.

Each parameter is set by one stage.  Every candidate of a stage runs on the same
seeds, and the stage keeps its incumbent (the value it started from, which its grid
holds) unless the candidate with the smallest objective beats it beyond the sampling
noise (:func:`improvement_bound`, a paired bootstrap over the seeds): a rerun from the
values a rerun chose keeps them (``docs/notes/2026-12-23-calibration-run.txt``: the last rerun).
``--start NAME=VALUE,...`` starts from other grid values instead of the defaults.

Seeds: :data:`TRAINING_SEEDS` only (2000-2999: flow 2000-2059, intermittency 2100-2299,
plume 2400-2423, behaviour 2450-2569, approach 2600-2719, navigation 2900-2999).  Never
calibrate on the held-out ranges of :data:`HELD_OUT` (documented in
``docs/simulator.md``).
"""

import argparse
import itertools
import math
import multiprocessing
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import pandas as pd

from cptlogs.evaluation.fidelity import ObserveRun, fidelity_table, to_markdown
from cptlogs.evaluation.paper import (
    PAPER_FLOW_MPS,
    PAPER_FLOW_WINDOW_S,
    PAPER_OBSERVE_HITS,
    PAPER_OBSERVE_LCDPS,
)
from cptlogs.evaluation.table2 import PAPER, summarize
from cptlogs.sim.montecarlo import default_workers, run_record
from cptlogs.sim.params import SimParams
from cptlogs.sim.run import run
from cptlogs.sim.switchrule import BOOTSTRAP_RESAMPLES, incumbent_of, keep_or_switch, paired_bound

TRAINING_SEEDS = range(2000, 3000)
"""The seeds calibration runs on."""
HELD_OUT = (range(500000, 600300), range(90000, 90200), range(1000, 1100), range(7000, 7020),
            range(700000, 701000), range(710000, 711000))
"""The seed ranges kept for measuring, never for calibration."""
STAGE_SEED0 = {"flow": 2000, "plume": 2400, "behaviour": 2450, "approach": 2600,
               "intermittency": 2100, "navigation": 2900}
GRIDS: dict[str, dict[str, Sequence[float]]] = {
    "flow": {"noise_g_mps05": (0.5, 0.6, 0.7, 0.8, 0.9)},
    "plume": {"gamma_m2ps": (0.001, 0.003)},
    "behaviour": {"d_leaf_m": (6.0, 9.0, 12.0, 15.0), "track_out_offset_deg": (60.0, 80.0)},
    "approach": {"sensor_tau_s": (0.0, 0.05, 0.1, 0.3), "track_in_offset_deg": (20.0, 40.0)},
    "intermittency": {"gain_v_m3": (0.1, 0.04, 0.02)},
    "navigation": {"nav_drift_sigma_m": (0.0, 1.0, 1.5, 1.75, 2.0, 2.5)},
}
DEFAULT_RUNS = {"flow": 60, "plume": 24, "behaviour": 120, "approach": 120, "intermittency": 200,
                "navigation": 100}
OPTIONAL_STAGES = ("navigation",)
"""Stages a plain rerun skips (``--stages`` names them): the navigation error is off by
default, a modelling choice left to whoever switches it on (``docs/simulator.md``)."""
DEFAULT_STAGES = tuple(stage for stage in GRIDS if stage not in OPTIONAL_STAGES)
"""The stages a plain ``python -m cptlogs.sim.calibrate`` runs, in order."""


def measure(params: SimParams, seed: int, observe: bool,
            held_out: bool = False) -> dict[str, Any]:
    """One run's row of the per-run table (:func:`cptlogs.sim.montecarlo.run_record`: Table II,
    hits, LCDPs, the flow-speed percentiles in Fig. 5(a)'s window, heading rates and
    water speed, measured as a campaign measures them).

    Calibration (``held_out`` false) accepts training seeds only; the one evaluation
    (:func:`evaluate_held_out`) held-out seeds only.
    """
    is_held_out = any(seed in held for held in HELD_OUT)
    if held_out != is_held_out or not (held_out or seed in TRAINING_SEEDS):
        raise ValueError(f"seed {seed} is not a {'held-out' if held_out else 'training'} seed")
    return run_record(run(params, seed, observe=observe), "")


def _batch(params: SimParams, seeds: Sequence[int], observe: bool,
           held_out: bool = False) -> list[dict[str, Any]]:
    return [measure(params, seed, observe, held_out) for seed in seeds]


def evaluate(pool: ProcessPoolExecutor, workers: int, params: SimParams,
             seeds: Sequence[int], observe: bool, held_out: bool = False) -> pd.DataFrame:
    """:func:`measure` of every seed on ``workers`` processes, as a table sorted by seed."""
    size = max(1, min(10, math.ceil(len(seeds) / (8 * workers))))
    chunks = [seeds[i:i + size] for i in range(0, len(seeds), size)]
    futures = [pool.submit(_batch, params, chunk, observe, held_out) for chunk in chunks]
    rows = [row for future in futures for row in future.result()]
    return pd.DataFrame(rows).sort_values("seed", ignore_index=True)


def flow_objective(runs: pd.DataFrame) -> tuple[float, dict[str, float]]:
    """Distance of the median run's 5th-95th percentile from the paper's range."""
    p5, p95 = runs["flow_p05_mps"].median(), runs["flow_p95_mps"].median()
    j = (p5 - PAPER_FLOW_MPS[0]) ** 2 + (p95 - PAPER_FLOW_MPS[1]) ** 2
    return j, {"median p5": p5, "median p95": p95}


def plume_objective(runs: pd.DataFrame) -> tuple[float, dict[str, float]]:
    """Log-distance of the median hits and LCDPs of observe runs from Fig. 6(a)'s."""
    hits, lcdps = runs["n_hits"].median(), runs["n_lcdps"].median()
    j = (math.log(hits / PAPER_OBSERVE_HITS) ** 2
         + math.log(max(lcdps, 1.0) / PAPER_OBSERVE_LCDPS) ** 2)
    return j, {"median hits": hits, "median LCDPs": lcdps}


def behaviour_objective(runs: pd.DataFrame) -> tuple[float, dict[str, float]]:
    """Sum of squared z-scores of Table II against the paper's, for this batch size.

    The spurious count's z is Poisson at the paper's rate (31 in 1000).
    """
    t, p = summarize(runs), PAPER
    n = t.n_runs
    nv = max(t.n_valid, 1)
    share = (t.share(t.n_within_2_m), t.share(t.n_2_5_m), t.share(t.n_5_10_m))
    paper_share = (p.share(p.n_within_2_m), p.share(p.n_2_5_m), p.share(p.n_5_10_m))
    z = [(t.success_rate - p.success_rate) / math.sqrt(p.success_rate
                                                       * (1 - p.success_rate) / n),
         (t.error_mean_m - p.error_mean_m) / (p.error_std_m / math.sqrt(nv)),
         (t.error_std_m - p.error_std_m) / (p.error_std_m / math.sqrt(2 * nv)),
         (t.ident_mean_s - p.ident_mean_s) / (p.ident_std_s / math.sqrt(nv)),
         (t.ident_std_s - p.ident_std_s) / (p.ident_std_s / math.sqrt(2 * nv))]
    z += [(a - b) / math.sqrt(b * (1 - b) / nv) for a, b in zip(share, paper_share,
                                                                 strict=True)]
    expected = n * p.n_spurious / p.n_runs
    z.append((t.n_spurious - expected) / math.sqrt(expected))
    j = float(np.nansum(np.square(z))) if np.isfinite(z).all() else math.inf
    return j, {"success": t.success_rate, "spurious": t.n_spurious,
               "error": t.error_mean_m, "error std": t.error_std_m,
               "<2 m": share[0], "2-5 m": share[1], "5-10 m": share[2],
               "ident": t.ident_mean_s, "ident std": t.ident_std_s,
               "run time": runs["total_time_s"].mean()}


def contact_objective(runs: pd.DataFrame) -> tuple[float, dict[str, float]]:
    """Squared z-scores of the success rate, spurious and over-time counts against the
    paper's (binomial for the rate, Poisson for the counts), for this batch size."""
    t, p = summarize(runs), PAPER
    n = t.n_runs
    z = [(t.success_rate - p.success_rate)
         / math.sqrt(p.success_rate * (1 - p.success_rate) / n)]
    for ours, paper in ((t.n_spurious, p.n_spurious), (t.n_overtime, p.n_overtime)):
        expected = n * paper / p.n_runs
        z.append((ours - expected) / math.sqrt(expected))
    shown = behaviour_objective(runs)[1]
    shown["over-time"] = t.n_overtime
    return float(np.sum(np.square(z))), shown


def error_objective(runs: pd.DataFrame) -> tuple[float, dict[str, float]]:
    """Squared z-scores of the error rows of Table II (mean, STD, the three groups) and of
    the identification time's mean and STD against the paper's, for this batch size: the
    rows a navigation error moves, and the time it could lengthen (a drift that separates
    the LCDPs of one SIZ box delays the declaration)."""
    shown = behaviour_objective(runs)[1]
    t, p = summarize(runs), PAPER
    nv = max(t.n_valid, 1)
    z = [(t.error_mean_m - p.error_mean_m) / (p.error_std_m / math.sqrt(nv)),
         (t.error_std_m - p.error_std_m) / (p.error_std_m / math.sqrt(2 * nv)),
         (t.ident_mean_s - p.ident_mean_s) / (p.ident_std_s / math.sqrt(nv)),
         (t.ident_std_s - p.ident_std_s) / (p.ident_std_s / math.sqrt(2 * nv))]
    for ours, paper in ((t.n_within_2_m, p.n_within_2_m), (t.n_2_5_m, p.n_2_5_m),
                        (t.n_5_10_m, p.n_5_10_m)):
        b = p.share(paper)
        z.append((ours / nv - b) / math.sqrt(b * (1 - b) / nv))
    shown["over-time"] = t.n_overtime
    j = float(np.sum(np.square(z))) if np.isfinite(z).all() else math.inf
    return j, shown


OBJECTIVES = {"flow": flow_objective, "plume": plume_objective,
              "behaviour": behaviour_objective, "approach": behaviour_objective,
              "intermittency": contact_objective, "navigation": error_objective}
RUN_LIMITS_S = {"flow": PAPER_FLOW_WINDOW_S[1], "plume": 1000.0, "behaviour": None,
                "approach": None, "intermittency": None, "navigation": None}
WATCHED_STAGES = ("behaviour", "approach", "intermittency")
"""Stages whose objective adds the plume stage's on its seeds (hits and LCDPs)."""
BEHAVIOUR_WATCH_WEIGHT = 10.0
"""Weight of the plume stage's objective (hits and LCDPs of observe runs) in the behaviour
stage's: a factor 1.37 off in LCDPs then counts as one standard error of Table II."""
CALIBRATION_SEED = 20261223
"""Seed of the bootstrap's generator (the runs' own seeds are the stages')."""


@dataclass(frozen=True)
class Batch:
    """One candidate's measurements: its stage's runs (sorted by seed) and, for the
    :data:`WATCHED_STAGES`, the observe runs on the plume stage's seeds."""

    runs: pd.DataFrame
    watch: pd.DataFrame | None = None

    def resampled(self, rows: np.ndarray, watch_rows: np.ndarray | None) -> "Batch":
        """The batch with its runs (and observe runs) taken at these row positions."""
        watch = None if self.watch is None else self.watch.iloc[watch_rows]
        return Batch(self.runs.iloc[rows], watch)


def stage_objective(stage: str, batch: Batch) -> tuple[float, dict[str, float]]:
    """The stage's objective of one candidate's batch, and the measurements it prints."""
    j, shown = OBJECTIVES[stage](batch.runs)
    if batch.watch is not None:
        j_watch, shown_watch = plume_objective(batch.watch)
        j += BEHAVIOUR_WATCH_WEIGHT * j_watch
        shown = {**shown, **shown_watch}
    return j, shown


def improvement_bound(stage: str, incumbent: Batch, candidate: Batch,
                      rng: np.random.Generator, level: float,
                      resamples: int = BOOTSTRAP_RESAMPLES) -> float:
    """Upper one-sided ``1 - level`` bootstrap bound of the candidate's objective minus
    the incumbent's.

    Both batches ran on the same seeds, so the seeds are resampled in pairs (one draw
    of row positions serves both): what is left is the candidates' difference, not
    the seeds' (:func:`cptlogs.sim.switchrule.paired_bound`; the observe runs of a watched
    stage are resampled in pairs too).  A bound below zero says the candidate is better
    beyond the sampling noise of this batch size; a resample where neither objective is
    finite counts as no improvement.
    """
    if not incumbent.runs["seed"].reset_index(drop=True).equals(
            candidate.runs["seed"].reset_index(drop=True)):
        raise ValueError("the two candidates did not run on the same seeds")
    sizes = [len(incumbent.runs)] + ([] if incumbent.watch is None else [len(incumbent.watch)])

    def difference(rows: np.ndarray, watch_rows: np.ndarray | None = None) -> float:
        return (stage_objective(stage, candidate.resampled(rows, watch_rows))[0]
                - stage_objective(stage, incumbent.resampled(rows, watch_rows))[0])

    return paired_bound(sizes, difference, rng, level, resamples)


def _measure_candidate(pool: ProcessPoolExecutor, workers: int, stage: str,
                       params: SimParams, seeds: Sequence[int]) -> Batch:
    limit = RUN_LIMITS_S[stage]
    observe = limit is not None
    runs = evaluate(pool, workers, params if limit is None else replace(params, t_max_s=limit),
                    seeds, observe)
    if stage not in WATCHED_STAGES:
        return Batch(runs)
    watch_seeds = range(STAGE_SEED0["plume"], STAGE_SEED0["plume"] + DEFAULT_RUNS["plume"])
    return Batch(runs, evaluate(pool, workers, replace(params, t_max_s=1000.0),
                                list(watch_seeds), True))


def calibrate_stage(pool: ProcessPoolExecutor, workers: int, stage: str, base: SimParams,
                    runs: int, rng: np.random.Generator, echo: Any = print) -> dict[str, Any]:
    """Try every candidate of ``GRIDS[stage]`` on ``base``; print them; return the chosen.

    The incumbent (``base``'s own values, which every grid holds) stays unless the
    candidate with the smallest objective beats it beyond the sampling noise
    (:func:`improvement_bound`): the rule of :mod:`cptlogs.sim.switchrule`.
    """
    grid = GRIDS[stage]
    incumbent = incumbent_of(grid, base, stage)
    seeds = list(range(STAGE_SEED0[stage], STAGE_SEED0[stage] + runs))
    echo(f"\n== {stage}: seeds {seeds[0]}-{seeds[-1]}, {len(seeds)} runs per candidate")
    tried: dict[tuple[float, ...], tuple[float, Batch]] = {}
    for values in itertools.product(*grid.values()):
        chosen: dict[str, Any] = dict(zip(grid, values, strict=True))
        start = time.perf_counter()
        batch = _measure_candidate(pool, workers, stage, replace(base, **chosen), seeds)
        j, shown = stage_objective(stage, batch)
        text = ", ".join(f"{k} {_fmt(v)}" for k, v in {**chosen, **shown}.items())
        echo(f"  {text}: objective {j:.4g} ({time.perf_counter() - start:.0f} s)")
        tried[values] = (j, batch)
    here = tuple(incumbent.values())
    kept, line = keep_or_switch(
        {values: j for values, (j, _) in tried.items()}, here, list(grid),
        lambda best, level: improvement_bound(stage, tried[here][1], tried[best][1], rng, level))
    echo(f"  {line}")
    return dict(zip(grid, kept, strict=True))


def evaluate_held_out(pool: ProcessPoolExecutor, workers: int, params: SimParams,
                      seed0: int, runs: int, observe_runs: int) -> pd.DataFrame:
    """Measure ``params`` once on the held-out seeds ``seed0 ..`` and print every target.

    ``runs`` whole runs give Table II, the run time, the heading rate, the water speed
    and the flow range; the first ``observe_runs`` seeds again in observe mode for
    1000 s give the hits and LCDPs of Fig. 6(a).  Returns the per-run table.
    """
    seeds = list(range(seed0, seed0 + runs))
    table = evaluate(pool, workers, params, seeds, False, held_out=True)
    watch = evaluate(pool, workers, replace(params, t_max_s=1000.0),
                     seeds[:observe_runs], True, held_out=True)
    print(f"held-out seeds {seeds[0]}-{seeds[-1]}, {len(seeds)} runs")
    print(to_markdown(fidelity_table(table, observe_runs_of(watch))), end="")
    return table


def observe_runs_of(watch: pd.DataFrame) -> list[ObserveRun]:
    """The observe runs of a table of :func:`measure` rows, for the fidelity table."""
    return [ObserveRun(int(r.seed), float(r.total_time_s), int(r.n_hits), int(r.n_lcdps))
            for r in watch.itertuples()]


def _fmt(value: float) -> str:
    return f"{value:.3g}" if isinstance(value, float) else str(value)


def main(argv: Sequence[str] | None = None) -> dict[str, float]:
    """The command line: run the stages, print every candidate and the chosen values."""
    parser = argparse.ArgumentParser(prog="python -m cptlogs.sim.calibrate", description=__doc__
                                     .split("\n\n")[0])
    parser.add_argument("--stages", default=",".join(DEFAULT_STAGES))
    parser.add_argument("--workers", type=int, default=default_workers())
    parser.add_argument("--runs", type=int, help="runs per candidate (default per stage)")
    parser.add_argument("--held-out", type=int, metavar="SEED0",
                        help="instead of calibrating, evaluate the defaults once on held-out "
                        "seeds from SEED0 (--runs, default 1000) and print every target")
    parser.add_argument("--save", help="with --held-out: write the per-run table (CSV) here")
    parser.add_argument("--start", default="", metavar="NAME=VALUE,...",
                        help="start from these values instead of the defaults (each must be "
                        "in its stage's grid), e.g. gain_v_m3=0.04: checks that a stage "
                        "leaves a poor incumbent")
    args = parser.parse_args(argv)
    if args.held_out is not None:
        return _held_out(args)
    stages = [s for s in args.stages.split(",") if s]
    unknown = sorted(set(stages) - set(GRIDS))
    if unknown:
        parser.error(f"unknown stage(s) {unknown}; stages are {list(GRIDS)}")
    try:
        params, chosen = replace(SimParams(), **parse_start(args.start)), {}
    except (TypeError, ValueError) as err:
        parser.error(f"--start: {err}")
    rng = np.random.default_rng(CALIBRATION_SEED)
    start = time.perf_counter()
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(args.workers, mp_context=context) as pool:
        for stage in stages:
            found = calibrate_stage(pool, args.workers, stage, params,
                                    args.runs or DEFAULT_RUNS[stage], rng)
            chosen.update(found)
            params = replace(params, **found)
    print(f"\nchosen values ({time.perf_counter() - start:.0f} s): {chosen}")
    return chosen


def parse_start(text: str) -> dict[str, Any]:
    """``"a=1,b=2"`` as ``{"a": 1.0, "b": 2.0}``: values of the stages' grids only."""
    grids = {name: values for grid in GRIDS.values() for name, values in grid.items()}
    start = {}
    for item in filter(None, text.split(",")):
        name, _, value = item.partition("=")
        if name not in grids:
            raise ValueError(f"{name!r} is not set by any stage (they set {sorted(grids)})")
        if float(value) not in grids[name]:
            raise ValueError(f"{name}={value} is not in its grid {tuple(grids[name])}")
        start[name] = float(value)
    return start


def _held_out(args: argparse.Namespace) -> dict[str, float]:
    start = time.perf_counter()
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(args.workers, mp_context=context) as pool:
        table = evaluate_held_out(pool, args.workers, SimParams(), args.held_out,
                                  args.runs or 1000, 20)
    if args.save:
        table.to_csv(args.save, index=False)
    print(f"wall time {time.perf_counter() - start:.0f} s, {args.workers} workers")
    return {}


if __name__ == "__main__":
    main()
