"""The CPU of one ``cptlogs watch`` poll over a PD0 file and an alog being written.

The real recording ``tests/data/adcp/vmdas01_wh.ENX`` (3713 one-second ensembles,
VMDAS's GPS fixes, 62 minutes) is written beside an alog of nav at 10 Hz and chem at
100 Hz on its clock (``cptlogs.export.alogwrite.write_alog``).  A
:class:`~cptlogs.watch.session.Watch` follows copies that first hold ``--minutes`` of
both, then gain ``--step`` seconds of ensembles and lines before each poll (by default
the watch's poll interval: loggers flushing in real time), each ensemble ``--adcp-lag``
seconds after its time (default 1: an ensemble's time is its first ping's, and it is
written after its last, an ensemble interval later; 0 is the costliest case, where an
ensemble often arrives before the nav line before it and the next poll's lines move the
horizon again).

With ``--foxglove`` the watch also serves the live Foxglove view (on a free local port,
no client), updated at every poll that reads something.

Measured: the CPU (``time.process_time``) of each ``Watch.step``, printed poll by poll
with what it ingested: the whole copies (the first polls, until an earlier poll lies a
reach back, and any whose fixes move the clock correction), a window, or nothing; the
median and p95 of each kind, and the mean of the polls from the first window on as a
share of one core at one poll per ``--step``.

Targets: a window poll flat with the file's length (``--minutes 55`` within 20 % of
``--minutes 5``), where a whole poll grows with it; at most 5 % of one core.

Run: ``.venv/bin/python benchmarks/watchpd0.py [--minutes 30] [--polls 40]``.
"""

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
from pollcpu import follow, print_polls
from resultrow import print_row

from cptlogs import Mission
from cptlogs.export.alogwrite import write_alog
from cptlogs.ingest.pd0 import read_ensembles
from cptlogs.ingest.pd0scan import read_layout
from cptlogs.watch.foxglove import FoxgloveSink, ServeAddress
from cptlogs.watch.live import IngestOptions
from cptlogs.watch.session import Watch, WatchParams

PD0 = Path(__file__).resolve().parent.parent / "tests" / "data" / "adcp" / "vmdas01_wh.ENX"
OPTIONS = IngestOptions(profile="moos-nav", origin="21.3,-157.9")
NS_PER_S = 1_000_000_000


def vehicle_alog(time_ns: np.ndarray, path: Path) -> Path:
    """Nav at 10 Hz and chem at 100 Hz over the ensembles' span, a plume crossed every
    37 s, as one alog."""
    start, span_s = int(time_ns[0]), (time_ns[-1] - time_ns[0]) / NS_PER_S

    def times(rate_hz: float) -> tuple[np.ndarray, pd.Series]:
        t = np.arange(0.0, span_s, 1.0 / rate_hz)
        return t, pd.Series(pd.to_datetime(start + np.round(t * 1e9).astype(np.int64),
                                           utc=True))

    t_nav, nav_times = times(10.0)
    t_chem, chem_times = times(100.0)
    hits = (np.abs(3.0 * np.cos(t_chem / 5.0)) < 1.0) & ((t_chem % 37.0) < 25.0)
    mission = Mission.build(
        "vehicle",
        nav=pd.DataFrame({"time": nav_times, "x_m": 40.0 - 0.1 * t_nav + 3.0 * np.sin(t_nav / 5.0),
                          "y_m": 3.0 * np.cos(t_nav / 5.0)}),
        chem=pd.DataFrame({"time": chem_times, "value": np.where(hits, 1.0, 0.05)}))
    return write_alog(mission, path)


class Writer:
    """Appends the PD0's ensembles and the alog's lines up to a time to the copies, the
    ensembles ``lag_s`` later."""

    def __init__(self, alog: Path, live: Path, lag_s: float) -> None:
        data, layout = read_layout(PD0)
        self.pd0 = [data[s:e].tobytes() for s, e in layout.ensembles]
        self.pd0_s = read_ensembles(PD0).profile.time_ns / NS_PER_S + lag_s
        lines = alog.read_bytes().splitlines(keepends=True)
        header = [line for line in lines if line.startswith(b"%")]
        start_s = float(next(line.split()[2] for line in header if b"LOGSTART" in line))
        self.alog = lines[len(header):]
        self.alog_s = start_s + np.array([float(line.split(None, 1)[0]) for line in self.alog])
        self.targets = [live / alog.name, live / PD0.name]
        live.mkdir(parents=True)
        self.targets[0].write_bytes(b"".join(header))
        self.targets[1].write_bytes(b"")
        self.done = [0, 0]

    def until(self, t_s: float) -> None:
        """Append every line and ensemble at or before ``t_s`` (s since the epoch)."""
        for i, (records, times) in enumerate(((self.alog, self.alog_s),
                                              (self.pd0, self.pd0_s))):
            n = int(np.searchsorted(times, t_s, side="right"))
            with open(self.targets[i], "ab") as out:
                out.write(b"".join(records[self.done[i]:n]))
            self.done[i] = n


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--minutes", type=float, default=30.0,
                        help="minutes of log written before the watch starts (at most 61)")
    parser.add_argument("--polls", type=int, default=40, help="polls measured")
    parser.add_argument("--step", type=float, default=WatchParams.poll_s,
                        help="s of log before each poll")
    parser.add_argument("--adcp-lag", type=float, default=1.0,
                        help="s after its time an ensemble is written")
    parser.add_argument("--foxglove", action="store_true",
                        help="serve the live Foxglove view too")
    args = parser.parse_args()

    print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    with tempfile.TemporaryDirectory() as tmp:
        ensembles_ns = read_ensembles(PD0).profile.time_ns
        alog = vehicle_alog(ensembles_ns, Path(tmp) / "vehicle.alog")
        writer = Writer(alog, Path(tmp) / "live", args.adcp_lag)
        t_s = ensembles_ns[0] / NS_PER_S + args.minutes * 60.0
        if t_s + args.polls * args.step > ensembles_ns[-1] / NS_PER_S:
            parser.error(f"the recording ends before {args.polls} polls after "
                         f"{args.minutes:g} min")
        writer.until(t_s)

        def advance() -> None:
            nonlocal t_s
            t_s += args.step
            writer.until(t_s)

        sinks = [FoxgloveSink(ServeAddress("127.0.0.1", 0))] if args.foxglove else []
        with Watch(writer.targets, lambda event: None, ingest_options=OPTIONS,
                   params=WatchParams(verbose=True), clock=time.monotonic,
                   sinks=sinks) as watch:
            ms, kind = follow(watch, args.polls, advance)
    print(f"load average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    print(f"log: {args.minutes:g} min, {writer.done[1]} ensembles written by the end")
    print_polls(ms, kind, "whole copies")
    first = int(np.argmax(kind == "w")) if (kind == "w").any() else len(kind)
    steady = ms[first:]
    share = steady.mean() / (args.step * 1e3) * 100 if len(steady) else float("nan")
    print(f"from the first window on ({len(steady)} polls), one poll a {args.step:g} s: "
          f"{share:.1f} % of one core (target <= 5 %)")
    whole, windows = ms[kind == "W"], ms[kind == "w"]
    print_row(f"`watchpd0.py --minutes {args.minutes:g}`: a watch following the real PD0 "
              f"`vmdas01_wh.ENX` and a 100 Hz alog {args.minutes:g} min in, gaining "
              f"{args.step:g} s of both per poll, each ensemble written {args.adcp_lag:g} s "
              f"after its time, {args.polls} polls"
              + (", the live Foxglove view served" if args.foxglove else ""),
              f"window polls median **{np.median(windows) if len(windows) else 0:.0f} ms** "
              f"({len(windows)} polls), {len(whole)} whole polls (median "
              f"{np.median(whole):.0f} ms, {int((kind[:first] == 'W').sum())} before the "
              f"first window); **{share:.1f} %** of one core from the first window on",
              "window poll flat with the file's length; <= 5 % of a core")


if __name__ == "__main__":
    main()
