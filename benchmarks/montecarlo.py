"""Monte Carlo speed: 100 runs with the paper's parameters, extrapolated to the 1000-run campaign.

Prints the fixed cost (process start-up, imports, numba cache load: a campaign of
one-second runs, one per worker), the 100-run wall time, simulated seconds per wall
second (mission time, and with the spin-up each run also simulates) and the
projected 1000-run time ``fixed + 10 x (100-run wall - fixed)``; then the same from CPU
time (this process and its worker processes, user + system), which a shared machine's
load does not inflate: ``(fixed CPU + 10 x (100-run CPU - fixed CPU)) / workers``, the
wall time on idle cores.  Target: 1000 runs in at most 2 minutes on the
2-core machine, CPU-time based.

    .venv/bin/python benchmarks/montecarlo.py [--runs 100] [--workers N] [--dask]
"""

import argparse
import os
import platform
import resource
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

SEED0 = 500_000  # away from the seeds of the reported campaign (0-999)
BASELINE = ("3.6 min", "02eb738")
"""The projection before the kernels' own logarithm and the flat flow loop, on a quiet
machine (docs/results.md), and its commit: printed beside this run's."""
HERE = Path(__file__).resolve().parent


def _cpu_s() -> float:
    """CPU seconds (user + system) of this process and of its finished worker processes."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    workers = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + workers.ru_utime + workers.ru_stime


def main() -> None:
    from resultrow import print_row  # here: spawned workers import this file without it

    # benchmarks/sim.py would shadow the sim package (spawned workers inherit sys.path)
    sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != HERE]
    from cptlogs.sim.montecarlo import DaskExecutor, LocalExecutor, default_workers, run_campaign
    from cptlogs.sim.params import SimParams

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=100)
    parser.add_argument("--workers", type=int, default=default_workers())
    parser.add_argument("--dask", action="store_true", help="use a local Dask cluster")
    args = parser.parse_args()
    executor = (DaskExecutor(workers=args.workers) if args.dask
                else LocalExecutor(args.workers))
    params = SimParams()
    with tempfile.TemporaryDirectory() as tmp:
        start, cpu0 = time.perf_counter(), _cpu_s()
        run_campaign(Path(tmp) / "fixed", replace(params, t_max_s=1.0, spinup_s=0.0),
                     runs=args.workers, seed0=SEED0, executor=executor, batch_size=1)
        fixed_s, cpu1 = time.perf_counter() - start, _cpu_s()
        result = run_campaign(Path(tmp) / "mc", params, runs=args.runs, seed0=SEED0,
                              executor=executor)
        cpu2 = _cpu_s()
    wall_s = result.wall_s
    mission_s = float(result.table["total_time_s"].sum())
    with_spinup_s = mission_s + args.runs * params.spinup_s
    projected_s = fixed_s + (wall_s - fixed_s) * 1000 / args.runs
    print(f"machine: {platform.machine()}, {default_workers()} cores, Python "
          f"{platform.python_version()}; executor: {type(executor).__name__}, "
          f"{args.workers} workers")
    print(f"fixed cost (start-up, imports, cache load): {fixed_s:.1f} s")
    print(f"{args.runs} runs: {wall_s:.1f} s wall, {mission_s:.0f} s of missions "
          f"(mean {mission_s / args.runs:.0f} s; outcomes "
          f"{result.table['outcome'].value_counts().to_dict()})")
    print(f"simulated s per wall s: {mission_s / wall_s:.0f} (missions), "
          f"{with_spinup_s / wall_s:.0f} (with the {params.spinup_s:g} s spin-up of each run)")
    print(f"projected 1000-run campaign: {projected_s:.0f} s = {projected_s / 60:.1f} min "
          "wall at this load")
    fixed_cpu, runs_cpu = cpu1 - cpu0, cpu2 - cpu1
    cpu_s = (fixed_cpu + (runs_cpu - fixed_cpu) * 1000 / args.runs) / args.workers
    print(f"CPU: fixed {fixed_cpu:.1f} s, {args.runs} runs {runs_cpu:.1f} s; projected "
          f"1000-run campaign on {args.workers} idle cores: {cpu_s:.0f} s = "
          f"{cpu_s / 60:.1f} min (target <= 2 min; baseline {BASELINE[0]} at {BASELINE[1]} on "
          "a quiet machine); load average "
          f"{', '.join(f'{x:.1f}' for x in os.getloadavg())}")
    print_row(f"`montecarlo.py --workers {args.workers}`: {args.runs} runs with the paper's "
              "parameters", f"{args.runs} runs {wall_s:.1f} s wall, {runs_cpu:.1f} s CPU: "
              f"**projected 1000 runs {cpu_s / 60:.1f} min CPU-time based** "
              f"({projected_s / 60:.1f} min wall)", f"≤ 2 min on {args.workers} cores")


if __name__ == "__main__":
    main()
