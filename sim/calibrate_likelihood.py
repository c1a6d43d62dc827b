"""Calibration of the ``likelihood`` declarer's free parameters on simulated training missions.

``python -m cptlogs.sim.calibrate_likelihood --missions DIR [--stage coarse|fine] [--seeds
2800:2880] [--workers N]`` simulates the training seeds in observe mode (the vehicle
never stops on a declaration, so every candidate sees the whole run) into ``DIR``
(missions already there are reused), replays every candidate of the stage's grid
(:data:`GRIDS`) offline on them, and prints
per candidate the valid rate, the mean error and the mean identification time beside
SIZ_M's (the vehicle's own online declaration, the paper's parameters), then the chosen
values.  Objective (:func:`objective`, higher is better): the valid rate minus
:data:`ERROR_WEIGHT` x the mean error of valid declarations (m) minus
:data:`TIME_WEIGHT` x the mean identification time (s) above 1.1 x SIZ_M's.  The
incumbent, the current :class:`~cptlogs.replay.likelihood.LikelihoodParams` defaults
(every grid holds them), stays unless the best candidate beats it beyond the sampling
noise of these missions (:func:`choose`, the rule of :mod:`cptlogs.sim.switchrule`).  Seeds:
:data:`cptlogs.sim.calibrate.TRAINING_SEEDS` only; the held-out ranges are refused.
``docs/declarers.md`` records the result.
"""

import argparse
import itertools
import math
import time
from collections.abc import Iterable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from cptlogs.dataset import Mission
from cptlogs.evaluation.table2 import VALID_RADIUS_M
from cptlogs.replay.compare import first_approach_s
from cptlogs.replay.likelihood import METHOD, LikelihoodParams
from cptlogs.replay.method import Streams
from cptlogs.sim.calibrate import HELD_OUT, TRAINING_SEEDS
from cptlogs.sim.mission import write_mission
from cptlogs.sim.params import SimParams
from cptlogs.sim.run import run
from cptlogs.sim.switchrule import BOOTSTRAP_RESAMPLES, incumbent_of, keep_or_switch, paired_bound

DEFAULT_SEEDS = range(2800, 2880)
"""The missions' seeds the likelihood calibration runs on."""
GRIDS: dict[str, dict[str, Sequence[Any]]] = {
    "coarse": {"kappa_m2ps": (1.0, 1.5, 2.0), "p_false": (0.07, 0.1, 0.15),
               "obs_period_s": (2.0, 3.0)},
    "fine": {"kappa_m2ps": (1.75, 2.0, 2.5), "p_false": (0.06, 0.07, 0.085),
             "obs_period_s": (2.5, 3.0, 4.0)},
}
"""The candidates of each stage (the fine one around the current defaults); every grid
holds the defaults, so a rerun from them can confirm them."""
ERROR_WEIGHT = 0.02
"""Valid-rate points one metre of mean error costs (1 m = 2 % of the runs)."""
TIME_WEIGHT = 0.01
"""Valid-rate points one second of mean identification time above 1.1 x SIZ_M's costs."""
CALIBRATION_SEED = 28002879
"""Seed of the bootstrap's generator (the missions' own seeds are :data:`DEFAULT_SEEDS`)."""


def check_training(seeds: Iterable[int]) -> list[int]:
    """``seeds`` as a list; raises ``ValueError`` for any seed outside the training range."""
    seeds = [int(s) for s in seeds]
    bad = [s for s in seeds if s not in TRAINING_SEEDS or any(s in h for h in HELD_OUT)]
    if bad:
        raise ValueError(f"seeds {bad[:5]} are not training seeds (2000-2999)")
    return seeds


def _simulate(seed: int, out_dir: str) -> str:
    path = Path(out_dir) / f"seed{seed}"
    if not path.exists():
        write_mission(run(SimParams(), seed, observe=True), path)
    return str(path)


def simulate_training(seeds: Iterable[int], out_dir: Path, workers: int = 1) -> list[Path]:
    """Observe-mode missions of ``seeds`` in ``out_dir`` (existing ones reused)."""
    seeds = check_training(seeds)
    out_dir.mkdir(parents=True, exist_ok=True)
    with ProcessPoolExecutor(workers) as pool:
        return [Path(p) for p in pool.map(_simulate, seeds, [str(out_dir)] * len(seeds))]


def outcome_row(declared: bool, t_s: float, x_m: float, y_m: float, src: Any,
                approach_s: float) -> dict[str, Any]:
    """Outcome, error (m) and identification time (s) of one declaration."""
    if not declared:
        return {"outcome": "none", "error_m": math.nan, "ident_time_s": math.nan}
    error = math.hypot(x_m - src.x_m, y_m - src.y_m)
    ident = t_s - approach_s if approach_s <= t_s else math.nan
    return {"outcome": "valid" if error <= VALID_RADIUS_M else "spurious",
            "error_m": error, "ident_time_s": ident}


def _seed(mission: Mission) -> dict[str, int]:
    return {"seed": int(mission.meta.attributes["simulator"]["seed"])}


def siz_rows(missions: Sequence[Mission]) -> pd.DataFrame:
    """SIZ_M's outcomes: the vehicle's own online declaration recorded in each mission
    (one row per mission, with its seed)."""
    rows = []
    for m in missions:
        online = m.meta.attributes["simulator"]["online"]
        declared = bool(online["declared"])
        rows.append(_seed(m) | outcome_row(
            declared, online["t_s"] or math.nan, online["x_m"] or math.nan,
            online["y_m"] or math.nan, m.meta.source, first_approach_s(m)))
    return pd.DataFrame(rows)


def likelihood_rows(streams: Sequence[Streams], params: LikelihoodParams) -> pd.DataFrame:
    """The likelihood declarer's outcomes on the missions of ``streams`` (first declaration;
    one row per mission, with its seed)."""
    rows = []
    for st in streams:
        table = METHOD.replay(st, params).table
        declared = table.index[table["declared"]]
        if len(declared) == 0:
            rows.append(_seed(st.mission)
                        | outcome_row(False, math.nan, math.nan, math.nan, None, math.nan))
            continue
        ev = table.loc[declared[0]]
        rows.append(_seed(st.mission) | outcome_row(
            True, float(ev.t_eval_s), float(ev.est_x_m), float(ev.est_y_m),
            st.mission.meta.source, first_approach_s(st.mission)))
    return pd.DataFrame(rows)


def stats(rows: pd.DataFrame) -> dict[str, float]:
    """Valid rate, spurious rate, mean error of valid runs (m), mean identification time (s)."""
    valid = rows["outcome"] == "valid"
    return {"valid": float(valid.mean()), "spurious": float((rows["outcome"] == "spurious").mean()),
            "error_m": float(rows.loc[valid, "error_m"].mean()),
            "ident_s": float(rows.loc[valid, "ident_time_s"].mean())}


def objective(s: dict[str, float], siz: dict[str, float]) -> float:
    """Higher is better: see the module docstring."""
    late = max(0.0, s["ident_s"] - 1.1 * siz["ident_s"]) if math.isfinite(s["ident_s"]) else 0.0
    error = s["error_m"] if math.isfinite(s["error_m"]) else 2 * VALID_RADIUS_M
    return s["valid"] - ERROR_WEIGHT * error - TIME_WEIGHT * late


def candidates(base: LikelihoodParams, grid: dict[str, Sequence[Any]]) -> list[LikelihoodParams]:
    """Every combination of ``grid`` over ``base``."""
    names = list(grid)
    return [replace(base, **dict(zip(names, values, strict=True)))
            for values in itertools.product(*(grid[n] for n in names))]


def improvement_bound(incumbent: pd.DataFrame, candidate: pd.DataFrame, siz: pd.DataFrame,
                      rng: np.random.Generator, level: float,
                      resamples: int = BOOTSTRAP_RESAMPLES) -> float:
    """Upper one-sided ``1 - level`` bootstrap bound of the incumbent's :func:`objective`
    minus the candidate's (their outcome tables, :func:`likelihood_rows`).

    Every candidate was replayed on the same missions, so the missions are resampled in
    pairs (:func:`cptlogs.sim.switchrule.paired_bound`): one draw of missions serves the
    incumbent, the candidate and SIZ_M (whose identification time the objective
    refers to).  A bound below zero says the candidate is better beyond the sampling
    noise of these missions.
    """
    seeds = incumbent["seed"].reset_index(drop=True)
    if not all(seeds.equals(t["seed"].reset_index(drop=True)) for t in (candidate, siz)):
        raise ValueError("the candidates and SIZ_M were not replayed on the same missions")

    def difference(rows: np.ndarray) -> float:
        siz_s = stats(siz.iloc[rows])
        return (objective(stats(incumbent.iloc[rows]), siz_s)
                - objective(stats(candidate.iloc[rows]), siz_s))

    return paired_bound([len(seeds)], difference, rng, level, resamples)


def choose(outcomes: Mapping[tuple[Any, ...], pd.DataFrame], siz: pd.DataFrame,
           incumbent: tuple[Any, ...], names: Sequence[str], rng: np.random.Generator,
           resamples: int = BOOTSTRAP_RESAMPLES) -> tuple[tuple[Any, ...], str]:
    """The candidate the rule of :mod:`cptlogs.sim.switchrule` keeps or switches to, and the line
    saying why: ``outcomes`` maps each candidate's values of ``names`` to its outcome
    table on the missions of ``siz`` (SIZ_M's outcomes there), ``incumbent`` among them."""
    siz_s = stats(siz)
    objectives = {key: objective(stats(rows), siz_s) for key, rows in outcomes.items()}

    def bound(best: tuple[Any, ...], level: float) -> float:
        return improvement_bound(outcomes[incumbent], outcomes[best], siz, rng, level, resamples)

    return keep_or_switch(objectives, incumbent, names, bound, higher_is_better=True)


def calibrate(missions: Sequence[Mission], grid: dict[str, Sequence[Any]],
              base: LikelihoodParams, rng: np.random.Generator,
              ) -> tuple[dict[str, Any], pd.DataFrame]:
    """Replay every candidate of ``grid`` over ``base`` (whose values the grid must hold:
    the incumbent); print each, the table and the decision (:func:`choose`).  Returns
    the chosen values and one row per candidate (its parameters, :func:`stats` and
    :func:`objective`, best first)."""
    incumbent = incumbent_of(grid, base, "likelihood")
    siz = siz_rows(missions)
    siz_s = stats(siz)
    print(f"SIZ_M online: {_fmt(siz_s)}", flush=True)
    streams = [Streams.of(m) for m in missions]
    rows, outcomes = [], {}
    for params in candidates(base, grid):
        t = time.perf_counter()
        key = tuple(getattr(params, n) for n in grid)
        outcomes[key] = likelihood_rows(streams, params)
        s = stats(outcomes[key])
        row = dict(zip(grid, key, strict=True)) | s | {"objective": objective(s, siz_s)}
        rows.append(row)
        print(" ".join(f"{n}={getattr(params, n)}" for n in grid), _fmt(s),
              f"objective {row['objective']:.3f} ({time.perf_counter() - t:.0f} s)", flush=True)
    table = pd.DataFrame(rows).sort_values("objective", ascending=False, ignore_index=True)
    print(table.to_string())
    chosen, line = choose(outcomes, siz, tuple(incumbent.values()), list(grid), rng)
    print(line)
    return dict(zip(grid, chosen, strict=True)), table


def _fmt(s: dict[str, float]) -> str:
    return (f"valid {s['valid']:.3f} spurious {s['spurious']:.3f} error {s['error_m']:.2f} m "
            f"ident {s['ident_s']:.1f} s")


def main(argv: Sequence[str] | None = None) -> None:
    """The command line: simulate, replay every candidate, print the table and the choice."""
    ap = argparse.ArgumentParser(prog="python -m cptlogs.sim.calibrate_likelihood",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--missions", type=Path, required=True, help="directory of the missions")
    ap.add_argument("--seeds", default=f"{DEFAULT_SEEDS.start}:{DEFAULT_SEEDS.stop}",
                    help="training seeds START:STOP (default %(default)s)")
    ap.add_argument("--stage", choices=tuple(GRIDS), default="coarse")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--simulate-only", action="store_true")
    args = ap.parse_args(argv)
    try:
        start, stop = (int(v) for v in args.seeds.split(":"))
        seeds = check_training(range(start, stop))
    except ValueError as err:
        ap.error(f"--seeds {args.seeds}: {err}")
    paths = simulate_training(seeds, args.missions, args.workers)
    if args.simulate_only:
        return
    missions = [Mission.open(p) for p in paths]
    calibrate(missions, GRIDS[args.stage], LikelihoodParams(),
              np.random.default_rng(CALIBRATION_SEED))


if __name__ == "__main__":
    main()
