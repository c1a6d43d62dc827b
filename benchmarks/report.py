"""Report speed: rendering the map of a 2-hour mission (target: under 3 s).

The mission is synthetic and seeded: nav at 10 Hz (72,000 fixes, a wandering survey
track), flow at 1 Hz, chem at 100 Hz as the simulator logs it (720,000 samples) with
about 300,000 hits in bursts, a behaviour log with 480 mode changes.  Prints the
replay (not part of the map), then the map's figure construction and PNG rendering
(default 150 dpi), best of three, and the same for the SVG and the HTML report.
Run: ``.venv/bin/python benchmarks/report.py``.
"""

import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
from resultrow import print_row

from cptlogs.dataset import Mission, Source
from cptlogs.replay.declare import declare
from cptlogs.report.html import report_html
from cptlogs.report.mapplot import map_figure
from cptlogs.report.output import save_figure

T0 = pd.Timestamp("2026-06-01T09:00:00Z")
DURATION_S = 7200.0
MODES = ("find", "track_in", "track_out", "reacquire")


def at(seconds: np.ndarray) -> pd.Series:
    return pd.Series(T0 + pd.to_timedelta(seconds, unit="s"))


def synthetic_mission(rng: np.random.Generator) -> Mission:
    """The 2-hour mission of the module docstring."""
    t_nav = np.arange(0.0, DURATION_S, 0.1)
    heading = np.cumsum(rng.normal(0.0, 0.05, len(t_nav)))
    x = 400 + np.cumsum(1.5 * np.cos(heading) * 0.1) * 0.3
    y = np.cumsum(1.5 * np.sin(heading) * 0.1) * 0.3
    t_chem = np.arange(0.0, DURATION_S, 0.01)
    value = rng.uniform(0.0, 0.15, len(t_chem))
    for start in np.sort(rng.uniform(0.0, DURATION_S - 60, 400)):
        burst = (t_chem >= start) & (t_chem < start + rng.uniform(5.0, 12.0))
        value[burst & (rng.uniform(size=len(t_chem)) < 0.7)] = 1.0
    t_flow = np.arange(0.0, DURATION_S, 1.0)
    angle = 0.3 * np.sin(t_flow / 600.0)
    t_mode = np.arange(0.0, DURATION_S, 15.0)
    return Mission.build(
        "bench-2h",
        nav=pd.DataFrame({"time": at(t_nav), "x_m": x, "y_m": y}),
        flow=pd.DataFrame({"time": at(t_flow), "east_mps": np.cos(angle),
                           "north_mps": np.sin(angle)}),
        chem=pd.DataFrame({"time": at(t_chem), "value": value}),
        behavior=pd.DataFrame({"time": at(t_mode),
                               "mode": [MODES[i % 4] for i in range(len(t_mode))]}),
        source=Source(lat=None, lon=None, x_m=float(x[-1]), y_m=float(y[-1])),
    )


def best_of(n: int, fn) -> float:
    times = []
    for _ in range(n):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}")
    mission = synthetic_mission(np.random.default_rng(6))
    hits = int((mission.chem["value"] > 0.2).sum())
    start = time.perf_counter()
    result = declare(mission)
    print(f"mission: {len(mission.nav):,} nav fixes, {len(mission.chem):,} chem samples, "
          f"{hits:,} hits, {result.n_lcdps} LCDPs, {len(mission.behavior)} mode changes")
    print(f"replay (declare, not part of the map): {time.perf_counter() - start:.2f} s")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        figure = best_of(3, lambda: map_figure(mission, result))
        total = best_of(3, lambda: save_figure(map_figure(mission, result), out / "map.png",
                                               force=True))
        print(f"map figure: {figure:.2f} s; figure + PNG at 150 dpi: {total:.2f} s "
              f"(target < 3 s), {(out / 'map.png').stat().st_size / 1e3:.0f} kB")
        svg = best_of(1, lambda: save_figure(map_figure(mission, result), out / "map.svg",
                                             force=True))
        print(f"figure + SVG: {svg:.2f} s, {(out / 'map.svg').stat().st_size / 1e6:.1f} MB")
    html = best_of(1, lambda: report_html(mission, result))
    print(f"HTML report (map, flow and LCDP figures, tables): {html:.2f} s")
    print_row(f"`report.py`: map of a 2-hour mission ({len(mission.nav):,} nav fixes, "
              f"{len(mission.chem):,} chem samples, {hits:,} hits, {result.n_lcdps} LCDPs)",
              f"figure + PNG at 150 dpi **{total:.2f} s** (SVG {svg:.2f} s; whole HTML "
              f"report {html:.2f} s)", "< 3 s")


if __name__ == "__main__":
    main()
