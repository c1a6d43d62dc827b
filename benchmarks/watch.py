"""``cptlogs watch``: what one poll costs as a log grows, and how soon an event follows
its bytes.

Each sample of data_samples/ (the 3.5-minute duck MCAP, the 4.3-minute sci CSV folder)
is appended to its file in 20 equal pieces; after each piece the watch's loop polls once
(``Watch.step``). Printed per sample: the CPU time of a poll after the first piece and
after the last (a poll ingests everything written so far, so it grows with the log;
docs/watch.md), and the wall time of the poll that reported the declaration: the delay
between the declaration's bytes reaching the file and its line, beyond the wait for the
next poll (0.5 s). Target: a poll of a sample under the 0.5 s poll interval.

Run: ``.venv/bin/python benchmarks/watch.py``
"""

import shutil
import tempfile
import time
from pathlib import Path

from resultrow import print_row

from cptlogs.watch.session import Watch

ROOT = Path(__file__).resolve().parent.parent
SAMPLES = (ROOT / "data_samples" / "duck_mission.mcap", ROOT / "data_samples" / "sci_mission")
PIECES = 20


def files_of(sample: Path, target: Path) -> list[tuple[bytes, Path]]:
    if sample.is_dir():
        return [(p.read_bytes(), target / p.name) for p in sorted(sample.iterdir())
                if p.is_file() and not p.name.startswith(".")]
    return [(sample.read_bytes(), target)]


def measure(sample: Path, folder: Path) -> tuple[float, float, float]:
    """CPU seconds of the first and the last poll, wall seconds of the declaring one."""
    target = folder / sample.name
    files = files_of(sample, target)
    for _, path in files:
        path.parent.mkdir(parents=True, exist_ok=True)
    events: list = []
    cpu, declaring = [], None
    with Watch([target], events.append) as watch:
        for k in range(1, PIECES + 1):
            for data, path in files:
                with open(path, "ab") as out:
                    out.write(data[len(data) * (k - 1) // PIECES:len(data) * k // PIECES])
            seen = len(events)
            start, wall = time.process_time(), time.perf_counter()
            watch.step()
            cpu.append(time.process_time() - start)
            if any(e.kind == "declaration" for e in events[seen:]):
                declaring = time.perf_counter() - wall
    return cpu[0], cpu[-1], declaring


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        measure(SAMPLES[0], Path(tmp) / "warm")  # load the compiled kernels once
        shutil.rmtree(Path(tmp) / "warm")
        figures = []
        for sample in SAMPLES:
            first, last, declaring = measure(sample, Path(tmp))
            print(f"{sample.name}: poll CPU {first:.3f} s after 1/{PIECES} of the log, "
                  f"{last:.3f} s after all of it; the declaring poll took {declaring:.3f} s")
            figures.append(f"{sample.name} **{last:.2f} s** (declaring poll {declaring:.2f} s)")
    print_row("`watch.py`: one poll at the end of each sample, CPU", "; ".join(figures),
              "< 0.5 s (the poll interval)")


if __name__ == "__main__":
    main()
