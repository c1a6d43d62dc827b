"""Simulator speed: compile time, filament-steps per second, wall time of a 500 s run.

Prints figures for docs/results.md (targets: >= 20 M filament-steps/s per core,
one 500 s simulated run in < 1.5 s).  The cold compile is measured in a child
process with an empty numba cache directory; the rest in this process after a
warm-up.  Usage: ``.venv/bin/python benchmarks/sim.py [--runs 5]``.
"""

import argparse
import importlib
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from resultrow import print_row

WARM = ("from cptlogs.sim.params import SimParams; from cptlogs.sim.run import run; "
        "run(SimParams(t_max_s=1.0, spinup_s=1.0), 0)")
HERE = Path(__file__).resolve().parent


def _sim():
    """The ``sim`` package (this script's own name would shadow it on ``sys.path``)."""
    sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != HERE]
    return (importlib.import_module("cptlogs.sim.params").SimParams,
            importlib.import_module("cptlogs.sim.run").run)


def _child_s(env: dict[str, str] | None = None) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", WARM], check=True, env=env, cwd=HERE.parent)
    return time.perf_counter() - start


def cold_compile_s() -> float:
    """Seconds for the first call in a fresh process with an empty numba cache."""
    with tempfile.TemporaryDirectory() as cache:
        return _child_s({**os.environ, "NUMBA_CACHE_DIR": cache})


def cached_start_s() -> float:
    """Seconds for the first call in a fresh process loading the cached kernels."""
    _child_s()  # make sure the cache exists
    return _child_s()


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="timed 500 s runs (seeds 0..)")
    args = parser.parse_args()
    SimParams, run = _sim()
    print(f"machine: {_cpu()}, {os.cpu_count()} cores, python {platform.python_version()}, "
          f"load average {os.getloadavg()[0]:.1f} (other work slows the wall times)")
    cold, cached = cold_compile_s(), cached_start_s()
    print(f"compile, cold cache (child process, first call): {cold:.1f} s")
    print(f"start-up with cached kernels (child process, first call): {cached:.1f} s")
    run(SimParams(t_max_s=1.0, spinup_s=1.0), 0)
    params = SimParams(t_max_s=500.0)
    walls, cpus, rates = [], [], []
    for seed in range(args.runs):
        start, cpu = time.perf_counter(), time.process_time()
        result = run(params, seed, observe=True)
        walls.append(time.perf_counter() - start)
        cpus.append(time.process_time() - cpu)
        rates.append(result.filament_steps / cpus[-1])
    steps = round((params.spinup_s + params.t_max_s) / params.dt_s)
    print(f"500 s run (+{params.spinup_s:g} s spin-up, {steps} steps of {params.dt_s} s, "
          f"observe mode, {args.runs} seeds): median {np.median(walls):.2f} s wall, "
          f"{np.median(cpus):.2f} s CPU (target < 1.5 s)")
    print(f"filament-steps per CPU second (whole kernel: flow, plume, sensors, vehicle, "
          f"controller): median {np.median(rates) / 1e6:.1f} M/s (target >= 20 M/s per core)")
    print(f"simulated seconds per wall second: {params.t_max_s / np.median(walls):.0f}")
    print_row(f"`sim.py`: one simulated run of {params.t_max_s:g} s (+{params.spinup_s:g} s "
              f"spin-up, {steps:,} steps of {params.dt_s * 1000:g} ms)",
              f"**{np.median(walls):.2f} s** wall, {np.median(cpus):.2f} s CPU; "
              f"**{np.median(rates) / 1e6:.1f} M filament-steps per CPU s**; first compile "
              f"{cold:.0f} s, then cached ({cached:.1f} s start-up)", "< 1.5 s; >= 20 M/s")


if __name__ == "__main__":
    main()
