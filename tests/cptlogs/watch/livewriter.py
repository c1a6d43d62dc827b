"""A writer in a process of its own: a finished log appended to its place in real time.

``python -m tests.cptlogs.watch.livewriter SOURCE TARGET SECONDS --chunks N --seed S``
appends what ``SOURCE`` holds beyond ``TARGET``'s current length to ``TARGET`` in about
``N`` pieces of random size cut anywhere (:func:`chunks.write_in_chunks`), sleeping a
random pause after each (exponential, ``SECONDS / N`` on average), so that the whole
takes about ``SECONDS`` of wall time: a mission of ``D`` s written at 20 times its pace
takes ``SECONDS = D / 20``.  The draws come from ``numpy.random.default_rng(S)``.
"""

import argparse
import time
from pathlib import Path

import numpy as np

from tests.cptlogs.watch.chunks import write_in_chunks


def append_rest(source: Path, target: Path, seconds: float, chunks: int, seed: int,
                folder: Path) -> None:
    """Append to ``target`` the part of ``source`` beyond its length, in pieces and
    pauses; ``folder`` holds the part to write while writing."""
    done = target.stat().st_size if target.exists() else 0
    rest = folder / f"{target.name}.rest"
    rest.write_bytes(source.read_bytes()[done:])
    rng = np.random.default_rng(seed)
    write_in_chunks([(rest, target)], rng, chunks,
                    lambda: time.sleep(float(rng.exponential(seconds / chunks))))
    rest.unlink()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("source", type=Path)
    parser.add_argument("target", type=Path)
    parser.add_argument("seconds", type=float)
    parser.add_argument("--chunks", type=int, default=40)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    append_rest(args.source, args.target, args.seconds, args.chunks, args.seed,
                args.source.parent)


if __name__ == "__main__":
    main()
