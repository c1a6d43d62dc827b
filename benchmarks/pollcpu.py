"""The CPU of each poll of a watch following logs written a step at a time, and what
each poll ingested: the loop and the printout that ``watchcsv.py`` and ``watchpd0.py``
share."""

import time
from collections.abc import Callable

import numpy as np

from cptlogs.watch.session import Watch


def follow(watch: Watch, polls: int, advance: Callable[[], None]) -> tuple[np.ndarray, np.ndarray]:
    """Poll ``watch`` ``polls`` times, calling ``advance()`` (the writer's next step) after
    each; per poll, its CPU (ms, ``time.process_time``) and what it ingested: ``W`` the
    whole copies, ``w`` a window, ``-`` nothing."""
    cpu, kinds = [], []
    for _ in range(polls):
        live = watch.live
        before, start = (live.snapshots, live.whole_ingests), time.process_time()
        watch.step()
        cpu.append(time.process_time() - start)
        kinds.append("-w"[live.snapshots > before[0]] if live.whole_ingests == before[1]
                     else "W")
        advance()
    return np.array(cpu) * 1e3, np.array(kinds)


def print_polls(ms: np.ndarray, kind: np.ndarray, whole: str) -> None:
    """Print every poll's CPU and kind, then the median and p95 of each kind (``whole``:
    what a whole poll ingests, for the labels)."""
    print(f"per poll (ms CPU; W: {whole}, w: window, -: nothing ingested):",
          " ".join(f"{m:.0f}{k}" for m, k in zip(ms, kind, strict=True)))
    for label, part in ((whole, ms[kind == "W"]), ("window", ms[kind == "w"]),
                        ("nothing ingested", ms[kind == "-"])):
        if len(part):
            print(f"{label}: {len(part)} polls, median {np.median(part):.1f} ms, "
                  f"p95 {np.percentile(part, 95):.1f} ms")
