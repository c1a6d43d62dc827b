"""Simulator speed: compile time, filament-steps per CPU second beside the baseline kernel.

Prints figures for docs/results.md (targets: >= 60 M filament-steps per CPU second,
one 500 s simulated run in < 1.5 s).  The cold compile is measured in a child
process with an empty numba cache directory; the rest in this process after a
warm-up.  Each seed's kernel runs twice, in turn with the baseline kernel of
``benchmarks/simref.py`` (the filament step one at a time, libm's logarithm) on the same
inputs: their CPU times, the ratio and how far apart their fluorometer records are (the
same runs up to the last bits of the logarithms) are printed (a shared machine's load moves
both alike).  ``--phases`` adds the cost of each phase of
a step, measured alone on a plume in its steady state (``phases.py``).
Usage: ``.venv/bin/python benchmarks/sim.py [--runs 5] [--phases]``.
"""

import argparse
import importlib
import os
import platform
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from resultrow import print_row

WARM = ("from cptlogs.sim.params import SimParams; from cptlogs.sim.run import run; "
        "run(SimParams(t_max_s=1.0, spinup_s=1.0), 0)")
HERE = Path(__file__).resolve().parent


def _sim():
    """The ``sim`` package (this script's own name would shadow it on ``sys.path``: this
    folder goes to the end, where ``simref`` and ``phases`` are still found)."""
    sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != HERE] + [str(HERE)]
    return (importlib.import_module("cptlogs.sim.params").SimParams,
            importlib.import_module("cptlogs.sim.run").run)


def _kernels(params, seeds) -> tuple[list[float], list[float], list[int], bool, float]:
    """CPU seconds of the library's kernel and of the baseline on each seed's inputs (in
    turn), the filament-steps of each, whether every run has as many steps and
    filament-steps in both, and the largest difference of the fluorometer (V) between
    their step records (the baseline's filaments take libm's logarithm)."""
    kernel = importlib.import_module("cptlogs.sim.kernel")
    args_of = importlib.import_module("cptlogs.sim.run").kernel_args
    reference = importlib.import_module("simref").reference_kernel
    new_cpu, ref_cpu, work, same, apart_v = [], [], [], True, 0.0
    for seed in seeds:
        cpu = time.process_time()
        out = kernel.run_kernel(*args_of(params, np.random.default_rng(seed), observe=True))
        new_cpu.append(time.process_time() - cpu)
        cpu = time.process_time()
        rec, n_steps, ref_work = reference(*args_of(params, np.random.default_rng(seed),
                                                    observe=True))
        ref_cpu.append(time.process_time() - cpu)
        work.append(out.filament_steps)
        same &= n_steps == out.n_steps and ref_work == out.filament_steps
        k = min(n_steps, out.n_steps)
        apart_v = max(apart_v, float(np.max(np.abs(rec["chem_v"][:k] - out.rec["chem_v"][:k]))))
    return new_cpu, ref_cpu, work, same, apart_v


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
    parser.add_argument("--phases", action="store_true", help="also the cost of each phase")
    args = parser.parse_args()
    SimParams, run = _sim()
    print(f"machine: {_cpu()}, {os.cpu_count()} cores, python {platform.python_version()}, "
          f"load average {os.getloadavg()[0]:.1f} (other work slows the wall times)")
    cold, cached = cold_compile_s(), cached_start_s()
    print(f"compile, cold cache (child process, first call): {cold:.1f} s")
    print(f"start-up with cached kernels (child process, first call): {cached:.1f} s")
    run(SimParams(t_max_s=1.0, spinup_s=1.0), 0)
    params = SimParams(t_max_s=500.0)
    _kernels(replace(params, t_max_s=1.0, spinup_s=1.0), [0])  # compiles the baseline
    walls, cpus = [], []
    for seed in range(args.runs):
        start, cpu = time.perf_counter(), time.process_time()
        run(params, seed, observe=True)
        walls.append(time.perf_counter() - start)
        cpus.append(time.process_time() - cpu)
    new_cpu, ref_cpu, work, same, apart_v = _kernels(params, range(args.runs))
    rate = np.median(np.divide(work, new_cpu))
    ref_rate = np.median(np.divide(work, ref_cpu))
    ratio = np.median(np.divide(ref_cpu, new_cpu))
    steps = round((params.spinup_s + params.t_max_s) / params.dt_s)
    records = (f"the same steps and filament-steps, the fluorometer at most {apart_v:.1e} V "
               "apart (the baseline's filaments take libm's logarithm)" if same
               else "the runs part (a comparison flipped by a last bit: other steps)")
    print(f"500 s run (+{params.spinup_s:g} s spin-up, {steps} steps of {params.dt_s} s, "
          f"observe mode, {args.runs} seeds): median {np.median(walls):.2f} s wall, "
          f"{np.median(cpus):.2f} s CPU (target < 1.5 s)")
    print(f"filament-steps per CPU second (whole kernel: flow, plume, sensors, vehicle, "
          f"controller): median {rate / 1e6:.1f} M/s (target >= 60 M/s); the baseline kernel "
          f"(benchmarks/simref.py) on the same inputs, in turn: {ref_rate / 1e6:.1f} M/s; "
          f"CPU time ratio baseline / kernel: median {ratio:.2f} (per seed "
          f"{', '.join(f'{r:.2f}' for r in np.divide(ref_cpu, new_cpu))}); {records}")
    print(f"simulated seconds per wall second: {params.t_max_s / np.median(walls):.0f}")
    if args.phases:
        importlib.import_module("phases").print_phases(params)
    print_row(f"`sim.py`: one simulated run of {params.t_max_s:g} s (+{params.spinup_s:g} s "
              f"spin-up, {steps:,} steps of {params.dt_s * 1000:g} ms)",
              f"**{np.median(walls):.2f} s** wall, {np.median(cpus):.2f} s CPU; "
              f"**{rate / 1e6:.1f} M filament-steps per CPU s**, {ratio:.2f} x the baseline "
              f"kernel in the same run ({ref_rate / 1e6:.1f} M/s; "
              f"{'fluorometer within ' + f'{apart_v:.0e} V' if same else 'the runs part'}); "
              f"first compile {cold:.0f} s, then "
              f"cached ({cached:.1f} s start-up)", "< 1.5 s; >= 60 M/s")

if __name__ == "__main__":
    main()
