"""Declarer speed: offline replay time per mission and missions per minute, per method.

The mission: a simulated 1000 s observe run (seed 7; the vehicle never stops, so every
method sees all of it) with chemistry at 100 Hz.  Each method replays it with its
defaults through ``cptlogs.replay.declare.declare`` (what ``cptlogs declare`` and
``cptlogs compare`` call); ``likelihood`` also on the simulator's OpArea, a 200 x 200
grid of 0.5 m cells (target: under 2 s on one core).  Prints the first
(compiling or cache-loading) call, the best of three warm calls, missions per minute
(wall clock; CPU seconds of the warm call beside it) and the machine's load.
Run: ``.venv/bin/python benchmarks/declarers.py``.
"""

import os
import platform
import sys
import time
from pathlib import Path

from resultrow import print_row

from cptlogs.replay.declare import declare
from cptlogs.replay.likelihood import LikelihoodParams
from cptlogs.replay.methods import get_method, method_names

SEED = 7
REPEATS = 3
HERE = Path(__file__).resolve().parent


def timed(fn) -> tuple[float, float]:
    """Wall and CPU seconds of ``fn()``."""
    wall, cpu = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - wall, time.process_time() - cpu


def main() -> None:
    sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != HERE]  # benchmarks/sim.py
    from cptlogs.sim.mission import to_mission
    from cptlogs.sim.params import SimParams
    from cptlogs.sim.run import run

    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"load average {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    t = time.perf_counter()
    mission = to_mission(run(SimParams(), SEED, observe=True))
    chem = mission.table("chem")
    print(f"mission: seed {SEED}, {len(chem)} chem samples "
          f"({mission.t_s('chem')[-1]:.0f} s at 100 Hz), simulated in "
          f"{time.perf_counter() - t:.1f} s")
    cases = [(name, get_method(name).defaults()) for name in method_names()]
    oparea = LikelihoodParams(x_min_m=0.0, x_max_m=100.0, y_min_m=-50.0, y_max_m=50.0)
    cases.append(("likelihood (200 x 200 grid)", oparea))
    figures = []
    print(f"{'method':30s} {'first s':>8s} {'warm s':>8s} {'CPU s':>8s} {'missions/min':>13s}"
          "  declared")
    for label, params in cases:
        method = label.split()[0]
        first, _ = timed(lambda m=method, p=params: declare(mission, m, p))
        warm, cpu = min(timed(lambda m=method, p=params: declare(mission, m, p))
                        for _ in range(REPEATS))
        result = declare(mission, method, params)
        where = (f"t {result.t_s:.1f} s, error {result.error_m:.2f} m" if result.declared
                 else "no")
        print(f"{label:30s} {first:8.3f} {warm:8.3f} {cpu:8.3f} {60.0 / warm:13.1f}  {where}")
        figures.append(f"`{label}` {warm:.3f} s (CPU {cpu:.3f} s, {60.0 / warm:,.0f} per minute)")
    print(f"load average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    print_row(f"`declarers.py`: each method's `declare` (defaults) on a simulated "
              f"{mission.t_s('chem')[-1]:.0f} s mission with 100 Hz chemistry "
              f"({len(chem):,} samples, seed {SEED})", "; ".join(figures),
              "`likelihood` < 2 s on one core")


if __name__ == "__main__":
    main()
