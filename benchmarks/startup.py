"""Command-line start-up: wall time and peak RSS of fresh ``cptlogs`` processes.

Targets: ``cptlogs --help`` and ``--version`` (and every command's help)
under 0.3 s and 60 MB,
``cptlogs declare`` of a short mission (the 215 s duck sample) under 0.8 s warm.
Each command runs in a new process several times (after one warm-up run that fills
the numba cache); the median wall time, the median CPU time of the child (user + system:
what the machine's other load does not inflate, unlike the wall time) and the median
peak RSS are printed beside ``python -c pass`` measured in the same run, with the load
average before and after.
``--breakdown`` then gives where a warm ``declare`` spends its CPU: one fresh process
importing and running its parts one after the other (CPU seconds each, the median of
``--repeats`` processes), and the CPU of its other threads.  ``--tiers`` gives what the
short replay's interpreted kernel (``cptlogs.jit.tiered``) saves and costs: the first compiled
call of SIZ_M's kernel in a fresh process, and its time per LCDP compiled, interpreted and
as ``cptlogs.replay.siz.interpreted_cost_us`` estimates it.
Run: ``.venv/bin/python benchmarks/startup.py [--repeats 7] [--breakdown] [--tiers]``.
"""

import argparse
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from resultrow import print_row

ROOT = Path(__file__).resolve().parent.parent
SAMPLE = ROOT / "data_samples" / "duck_mission.mcap"
CLI = ("-c", "from cptlogs.cli.main import main; main()")


def measure(argv: list[str]) -> tuple[float, float, float]:
    """Wall seconds, CPU seconds (user + system) and peak RSS (MiB) of one fresh process
    running ``argv``."""
    start = time.perf_counter()
    proc = subprocess.Popen(argv, cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"{' '.join(argv)} failed")
    return wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024


def median_of(argv: list[str], repeats: int) -> tuple[float, float, float, float, float]:
    """Median and range of the wall time, median CPU time and median peak RSS, over
    ``repeats`` runs."""
    measure(argv)
    runs = [measure(argv) for _ in range(repeats)]
    walls = [w for w, _, _ in runs]
    return (statistics.median(walls), min(walls), max(walls),
            statistics.median(c for _, c, _ in runs), statistics.median(r for *_, r in runs))


STAGES = """
import sys, time
t = [time.thread_time()]
def mark(what):
    t.append(time.thread_time())
    print(f"STAGE {what}={t[-1] - t[-2]:.4f}")
import os, click, cptlogs.cli.main; mark("click, cptlogs.cli.main")
os.environ.setdefault(cptlogs.cli.main.BLAS_THREADS, "1")  # as cptlogs.cli.main.main, before numpy
import numpy; mark("numpy")
import pyarrow.parquet; mark("pyarrow.parquet")
import numba; mark("numba (import)")
import cptlogs.dataset, cptlogs.replay.declare, cptlogs.replay.siz
mark("cptlogs modules (and pyproj)")
from cptlogs.dataset import Mission
mission = Mission.open(sys.argv[1]); mark("Mission.open (read and check, Arrow)")
from cptlogs.replay.declare import declare
result = declare(mission); mark("declare: LCDPs and SIZ_M, interpreted")
result.summary(); mark("summary")
if "pandas" in sys.modules:
    raise SystemExit("declare imported pandas")
if "scipy.linalg" in sys.modules:
    raise SystemExit("declare loaded a compiled kernel (numba's target imports scipy.linalg)")
print(f"STAGE other threads={time.process_time() - time.thread_time():.4f}")
import gc; gc.freeze()
"""
"""``declare``'s parts in the order the command meets them, CPU of the main thread
(a replay this short runs its kernels interpreted, ``cptlogs.jit.tiered``: the probe fails if
a compiled one was loaded), then the CPU the other threads used meanwhile (the OpenBLAS
libraries of numpy and scipy each start a thread pool when loaded, whose threads spin a
while before they sleep, unless asked for one thread as ``cptlogs`` does:
:data:`cptlogs.cli.main.BLAS_THREADS`)."""


def breakdown(mission: str, repeats: int) -> None:
    """Print the median CPU seconds of each of :data:`STAGES` over ``repeats`` processes
    (after one more, not counted)."""
    runs: dict[str, list[float]] = {}
    totals = []
    for _ in range(repeats + 1):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        out = subprocess.run([sys.executable, "-c", STAGES, mission], cwd=ROOT, check=True,
                             capture_output=True, text=True).stdout
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        totals.append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)
        for line in out.splitlines():
            name, _, value = line.removeprefix("STAGE ").rpartition("=")
            runs.setdefault(name, []).append(float(value))
    print("declare (215 s mission), CPU s by part, median:")
    for name, values in runs.items():
        print(f"  {name:<48} {statistics.median(values[1:]):6.3f}")
    parts = sum(statistics.median(v[1:]) for v in runs.values())
    print(f"  {'sum of the parts':<48} {parts:6.3f}")
    print(f"  {'the whole process (interpreter start and exit)':<48} "
          f"{statistics.median(totals[1:]):6.3f}")


TIERS = """
import sys, time
import numpy as np
from cptlogs.replay.siz import evaluate_all, interpreted_cost_us
from cptlogs.jit.tiered import interpreted
n, n_m = 2000, int(sys.argv[1])
x, y = -np.arange(n, dtype=float), np.zeros(n)  # each LCDP the most up-flow: the worst sort
east, north = np.ones(n), np.zeros(n)
args = (x, y, east, north, 4.0, 3, n_m, 3, False)
t = time.thread_time(); evaluate_all(*args); first = time.thread_time() - t
t = time.thread_time(); evaluate_all(*args); compiled = time.thread_time() - t
with np.errstate(all="ignore"):
    t = time.thread_time(); interpreted(evaluate_all)(*args); slow = time.thread_time() - t
print(f"TIER {first:.4f} {compiled / n * 1e6:.3f} {slow / n * 1e6:.1f} "
      f"{interpreted_cost_us(n, n_m) / n:.1f}")
"""
"""One fresh process: the first compiled call of ``siz.evaluate_all`` (numba's target
set-up with the cached kernel, the cost a short replay avoids), then its compiled and
interpreted time per LCDP, and ``interpreted_cost_us``'s estimate."""


def tiers(repeats: int) -> None:
    """Print the medians of :data:`TIERS` over ``repeats`` processes for several ``n_m``."""
    print("siz.evaluate_all on 2000 LCDPs, each the most up-flow, median of fresh processes:")
    print(f"  {'n_m':>4} {'first compiled call':>20} {'compiled':>12} {'interpreted':>12} "
          f"{'estimate':>10}")
    for n_m in (1, 6, 20, 50, 100):
        rows = []
        for _ in range(repeats):
            out = subprocess.run([sys.executable, "-c", TIERS, str(n_m)], cwd=ROOT,
                                 check=True, capture_output=True, text=True).stdout
            line = next(x for x in out.splitlines() if x.startswith("TIER "))
            rows.append([float(v) for v in line.split()[1:]])
        first, compiled, slow, estimate = (statistics.median(c) for c in zip(*rows, strict=True))
        print(f"  {n_m:>4} {first:>18.3f} s {compiled:>7.3f} us/LCDP {slow:>7.1f} us/LCDP "
              f"{estimate:>7.1f} us")


def load() -> str:
    """The 1, 5 and 15 minute load averages."""
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--breakdown", action="store_true",
                        help="also where a warm declare spends its CPU")
    parser.add_argument("--tiers", action="store_true",
                        help="also SIZ_M's compiled and interpreted cost (cptlogs.jit.tiered)")
    args = parser.parse_args()
    py = sys.executable
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}; median of {args.repeats} fresh processes; "
          f"load {load()}")
    with tempfile.TemporaryDirectory() as tmp:
        mission = str(Path(tmp) / "duck")
        subprocess.run([py, *CLI, "ingest", str(SAMPLE), "-o", mission], cwd=ROOT,
                       check=True, stdout=subprocess.DEVNULL)
        cases = {
            "python -c pass": [py, "-c", "pass"],
            "cptlogs --help": [py, *CLI, "--help"],
            "cptlogs --version": [py, *CLI, "--version"],
            "cptlogs declare --help": [py, *CLI, "declare", "--help"],
            "cptlogs sweep --help": [py, *CLI, "sweep", "--help"],
            "cptlogs plot --help": [py, *CLI, "plot", "--help"],
            "cptlogs sim run --help": [py, *CLI, "sim", "run", "--help"],
            "cptlogs declare (215 s mission)": [py, *CLI, "declare", mission],
            "cptlogs info (215 s mission)": [py, *CLI, "info", mission],
            "cptlogs plot map (215 s mission)": [py, *CLI, "plot", "map", mission, "-o",
                                                 str(Path(tmp) / "map.png"), "--force"],
        }
        print(f"{'':<34} {'wall (range)':>22}  {'CPU':>8}  {'peak RSS':>10}")
        measured = {}
        for name, argv in cases.items():
            wall, low, high, cpu, rss = median_of(argv, args.repeats)
            measured[name] = (wall, cpu, rss)
            print(f"{name:<34} {wall:6.3f} s ({low:.3f}-{high:.3f})  {cpu:6.3f} s  "
                  f"{rss:6.1f} MiB")
        if args.breakdown:
            breakdown(mission, args.repeats)
    if args.tiers:
        tiers(args.repeats)
    print(f"load afterwards {load()}")
    print_row(f"`startup.py`: fresh processes, median of {args.repeats}, beside `python -c "
              f"pass` ({_figure(measured['python -c pass'])})", "; ".join(
                  f"`{name}` {_figure(measured[name])}" for name in measured
                  if name.startswith("cptlogs")),
              "`--help`, `--version` < 0.3 s and 60 MB; `declare` < 0.8 s")


def _figure(wall_cpu_rss: tuple[float, float, float]) -> str:
    """One case's figures as the results table gives them."""
    wall, cpu, rss = wall_cpu_rss
    return f"{wall:.2f} s wall, {cpu:.2f} s CPU, {rss:.0f} MiB"


if __name__ == "__main__":
    main()
