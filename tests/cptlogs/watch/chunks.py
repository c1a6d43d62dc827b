"""The test writer: logs appended to their files in chunks of random size, cut anywhere.

:func:`write_in_chunks` copies finished files (a file, or every file of a folder) to
their places piece by piece, drawing which file grows and by how much from the
``numpy.random.Generator`` it is given, and calls ``step`` after every piece: a watch
then sees every state a writer could leave, records cut in the middle included.
"""

from collections.abc import Callable
from pathlib import Path

import numpy as np


def sources(path: Path, target: Path) -> list[tuple[Path, Path]]:
    """The files of ``path`` (itself, or a folder's files) and where each is written."""
    if path.is_dir():
        return [(p, target / p.name) for p in sorted(path.iterdir()) if p.is_file()
                and not p.name.startswith(".")]
    return [(path, target)]


def write_in_chunks(pairs: list[tuple[Path, Path]], rng: np.random.Generator, chunks: int,
                    step: Callable[[], object]) -> list[tuple[Path, int]]:
    """Append each source to its target in about ``chunks`` pieces in all, in a random
    order of files, ``step()`` after each; every target ends equal to its source.
    Returns where each piece ended: its target and the target's length then."""
    data = [src.read_bytes() for src, _ in pairs]
    done = [0] * len(pairs)
    cuts = []
    total = sum(len(d) for d in data)
    for _, target in pairs:
        target.parent.mkdir(parents=True, exist_ok=True)
    while any(d < len(b) for d, b in zip(done, data, strict=True)):
        open_files = [i for i, b in enumerate(data) if done[i] < len(b)]
        i = int(rng.choice(open_files))
        size = int(rng.integers(1, 2 * total // chunks + 2))
        piece = data[i][done[i]:done[i] + size]
        with open(pairs[i][1], "ab") as out:
            out.write(piece)
        done[i] += len(piece)
        cuts.append((pairs[i][1], done[i]))
        step()
    return cuts
