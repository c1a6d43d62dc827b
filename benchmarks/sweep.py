"""Sweep speed: SIZ_M parameter combinations per second on a one-hour mission with ~40 LCDPs.

Target: 10,000 combinations in under 5 s, single process.  Prints the
mission, the grid, the first (compiling or cache-loading) call, the best of
three warm runs and, as a baseline, ``declare()`` called once per combination.
Run: ``.venv/bin/python benchmarks/sweep.py``.
"""

import os
import platform
import time

import numpy as np
import pandas as pd
from resultrow import print_row

from cptlogs.dataset import Mission, Source
from cptlogs.replay.declare import declare
from cptlogs.replay.lcdp import extract_lcdps
from cptlogs.replay.siz import SizParams
from cptlogs.replay.sweep import SweepGrid, sweep

T0 = pd.Timestamp("2026-06-01T09:00:00Z")
DURATION_S = 3600.0
BURSTS = 40
BASELINE_COMBINATIONS = 300


def at(seconds: np.ndarray) -> pd.Series:
    return pd.Series(T0 + pd.to_timedelta(seconds, unit="s"))


def synthetic_mission(rng: np.random.Generator) -> Mission:
    """5 Hz chem and nav, 1 Hz flow over one hour; 40 bursts of hits 90 s apart whose
    inner dropouts are under 2 s, so lam = 3, 5 or 8.5 s all give 40 LCDPs."""
    t = np.arange(0.0, DURATION_S, 0.2)
    value = rng.uniform(0.0, 0.15, len(t))
    for start in 30.0 + 88.0 * np.arange(BURSTS):
        burst = (t >= start) & (t < start + rng.uniform(2.0, 8.0))
        value[burst & (rng.uniform(size=len(t)) < 0.6)] = rng.uniform(0.3, 2.0)
    approach = 200.0 * np.exp(-t / 900.0)
    x = 20.0 + approach * np.cos(t / 60.0) + rng.normal(0.0, 2.0, len(t))
    y = 0.5 * approach * np.sin(t / 60.0) + rng.normal(0.0, 2.0, len(t))
    ft = np.arange(0.0, DURATION_S, 1.0)
    direction = np.radians(30.0 * np.sin(ft / 400.0) + rng.normal(0.0, 5.0, len(ft)))
    return Mission.build(
        "bench-1h",
        chem=pd.DataFrame({"time": at(t), "value": value}),
        nav=pd.DataFrame({"time": at(t), "x_m": x, "y_m": y}),
        flow=pd.DataFrame({"time": at(ft), "east_mps": 0.8 * np.cos(direction),
                           "north_mps": 0.8 * np.sin(direction)}),
        source=Source(lat=None, lon=None, x_m=20.0, y_m=0.0),
    )


def timed(fn) -> tuple[float, object]:
    start = time.perf_counter()
    out = fn()
    return time.perf_counter() - start, out


def main() -> None:
    mission = synthetic_mission(np.random.default_rng(3))
    grid = SweepGrid.parse(eps_m="1:10:0.2", n_dec="2:5", n_m="3:12", n_ini="3",
                           lam_s="3,5,8.5", estimate="mean,upflow")
    n = len(grid.combinations())
    lcdps = {lam: len(extract_lcdps(mission, lam)[0]) for lam in grid.lam_s}
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
          f"Python {platform.python_version()}")
    print(f"mission: {DURATION_S / 3600:g} h, {len(mission.chem)} chem samples, "
          f"LCDPs per lam {lcdps}")
    print(f"grid: {n} combinations (eps 1:10:0.2, n_dec 2:5, n_m 3:12, n_ini 3, "
          f"lam 3,5,8.5, estimate mean,upflow)")
    first, rows = timed(lambda: sweep([mission], grid))
    print(f"first call (includes numba compile or cache load): {first:.3f} s")
    warm = min(timed(lambda: sweep([mission], grid))[0] for _ in range(3))
    print(f"warm sweep: {warm:.3f} s = {n / warm:,.0f} combinations/s "
          f"({rows['declared'].mean():.0%} declared)")
    declare(mission)  # compile or load the declare kernel outside the timing
    subset = grid.combinations().sample(BASELINE_COMBINATIONS, random_state=0)
    base, _ = timed(lambda: [
        declare(mission, SizParams(eps_m=c.eps_m, n_dec=int(c.n_dec), n_m=int(c.n_m),
                                   n_ini=int(c.n_ini), estimate=c.estimate, lam_s=c.lam_s))
        for c in subset.itertuples()])
    base_rate = BASELINE_COMBINATIONS / base
    print(f"baseline, declare() once per combination: {base_rate:,.0f} combinations/s; "
          f"the sweep is {n / warm / base_rate:,.0f} x faster")
    print_row(f"`sweep.py`: {n:,} SIZ_M parameter combinations over a one-hour mission with "
              f"{max(lcdps.values())} LCDPs, single process",
              f"**{warm:.2f} s** warm ({n / warm:,.0f} combinations/s), "
              f"{n / warm / base_rate:,.0f}x faster than one `declare()` per combination; "
              f"first call with numba cache load {first:.1f} s", "< 5 s")


if __name__ == "__main__":
    main()
