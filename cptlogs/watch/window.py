"""Reading only the end of logs being written: a window of each copy, over a pinned past.

Once a snapshot of the whole copies is declared on, the past up to the lag gate's
horizon is settled: the declarer's state there is carried on
(:func:`cptlogs.replay.online.continue_online`), so a later snapshot needs only the rows
from a little before that horizon.  :class:`Windows` keeps, after every snapshot, a
:class:`Checkpoint` (each copy's length and the latest record time in it) and writes a
window of each copy: its preamble (an alog's ``%%`` header; an MCAP file's header and
definitions, :mod:`cptlogs.watch.mcapwindow`) and its complete records from the latest
checkpoint whose records all lie more than the reader's reach
(:attr:`~cptlogs.ingest.source.RecordOrder.reach_ns`) before the first row the next
steps need (the last nav and flow rows at or before the horizon).  Every row after that
is then the very row an ingest of the whole copies makes.

A window holds when the records gained since the last checkpoint leave the settled past
as it was (each in time order, or written late but after what the steps up to the
horizon read: :meth:`cptlogs.watch.live.LiveInputs.news`) and its reader says
(:class:`~cptlogs.ingest.source.RecordOrder`) that nothing was chosen from the whole
file and that the sources are those the snapshot pinned; an MCAP file's records are
checked on the window itself (what :mod:`cptlogs.watch.mcapnews` tells of them only
lets a poll that cannot change anything skip its ingest): all in time order, none
earlier than the checkpoint's latest; a PD0 file's likewise, read with the clock
correction the whole file takes and checked against its fixes
(:mod:`cptlogs.watch.pd0window`).  A record written late leaves every
checkpoint's latest time the latest of all the records before it.  Only plain alogs,
CSV folders (a folder's files each have a checkpoint of their own, and their rows must
lie in time order: :mod:`cptlogs.watch.csvwindow`), MCAP files being recorded and one
PD0 file are read by windows; other formats, time offsets and files read again always
take a whole snapshot (:mod:`cptlogs.watch.live`).
"""

from dataclasses import dataclass, replace
from pathlib import Path

from cptlogs.ingest import IngestResult
from cptlogs.ingest.alogscan import GZIP_MAGIC, header_bytes
from cptlogs.ingest.source import RecordOrder
from cptlogs.watch import csvwindow
from cptlogs.watch.csvwindow import FolderMark
from cptlogs.watch.mcapnews import McapNews
from cptlogs.watch.mcapwindow import McapPreambles
from cptlogs.watch.pd0window import Pd0Clock
from cptlogs.watch.windowfile import write_from

PREAMBLE_BYTES = 1 << 16
"""How much of a copy's start is searched for its preamble."""
WINDOWED_FILES = ("alog", "mcap", "pd0")
"""The formats of single files whose readers can say a window reads as the whole file."""
NEWS_READ = ("alog", "csv")
"""The formats whose gained records :meth:`cptlogs.watch.live.LiveInputs.news` reads and
vouches for: a window of them holds on its word.  An MCAP file's gained messages are
told too (:mod:`cptlogs.watch.mcapnews`: for a poll that can change nothing), but its
window is checked on its own records (:meth:`Windows.holds`)."""


@dataclass(frozen=True)
class Checkpoint:
    """Where the copies stood at one snapshot: each copy's length (bytes) and the latest
    record time in it (ns since the epoch); ``files``: each folder copy's own mark (None
    for a file)."""

    sizes: tuple[int, ...]
    last_ns: tuple[int, ...]
    files: tuple[FolderMark | None, ...] = ()


class Windows:
    """The windows of ``copies``, written under ``folder`` with the same file names."""

    def __init__(self, copies: list[Path], folder: Path) -> None:
        self.copies = copies
        self.paths = [folder / str(i) / c.name for i, c in enumerate(copies)]
        self.checkpoints: list[Checkpoint] = []
        self.pinned: list[RecordOrder] | None = None
        self.formats: list[str] = []
        """The format of each input of the snapshot that pinned its sources."""
        self.start: Checkpoint | None = None
        self.mcap = McapPreambles()
        self.mcap_news = McapNews()
        self.pd0 = Pd0Clock()
        self.first_needed_ns = 0
        """The first row the steps need, as the last window was framed for."""

    def reset(self) -> None:
        """Forget every checkpoint (a file read again, or a snapshot that cannot window)."""
        self.checkpoints, self.pinned, self.formats, self.start = [], None, [], None
        self.mcap.reset()
        self.mcap_news.reset()
        self.pd0.reset()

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
            self.formats = [r.format for r in result.inputs]
        if self.pinned is None:
            return
        self.pd0.settled(result, whole)
        sizes = tuple(c.stat().st_size for c in self.copies)
        read = self.pinned if whole else orders
        before = [None] * len(self.copies) if whole or self.start is None else self.start.files
        files = tuple(csvwindow.mark(c, o, b) if o is not None and o.files else None
                      for c, o, b in zip(self.copies, read, before, strict=True))
        last = [csvwindow.latest_ns(f) if f is not None else o.last_ns if o is not None else -1
                for o, f in zip(read, files, strict=True)]
        if not whole and self.checkpoints:  # a window's records after a late one may all be earlier
            last = [max(t, prev) for t, prev in zip(last, self.checkpoints[-1].last_ns,
                                                    strict=True)]
        self.checkpoints.append(Checkpoint(sizes, tuple(last), files))

    def frame(self, first_needed_ns: int) -> list[Path] | None:
        """Write the windows holding every row from ``first_needed_ns`` (ns since the
        epoch) on, and return their paths; ``None`` when no checkpoint is early enough."""
        if self.pinned is None:
            return None
        reach = max(o.reach_ns for o in self.pinned)
        early = [c for c in self.checkpoints if _latest_file_ns(c) + reach < first_needed_ns]
        if not early:
            return None
        first = self.checkpoints.index(early[-1])
        self.first_needed_ns = first_needed_ns
        folders = [csvwindow.start([c.files[i] for c in self.checkpoints],
                                   first_needed_ns - reach) if f is not None else None
                   for i, f in enumerate(early[-1].files)]
        first = min([first, *(f[1] for f in folders if f is not None)])
        self.start = replace(early[-1], files=tuple(f if f is None else f[0] for f in folders))
        self.checkpoints = self.checkpoints[first:]
        for copy, path, offset, files, fmt in zip(self.copies, self.paths, self.start.sizes,
                                                  self.start.files, self.formats, strict=True):
            if not self._write(copy, path, offset, files, fmt):
                return None
        return self.paths

    def _write(self, copy: Path, path: Path, offset: int, files: FolderMark | None,
               fmt: str) -> bool:
        """Write the window of ``copy`` (format ``fmt``) from ``offset``, or from
        ``files`` for a folder (False: it has none)."""
        if files is not None:
            return csvwindow.write_window(copy, path, files)
        if fmt == "mcap":
            return self.mcap.write(copy, path, offset)
        if fmt == "pd0":  # every ensemble reads alone
            write_from(copy, path, b"", offset)
            return True
        _write_window(copy, path, offset)
        return True

    def holds(self, result: IngestResult) -> bool:
        """Whether the window just framed reads as the whole copies would, once the
        records gained since the last checkpoint are known to leave the settled past as
        it is (:meth:`cptlogs.watch.live.LiveInputs.news`): every input's records are
        from the pinned sources, nothing chosen from the whole file, and those of an
        input whose gained records ``news`` does not read (an MCAP file) in time order
        from the checkpoint's latest on."""
        start, pinned = self.start, self.pinned
        if start is None or pinned is None:
            return False
        orders = [r.order for r in result.inputs]
        return len(orders) == len(pinned) and self.pd0.holds(
            result, self.first_needed_ns) and all(
            csvwindow.holds(o, p, files) if files is not None else
            o is not None and o.local and set(o.sources) <= set(p.sources)
            and (fmt in NEWS_READ or (o.ordered and o.first_ns >= last))
            for o, p, files, fmt, last in zip(orders, pinned, start.files, self.formats,
                                              start.last_ns, strict=True))


def _latest_file_ns(checkpoint: Checkpoint) -> int:
    """The latest record time in the copies that are files at ``checkpoint`` (a folder's
    files each start at a checkpoint of their own)."""
    return max((t for t, f in zip(checkpoint.last_ns, checkpoint.files, strict=True)
                if f is None), default=csvwindow.BEFORE_ALL_NS)


def _windowable(result: IngestResult, copies: list[Path]) -> bool:
    """Whether the whole snapshot ``result`` can be followed by windows: plain alogs
    whose records lie in order from some point on, MCAP files being recorded, or CSV
    folders; no time offset."""
    inputs = result.mission.meta.ingest.inputs if result.mission.meta.ingest else ()
    return (len(result.inputs) == len(copies)
            and all(r.order is not None and r.order.local and (
                csvwindow.windowable(r, c) if r.format == "csv" else
                r.format in WINDOWED_FILES and c.is_file()
                and _head(c, len(GZIP_MAGIC)) != GZIP_MAGIC)
                    for r, c in zip(result.inputs, copies, strict=True))
            and all(s.time_offset_s == 0 for record in inputs
                    for s in record.streams.values())
            and sum(r.format == "pd0" for r in result.inputs) <= 1)


def _head(copy: Path, size: int) -> bytes:
    with open(copy, "rb") as f:
        return f.read(size)


def _preamble(copy: Path) -> bytes:
    head = _head(copy, PREAMBLE_BYTES)
    return head[:header_bytes(head)]


def _write_window(copy: Path, path: Path, offset: int) -> None:
    """``copy``'s preamble, then its bytes from ``offset`` (a record's start) on."""
    preamble = _preamble(copy)
    write_from(copy, path, preamble, max(offset, len(preamble)))
