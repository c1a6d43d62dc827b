"""Reading only the end of logs being written: a window of each copy, over a pinned past.

Once a snapshot of the whole copies is declared on, the past up to the lag gate's
horizon is settled: the declarer's state there is carried on
(:func:`cptlogs.replay.online.continue_online`), so a later snapshot needs only the rows
from a little before that horizon.  :class:`Windows` keeps, after every snapshot, a
:class:`Checkpoint` (each copy's length and the latest record time in it) and writes a
window of each copy: its preamble (an alog's ``%%`` header) and its complete records
from the latest checkpoint whose records all lie more than the reader's reach
(:attr:`~cptlogs.ingest.source.RecordOrder.reach_ns`) before the first row the next
steps need (the last nav and flow rows at or before the horizon).  Every row after that
is then the very row an ingest of the whole copies makes.

A window holds when the records gained since the last checkpoint leave the settled past
as it was (each in time order, or written late but after what the steps up to the
horizon read: :meth:`cptlogs.watch.live.LiveInputs.news`) and its reader says
(:class:`~cptlogs.ingest.source.RecordOrder`) that nothing was chosen from the whole
file and that the sources are those the snapshot pinned.  A record written late leaves
every checkpoint's latest time the latest of all the records before it.  Only plain
alogs are read by windows; other formats, time offsets and files read again always take
a whole snapshot (:mod:`cptlogs.watch.live`).
"""

from dataclasses import dataclass
from pathlib import Path

from cptlogs.ingest import IngestResult
from cptlogs.ingest.alogscan import GZIP_MAGIC, header_bytes
from cptlogs.ingest.source import RecordOrder

PREAMBLE_BYTES = 1 << 16
"""How much of a copy's start is searched for its preamble."""
COPY_BYTES = 1 << 20
"""Bytes copied into a window at a time."""


@dataclass(frozen=True)
class Checkpoint:
    """Where the copies stood at one snapshot: each copy's length (bytes) and the latest
    record time in it (ns since the epoch)."""

    sizes: tuple[int, ...]
    last_ns: tuple[int, ...]


class Windows:
    """The windows of ``copies``, written under ``folder`` with the same file names."""

    def __init__(self, copies: list[Path], folder: Path) -> None:
        self.copies = copies
        self.paths = [folder / str(i) / c.name for i, c in enumerate(copies)]
        self.checkpoints: list[Checkpoint] = []
        self.pinned: list[RecordOrder] | None = None
        self.start: Checkpoint | None = None

    def reset(self) -> None:
        """Forget every checkpoint (a file read again, or a snapshot that cannot window)."""
        self.checkpoints, self.pinned, self.start = [], None, None

    def settled(self, result: IngestResult, whole: bool) -> None:
        """Record the checkpoint of the snapshot ``result`` (``whole``: of the whole
        copies, whose sources are pinned).  A checkpoint holds while the copies are only
        appended to: :meth:`reset` when one is read again."""
        orders = [r.order for r in result.inputs]
        if whole:
            if not _windowable(result, self.copies):
                self.reset()
                return
            self.pinned = [o for o in orders if o is not None]
        if self.pinned is None:
            return
        sizes = tuple(c.stat().st_size for c in self.copies)
        last = [o.last_ns if o is not None else -1 for o in (self.pinned if whole else orders)]
        if not whole and self.checkpoints:  # a window's records after a late one may all be earlier
            last = [max(t, before) for t, before in zip(last, self.checkpoints[-1].last_ns,
                                                        strict=True)]
        self.checkpoints.append(Checkpoint(sizes, tuple(last)))

    def frame(self, first_needed_ns: int) -> list[Path] | None:
        """Write the windows holding every row from ``first_needed_ns`` (ns since the
        epoch) on, and return their paths; ``None`` when no checkpoint is early enough."""
        if self.pinned is None:
            return None
        reach = max(o.reach_ns for o in self.pinned)
        early = [c for c in self.checkpoints if max(c.last_ns) + reach < first_needed_ns]
        if not early:
            return None
        self.start = early[-1]
        self.checkpoints = self.checkpoints[self.checkpoints.index(self.start):]
        for copy, path, offset in zip(self.copies, self.paths, self.start.sizes, strict=True):
            _write_window(copy, path, offset)
        return self.paths

    def holds(self, result: IngestResult) -> bool:
        """Whether the window just framed reads as the whole copies would, once the
        records gained since the last checkpoint are known to leave the settled past as
        it is (:meth:`cptlogs.watch.live.LiveInputs.news`): every input's records are
        from the pinned sources, nothing chosen from the whole file."""
        if self.start is None or self.pinned is None:
            return False
        orders = [r.order for r in result.inputs]
        return len(orders) == len(self.pinned) and all(
            o is not None and o.local and set(o.sources) <= set(p.sources)
            for o, p in zip(orders, self.pinned, strict=True))


def _windowable(result: IngestResult, copies: list[Path]) -> bool:
    """Whether the whole snapshot ``result`` can be followed by windows: plain alogs
    whose records lie in order from some point on, no time offset."""
    inputs = result.mission.meta.ingest.inputs if result.mission.meta.ingest else ()
    return (len(result.inputs) == len(copies)
            and all(r.format == "alog" and r.order is not None and r.order.local
                    for r in result.inputs)
            and all(c.is_file() and _head(c, len(GZIP_MAGIC)) != GZIP_MAGIC
                    for c in copies)
            and all(s.time_offset_s == 0 for record in inputs
                    for s in record.streams.values()))


def _head(copy: Path, size: int) -> bytes:
    with open(copy, "rb") as f:
        return f.read(size)


def _preamble(copy: Path) -> bytes:
    head = _head(copy, PREAMBLE_BYTES)
    return head[:header_bytes(head)]


def _write_window(copy: Path, path: Path, offset: int) -> None:
    """``copy``'s preamble, then its bytes from ``offset`` (a record's start) on."""
    path.parent.mkdir(parents=True, exist_ok=True)
    preamble = _preamble(copy)
    with open(copy, "rb") as src, open(path, "wb") as out:
        out.write(preamble)
        src.seek(max(offset, len(preamble)))
        while block := src.read(COPY_BYTES):
            out.write(block)
