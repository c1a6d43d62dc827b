"""A window's file: a preamble, then a copy's bytes from a record's start on.

Every format read by windows (:mod:`cptlogs.watch.window`) writes its windows so: an
alog's ``%%`` header, an MCAP file's header and definitions
(:mod:`cptlogs.watch.mcapwindow`) or a CSV file's header line
(:mod:`cptlogs.watch.csvwindow`), then the copy from an offset.
"""

import shutil
from pathlib import Path

COPY_BYTES = 1 << 20
"""Bytes copied into a window at a time."""


def write_from(copy: Path, path: Path, preamble: bytes, offset: int) -> None:
    """Write ``preamble``, then ``copy``'s bytes from ``offset`` (a record's start) on,
    into ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(copy, "rb") as src, open(path, "wb") as out:
        out.write(preamble)
        src.seek(offset)
        shutil.copyfileobj(src, out, COPY_BYTES)
