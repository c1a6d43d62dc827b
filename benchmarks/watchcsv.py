"""The CPU of one ``cptlogs watch`` poll over a CSV folder being appended, by log length.

A simulated mission (``--seed``, ``--minutes`` long, traced on after its declaration;
chem at 100 Hz, nav at 10 Hz, flow at 1 Hz) is exported as a CSV folder (``cptlogs sim
run --export csv-log``).  A :class:`~cptlogs.watch.session.Watch` follows a copy of it
that first holds every row but the last ``--tail`` seconds' (and ``mission.toml``
whole), then gains ``--step`` seconds of rows in every file before each poll (by
default the watch's poll interval: a logger flushing in real time).

Measured: the CPU (``time.process_time``) of each ``Watch.step`` (a poll, and its
ingest and declaration), printed poll by poll with what it ingested: the whole folder
(the first, before a past is settled), a window, or nothing (rows that cannot move the
lag gate's horizon); the median and p95 of each kind; and the mean of the polls after
the whole-folder ones as a share of one core at one poll per ``--step``, with and
without the first window (it reads every row since the whole folder's ingest, once:
over hours of following, the later polls are what the watch costs).

Targets: a window poll's median CPU flat with the log's length (``--minutes 240``
within 20 % of ``--minutes 30``), while a whole-folder poll grows with it; and at most
5 % of one core while following in real time.

Run: ``.venv/bin/python benchmarks/watchcsv.py [--minutes 30] [--polls 40]`` (a few
seconds with ``--minutes 5 --polls 20``).
"""

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np
from pollcpu import follow, print_polls
from resultrow import print_row

from cptlogs.watch.session import Watch, WatchParams

ORIGIN = "36.1833,-75.75"
NS_PER_S = 1_000_000_000


def simulated_folder(minutes: float, seed: int, folder: Path) -> Path:
    """The simulated mission written as a CSV folder under ``folder``."""
    from cptlogs.export import write_log
    from cptlogs.sim.mission import to_mission
    from cptlogs.sim.params import SimParams
    from cptlogs.sim.run import run

    result = run(SimParams(t_max_s=minutes * 60.0), seed, observe=True)
    mission = to_mission(result, mission_id=f"sim{seed}", origin=ORIGIN)
    return write_log(mission, "csv-log", folder / "mission")


def row_times_s(file: Path) -> np.ndarray:
    """The time of each data row of ``file`` (s since the epoch)."""
    import pandas as pd

    times = pd.read_csv(file, usecols=["time"])["time"]
    return pd.to_datetime(times, utc=True).astype("int64").to_numpy() / NS_PER_S


class Writer:
    """Appends the rows of each CSV file of ``source`` up to a time to ``target``."""

    def __init__(self, source: Path, target: Path) -> None:
        target.mkdir(parents=True)
        self.files = sorted(p for p in source.iterdir() if p.suffix == ".csv")
        self.lines = {f.name: f.read_bytes().splitlines(keepends=True) for f in self.files}
        self.times = {f.name: row_times_s(f) for f in self.files}
        self.done = dict.fromkeys(self.lines, 0)
        self.target = target
        (target / "mission.toml").write_bytes((source / "mission.toml").read_bytes())
        self.end_s = max(t[-1] for t in self.times.values())

    def until(self, t_s: float) -> None:
        """Append every row at or before ``t_s`` (the header first)."""
        for name, lines in self.lines.items():
            n = 1 + int(np.searchsorted(self.times[name], t_s, side="right"))
            with open(self.target / name, "ab") as out:
                out.write(b"".join(lines[self.done[name]:n]))
            self.done[name] = n


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--minutes", type=float, default=30.0, help="mission length")
    parser.add_argument("--seed", type=int, default=21, help="the simulated mission's seed")
    parser.add_argument("--polls", type=int, default=40, help="polls measured")
    parser.add_argument("--tail", type=float, default=30.0, help="s of rows left to come")
    parser.add_argument("--step", type=float, default=WatchParams.poll_s,
                        help="s of rows before each poll")
    args = parser.parse_args()
    if args.tail < args.polls * args.step:
        parser.error(f"--tail {args.tail:g} s holds fewer rows than {args.polls} polls of "
                     f"{args.step:g} s take: the last polls would gain nothing")

    print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    with tempfile.TemporaryDirectory() as tmp:
        writer = Writer(simulated_folder(args.minutes, args.seed, Path(tmp)), Path(tmp) / "live")
        size = sum(f.stat().st_size for f in writer.files) / 1e6
        print(f"mission: {args.minutes:g} min, {size:.1f} MB of CSV")
        t_s = writer.end_s - args.tail
        writer.until(t_s)

        def advance() -> None:
            nonlocal t_s
            t_s += args.step
            writer.until(t_s)

        with Watch([writer.target], lambda event: None, params=WatchParams(verbose=True),
                   clock=time.monotonic) as watch:
            ms, kind = follow(watch, args.polls, advance)
    print(f"load average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    print_polls(ms, kind, "whole folder")
    later = ms[kind != "W"]
    if not len(later):
        return
    share = later.mean() / (args.step * 1e3) * 100
    first = int(np.argmax(kind == "w")) if (kind == "w").any() else len(kind)
    steady = ms[first + 1:]
    steady_share = steady.mean() / (args.step * 1e3) * 100 if len(steady) else share
    print(f"after the whole-folder polls, one poll a {args.step:g} s: {share:.1f} % of "
          f"one core; after the first window ({ms[first] if first < len(ms) else 0:.0f} ms): "
          f"{steady_share:.1f} % (target <= 5 %)")
    windows = ms[kind == "w"]
    window = f"window polls median {np.median(windows):.1f} ms" if len(windows) else "no window"
    print_row(f"`watchcsv.py --minutes {args.minutes:g}`: a watch following a simulated CSV "
              f"folder ({size:.1f} MB) gaining {args.step:g} s of rows per poll, "
              f"{args.polls} polls",
              f"{window}, {int((kind == '-').sum())} polls ingesting nothing; "
              f"{share:.1f} % of one core after the whole-folder polls, **{steady_share:.1f} "
              "%** after the first window",
              "window poll flat with the log's length; <= 5 % of a core")

if __name__ == "__main__":
    main()
