"""Ingest speed and memory: a 2-hour mission log in MCAP and CSV.

The log has nav at 10 Hz, ADCP at 1 Hz and the fluorometer at 20 Hz
(223,200 messages). Printed:

- MCAP: ingest time against the baseline of merely iterating the same file
  with the mcap library and JSON-decoding every message (target: ratio >= 0.7);
- CSV: rows per second (target: >= 1 M rows/s);
- peak RSS of a fresh process ingesting 1-hour and 4-hour MCAP logs (target: flat).

Run: ``.venv/bin/python benchmarks/ingest.py``
"""

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
from mcap.reader import make_reader
from resultrow import print_row

from cptlogs import Mission
from cptlogs.dataset import Origin
from cptlogs.export import write_csv, write_mcap
from cptlogs.geo import LocalFrame
from cptlogs.ingest import ingest

T0_NS = 1_700_000_000 * 10**9
RATES_HZ = {"nav": 10.0, "flow": 1.0, "chem": 20.0}


def synthetic_mission(hours: float, seed: int = 0) -> Mission:
    """A lawn-mower survey with noise: nav in lat/lon, ADCP, fluorometer."""
    rng = np.random.default_rng(seed)
    duration_s = hours * 3600.0

    def times(stream: str) -> tuple[np.ndarray, pd.Series]:
        t = np.arange(0.0, duration_s, 1.0 / RATES_HZ[stream])
        return t, pd.Series(pd.to_datetime(T0_NS + (t * 1e9).astype(np.int64), utc=True))

    t, nav_time = times("nav")
    x = 200.0 * np.abs(((t / 200.0) % 2.0) - 1.0) + rng.normal(0, 0.1, len(t))
    y = 10.0 * np.floor(t / 200.0) % 500.0 + rng.normal(0, 0.1, len(t))
    lat, lon = LocalFrame(36.18, -75.75).to_latlon(x, y)
    nav = pd.DataFrame({"time": nav_time, "x_m": x, "y_m": y, "lat": lat, "lon": lon,
                        "depth_m": 5 + rng.normal(0, 0.1, len(t)),
                        "heading_deg": rng.uniform(0, 360, len(t)),
                        "speed_mps": 1.5 + rng.normal(0, 0.05, len(t))})
    tf, flow_time = times("flow")
    flow = pd.DataFrame({"time": flow_time, "east_mps": rng.normal(1, 0.1, len(tf)),
                         "north_mps": rng.normal(0, 0.1, len(tf))})
    tc, chem_time = times("chem")
    chem = pd.DataFrame({"time": chem_time, "value": np.abs(rng.normal(0.05, 0.2, len(tc)))})
    return Mission.build("bench", nav=nav, flow=flow, chem=chem, origin=Origin(36.18, -75.75))


def baseline_s(path: Path) -> tuple[float, int]:
    """Seconds to iterate every message with the mcap library and json.loads it."""
    start = time.perf_counter()
    count = 0
    with open(path, "rb") as f:
        for _, _, message in make_reader(f).iter_messages():
            json.loads(message.data)
            count += 1
    return time.perf_counter() - start, count


def timed_ingest(path: Path, out: Path) -> float:
    start = time.perf_counter()
    ingest([path], out, force=True)
    return time.perf_counter() - start


# VmHWM, not ru_maxrss: Linux carries ru_maxrss over from the forking parent.
PEAK = """
import sys
from cptlogs.ingest import ingest
ingest([sys.argv[1]], sys.argv[2], force=True)
status = open("/proc/self/status").read().split("VmHWM:")[1]
print(int(status.split()[0]) / 1024)
"""


def peak_rss_mib(path: Path, out: Path) -> float:
    """Peak resident memory (MiB) of a fresh Python process ingesting ``path``."""
    done = subprocess.run([sys.executable, "-c", PEAK, str(path), str(out)], check=True,
                          capture_output=True, text=True)
    return float(done.stdout.strip().splitlines()[-1])


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        mission = synthetic_mission(hours=2.0)
        mcap = write_mcap(mission, tmp / "2h.mcap")
        csv = write_csv(mission, tmp / "2h_csv")
        timed_ingest(mcap, tmp / "warm")  # imports and caches, not measured
        base, messages = baseline_s(mcap)
        ours = min(timed_ingest(mcap, tmp / "m_mcap") for _ in range(3))
        print(f"MCAP 2 h: {messages} messages, {mcap.stat().st_size / 2**20:.1f} MiB")
        print(f"  baseline (mcap iter_messages + json.loads): {base:.2f} s")
        print(f"  cptlogs ingest (read, clean, project, write): {ours:.2f} s")
        print(f"  speed ratio ingest/baseline: {base / ours:.2f} (target >= 0.70)")
        rows = sum(len(mission.table(s)) for s in mission.streams)
        csv_s = min(timed_ingest(csv, tmp / "m_csv") for _ in range(3))
        print(f"CSV 2 h: {rows} rows in {csv_s:.2f} s = {rows / csv_s / 1e6:.2f} M rows/s "
              "(target >= 1.0)")
        peaks = []
        for hours in (1.0, 4.0):
            log = write_mcap(synthetic_mission(hours=hours, seed=1), tmp / f"{hours:g}h.mcap")
            peaks.append(peak_rss_mib(log, tmp / f"m_{hours:g}h"))
            print(f"peak RSS ingesting a {hours:g} h MCAP log: {peaks[-1]:.0f} MiB")
    print_row(f"`ingest.py`: 2-hour MCAP log, {messages:,} JSON messages",
              f"ingest **{ours:.2f} s**; the mcap library and `json.loads` alone "
              f"{base:.2f} s: speed ratio **{base / ours:.1f}**", ">= 0.7")
    print_row("the same log as a CSV folder", f"{rows:,} rows in {csv_s:.2f} s: "
              f"**{rows / csv_s / 1e6:.2f} M rows/s**", "1 M rows/s")
    print_row("peak RSS of a fresh process ingesting a 1 h / 4 h MCAP log",
              f"**{peaks[0]:.0f} / {peaks[1]:.0f} MiB**", "flat")


if __name__ == "__main__":
    main()
