"""Windows of a CSV folder being appended: each file's header line and its rows from a checkpoint.

A CSV folder's copy (:class:`cptlogs.watch.tail.TailedFolder`) holds several files, so
its checkpoint is a :class:`FolderMark`: every file's length and the latest row time
of each file the CSV reader read.  Its window is a folder (:func:`write_window`): for
every file read, its header line (the preamble) and its rows from the mark's length
on, left out when it has none; every other file (``mission.toml``) as it is, and only
while it is as long as at the mark and no file has appeared since.  A window holds
(:func:`holds`) when each of its files' rows lie in time order from that file's latest
at the mark on and Arrow inferred for each column the type it inferred from the whole
file: a cell is then parsed to the very value an ingest of the whole folder gives it.
:func:`gained` tells, without an ingest, the time and stream of each row the files
gained since a mark.
"""

import shutil
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cptlogs.errors import CptlogsError
from cptlogs.ingest.csv import TIME_COLUMN, read_csv, spec_file
from cptlogs.ingest.extract import row_times_ns
from cptlogs.ingest.pipeline import InputReport
from cptlogs.ingest.profile import Profile, StreamSpec
from cptlogs.ingest.source import RecordOrder
from cptlogs.watch.windowfile import write_from

BEFORE_ALL_NS = -(1 << 63)
"""A time before every row (ns since the epoch): the latest row of a file read from its
start."""


@dataclass(frozen=True)
class FolderMark:
    """Where a folder copy stood at one snapshot: each file's length (bytes), and the
    latest row time (ns since the epoch) of each file the CSV reader read."""

    sizes: tuple[tuple[str, int], ...]
    last_ns: tuple[tuple[str, int], ...]


def windowable(report: InputReport, copy: Path) -> bool:
    """Whether the input ``report`` of a whole snapshot, the copy ``copy``, is a CSV
    folder whose reader said how the rows of each file lie."""
    return (report.format == "csv" and copy.is_dir() and report.order is not None
            and bool(report.order.files))


def mark(copy: Path, order: RecordOrder, before: FolderMark | None) -> FolderMark:
    """The mark of ``copy`` once ``order`` was read from it (or from its window framed
    at ``before``: a file the window left out has gained no row since)."""
    last = dict(before.last_ns) if before is not None else {}
    last.update((name, part.last_ns) for name, part in order.files)
    return FolderMark(sizes=tuple((p.name, p.stat().st_size) for p in _files(copy)),
                      last_ns=tuple(sorted(last.items())))


def start(marks: list[FolderMark | None], before_ns: int) -> tuple[FolderMark, int]:
    """Where a window holding every row from ``before_ns`` (ns since the epoch) on starts,
    of a folder whose ``marks`` are given oldest first (None: none at that checkpoint):
    per file read, at the latest mark whose rows of that file all lie before
    ``before_ns`` (at the file's start when none does), every other file as at the
    latest mark.  Returns it and the index of the earliest mark it takes a file from."""
    latest = next(m for m in reversed(marks) if m is not None)
    sizes, last, used = dict(latest.sizes), {}, len(marks) - 1
    for name in dict(latest.last_ns):
        early = [(k, m) for k, m in enumerate(marks)
                 if m is not None and dict(m.last_ns).get(name, before_ns) < before_ns]
        if early:
            k, mark = early[-1]
            sizes[name], last[name] = dict(mark.sizes)[name], dict(mark.last_ns)[name]
            used = min(used, k)
        else:
            sizes[name], last[name] = 0, BEFORE_ALL_NS
    return FolderMark(tuple(sorted(sizes.items())), tuple(sorted(last.items()))), used


def write_window(copy: Path, path: Path, at: FolderMark) -> bool:
    """Write the window of ``copy`` from ``at`` into the folder ``path``; False (nothing
    to read) when a file appeared since or one the reader does not read changed."""
    sizes, read = dict(at.sizes), dict(at.last_ns)
    files = _files(copy)
    if not _as_marked(files, at):
        return False
    shutil.rmtree(path, ignore_errors=True)
    path.mkdir(parents=True)
    for file in files:
        if file.name not in read:
            write_from(file, path / file.name, b"", 0)
        elif file.stat().st_size > sizes[file.name]:
            header = _header(file)
            write_from(file, path / file.name, header, max(sizes[file.name], len(header)))
    return True


def holds(order: RecordOrder | None, pinned: RecordOrder, at: FolderMark) -> bool:
    """Whether the window framed at ``at`` and read as ``order`` reads as the whole folder
    (read as ``pinned``) would: each file's rows in time order from its latest at the
    mark on, with the columns and types of the whole file."""
    if order is None:
        return False
    whole, last = dict(pinned.files), dict(at.last_ns)
    return all(name in whole and name in last and part.ordered and part.local
               and part.first_ns >= last[name] and part.sources == whole[name].sources
               for name, part in order.files)


def gained(copy: Path, at: FolderMark, profile: Profile, read_to_ns: Mapping[str, int]
           ) -> list[tuple[int, frozenset[str]]] | None:
    """Each row the files of ``copy`` that the reader reads gained since ``at``: its time
    (ns since the epoch, as the reader gives it) and the stream its file feeds under
    ``profile``.  None unless no file appeared and every other file is as at the mark,
    and the times of each file's new rows parse, lie in time order from its latest at the
    mark on and after ``read_to_ns`` of their stream (the latest row the settled steps
    read).  Only the time column is read: a bad value in another column is reported by
    the ingest of the next poll that moves the horizon."""
    sizes, last = dict(at.sizes), dict(at.last_ns)
    if not _as_marked(_files(copy), at):
        return None
    rows: list[tuple[int, frozenset[str]]] = []
    for spec in profile.specs():
        file = spec_file(spec, copy)
        if file is None or file.stat().st_size == sizes[file.name]:
            continue
        t_ns = _new_times(file, sizes[file.name], spec)
        if t_ns is None or not len(t_ns) or t_ns[0] < last[file.name] \
                or np.any(np.diff(t_ns) < 0) or t_ns[0] <= read_to_ns.get(spec.stream, t_ns[0]):
            return None
        rows += [(int(t), frozenset({spec.stream})) for t in t_ns]
    return rows


def _new_times(file: Path, offset: int, spec: StreamSpec) -> np.ndarray | None:
    """The times of ``spec``'s rows of ``file`` after its first ``offset`` bytes, from its
    time column alone (None when they do not read)."""
    with open(file, "rb") as f:
        f.seek(offset)
        text = _header(file) + f.read()
    try:
        table = read_csv(file, text, columns=[spec.time or TIME_COLUMN])
        return row_times_ns(spec, table, str(file), default_time=TIME_COLUMN)
    except CptlogsError:
        return None


def latest_ns(at: FolderMark) -> int:
    """The latest row time of the folder at ``at`` (ns since the epoch)."""
    return max(t for _, t in at.last_ns)


def _as_marked(files: list[Path], at: FolderMark) -> bool:
    """Whether ``files`` are the folder's files at ``at`` (none appeared), each one the
    reader did not read (``mission.toml``) as long as then."""
    sizes, read = dict(at.sizes), dict(at.last_ns)
    return {p.name for p in files} == set(sizes) and all(
        p.stat().st_size == sizes[p.name] for p in files if p.name not in read)


def _header(file: Path) -> bytes:
    """The first line of ``file`` (the CSV reader's header: a newline always ends a row)."""
    with open(file, "rb") as f:
        return f.readline()


def _files(copy: Path) -> list[Path]:
    return sorted(p for p in copy.iterdir() if p.is_file())
