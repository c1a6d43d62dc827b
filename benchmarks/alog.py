"""MOOS-IvP alog reading speed: lines per second, plain and gzip.

A 3-hour alog as a vehicle logs it: nav (NAV_X, NAV_Y, NAV_HEADING, NAV_SPEED,
NAV_DEPTH) at 10 Hz, the fluorometer at 20 Hz, the ADCP at 1 Hz, and the
traffic no role uses: DB_TIME, IVPHELM_SUMMARY at 4 Hz, and APPCAST reports
(about 1 kB each, with blanks) at 2 Hz from four apps; about 0.9 M lines.
Printed: the ingest read (every line split, the mapped ones parsed into rows)
in lines per second (target: >= 1 M lines/s), and, as a baseline, splitting
the same lines with Python's ``bytes.split(None, 3)``.

Run: ``.venv/bin/python benchmarks/alog.py``
"""

import gzip
import tempfile
import time
from pathlib import Path

import numpy as np
from resultrow import print_row

from cptlogs.ingest.alog import AlogReader
from cptlogs.ingest.profile import Profile

HOURS = 3.0


def synthetic_alog(path: Path, hours: float = HOURS, seed: int = 0) -> int:
    """Write the alog of the module docstring; returns its number of lines."""
    rng = np.random.default_rng(seed)
    end = hours * 3600.0
    lines: list[tuple[float, str]] = []

    def every(rate_hz: float, var: str, source: str, values) -> None:
        t = np.arange(0.0, end, 1.0 / rate_hz)
        lines.extend((ti, f"{ti:<13.3f} {var:<16} {source:<14} {v}")
                     for ti, v in zip(t, values(len(t)), strict=True))

    for var in ("NAV_X", "NAV_Y", "NAV_HEADING", "NAV_SPEED", "NAV_DEPTH"):
        every(10.0, var, "pNav", lambda n: rng.normal(0, 100, n).round(3))
    every(20.0, "FLUOR_V", "iFluorometer", lambda n: rng.uniform(0, 5, n).round(4))
    every(1.0, "CURRENT_E", "iADCP", lambda n: rng.normal(0, 1, n).round(4))
    every(1.0, "CURRENT_N", "iADCP", lambda n: rng.normal(0, 1, n).round(4))
    every(4.0, "DB_TIME", "MOOSDB_shoreside", lambda n: 1.7e9 + np.arange(n))
    every(4.0, "IVPHELM_SUMMARY", "pHelmIvP",
          lambda n: [f"iter={i},utc_time=17000.{i},ofnum=3,var=speed:1.5,var=course:270,"
                     f"active_bhvs=loiter$17000$100.00$9$0.1$1/1$1" for i in range(n)])
    for app in ("pHelmIvP", "pNav", "uProcessWatch", "pLogger"):
        every(0.5, "APPCAST", app,
              lambda n: ["!@ ".join(["node=alpha", "proc=app", "iter=12 ", "x y z " * 40] * 4)
                         ] * n)
    lines.sort(key=lambda item: item[0])
    header = "%% LOGFILE: bench.alog\n%% LOGSTART           1700000000.00\n" + "%" * 80 + "\n"
    path.write_text(header + "\n".join(line for _, line in lines) + "\n")
    return len(lines)


def best_of(runs: int, action) -> float:
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        action()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        plain = Path(tmp) / "bench.alog"
        n = synthetic_alog(plain)
        packed = Path(tmp) / "bench.alog.gz"
        packed.write_bytes(gzip.compress(plain.read_bytes(), compresslevel=6))
        reader, profile = AlogReader(), Profile()
        reader.read(plain, profile, None)  # compile (or load) the kernels
        size_mb = plain.stat().st_size / 1e6
        print(f"{n:,} lines, {size_mb:.0f} MB ({packed.stat().st_size / 1e6:.0f} MB gzip)")
        rates = {}
        for label, path in (("plain", plain), ("gzip", packed)):
            seconds = best_of(3, lambda p=path: reader.read(p, profile, None))
            rates[label] = n / seconds / 1e6
            print(f"  read {label:<5} {seconds:.2f} s: {rates[label]:.2f} M lines/s")
        data = plain.read_bytes()
        seconds = best_of(3, lambda: [line.split(None, 3) for line in data.split(b"\n")])
        split = n / seconds / 1e6
        print(f"  baseline: Python bytes.split(None, 3) of every line {seconds:.2f} s: "
              f"{split:.2f} M lines/s")
    print_row(f"`alog.py`: MOOS-IvP alog, {n:,} lines ({size_mb:.0f} MB)",
              f"read into rows **{rates['plain']:.1f} M lines/s** plain, "
              f"{rates['gzip']:.1f} M lines/s gzip; **{rates['plain'] / split:.1f}x** "
              "Python's `bytes.split(None, 3)` of every line", ">= 1 M lines/s")


if __name__ == "__main__":
    main()
