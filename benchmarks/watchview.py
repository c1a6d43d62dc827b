"""``cptlogs watch --foxglove``: the CPU of one update of the live view, by part.

A simulated mission (``--seed``, ``--minutes`` long, as ``benchmarks/watch.py`` makes
it: chem at 100 Hz, nav at 10 Hz, flow at 1 Hz) is written as a MOOS alog, or with
``--format mcap`` as an MCAP file being recorded. A watch
(:class:`~cptlogs.watch.session.Watch`, in this process, reading the log as
``benchmarks/watch.py``'s does) with a Foxglove server on a free local port first polls
the log written but for its last ``--updates`` half-seconds, then half a second of log
(its cycles) arrives before each poll, as a logger flushing in real time writes it. Each
poll ingests a window and updates the view.

Printed, as medians over the polls that read a window (the first few after the first
poll ingest the whole log: no checkpoint is early enough yet; ``time.process_time``,
this process, the server's own threads included): the CPU of a poll (``Watch.step``),
of the whole mission so far (``LiveReplay.whole_mission``, timed first, so the view
finds it made) and of the rest of the view's update (``FoxgloveSink.update``).  Run on a
quiet machine: a loaded one inflates every figure.

Run: ``.venv/bin/python benchmarks/watchview.py [--minutes 30] [--updates 20]
[--format alog]``
"""

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

from resultrow import print_row
from watch import LABELS, ORIGIN, simulated_log

from cptlogs.watch.foxglove import FoxgloveSink, ServeAddress
from cptlogs.watch.live import IngestOptions
from cptlogs.watch.session import Watch, WatchParams

HALF_S_NS = 500_000_000
OPTIONS = {"alog": IngestOptions(profile="moos-nav", origin=ORIGIN), "mcap": IngestOptions()}
"""How the watch reads each format (``benchmarks/watch.py``'s ``WATCH_ARGS``)."""


class Timed:
    """A live view that times ``sink``'s updates and, first, the whole mission; updated
    at every poll that read something (a watch whose only view is the sink skips the
    polls that cannot change what it shows)."""

    settled_only = False
    rows_only = True  # as the sink

    def __init__(self, sink: FoxgloveSink) -> None:
        self.sink, self.whole_s, self.update_s = sink, [], []

    def update(self, live, horizon_ns, now) -> None:
        start = time.process_time()
        live.whole_mission()
        middle = time.process_time()
        self.sink.update(live, horizon_ns, now)
        self.whole_s.append(middle - start)
        self.update_s.append(time.process_time() - middle)

    def close(self) -> None:
        self.sink.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--minutes", type=float, default=30.0, help="mission length")
    parser.add_argument("--updates", type=int, default=20, help="updates measured")
    parser.add_argument("--seed", type=int, default=21, help="the simulated mission's seed")
    parser.add_argument("--format", choices=sorted(LABELS), default="alog",
                        help="the log written")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        log = simulated_log(args.minutes, args.seed, Path(tmp), args.format)
        end_ns = log.cycles[-1][0] - args.updates * HALF_S_NS
        first = sum(1 for t, _ in log.cycles if t <= end_ns)
        path = Path(tmp) / f"live.{args.format}"
        path.write_bytes(log.header + b"".join(data for _, data in log.cycles[:first]))
        timed = Timed(FoxgloveSink(ServeAddress("127.0.0.1", 0)))
        options = OPTIONS[args.format]
        steps: list[float] = []
        windowed: list[bool] = []
        with Watch([path], lambda event: None, ingest_options=options, params=WatchParams(),
                   sinks=[timed]) as watch:
            watch.step()
            i = first
            for _ in range(args.updates):
                batch_end = log.cycles[i][0] + HALF_S_NS
                j = i
                while j < len(log.cycles) and log.cycles[j][0] < batch_end:
                    j += 1
                with open(path, "ab") as out:
                    out.write(b"".join(data for _, data in log.cycles[i:j]))
                i = j
                before, start = watch.live.whole_ingests, time.process_time()
                watch.step()
                steps.append(time.process_time() - start)
                windowed.append(watch.live.whole_ingests == before)
            whole_ingests = watch.live.whole_ingests
        size_mb = path.stat().st_size / 1e6
    kept = [k for k, w in enumerate(windowed) if w]  # the window polls (not the first ones)
    if not kept:
        raise RuntimeError("no poll read a window: measure more updates")
    step = statistics.median(steps[k] for k in kept)
    update = statistics.median(timed.update_s[k + 1] for k in kept)
    whole = statistics.median(timed.whole_s[k + 1] for k in kept)
    print(f"log: {args.minutes:g} min, {size_mb:.0f} MB; {len(kept)} window polls measured "
          f"after the first poll ({whole_ingests} poll(s) ingested the whole log); load "
          f"average {os.getloadavg()[0]:.1f}")
    print(f"median CPU: poll {1000 * step:.0f} ms, of which the whole mission so far "
          f"{1000 * whole:.0f} ms and the rest of the view's update {1000 * update:.0f} ms")
    print_row(f"`watchview.py`: a `watch --foxglove` poll of a {args.minutes:g}-min "
              f"simulated {LABELS[args.format]}, half a second of log each",
              f"CPU per poll **{1000 * step:.0f} ms** (whole mission {1000 * whole:.0f} ms, "
              f"view {1000 * update:.0f} ms)", "no whole ingest per update")


if __name__ == "__main__":
    main()
