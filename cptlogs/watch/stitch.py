"""The whole mission so far for the live views, kept from snapshot to snapshot instead of
ingested again.

A live view (``--foxglove``, ``--html``) draws the mission of the whole log so far at
every update, while a window snapshot (:mod:`cptlogs.watch.window`) holds only the log's
end.  :class:`SoFar` keeps that whole mission: after a whole snapshot it is the mission
that snapshot's ingest made; after a window snapshot whose rows from ``from_ns`` (the
settled past's first needed row) on are those an ingest of the whole copies makes, it is
the previous mission's rows before ``from_ns`` and the window's rows from it on, per
table (every stream and ``flow_profile``).  The rows before ``from_ns`` stay the whole
copies' own: every line a window admits lies after the horizon, past ``from_ns``
(:meth:`~cptlogs.watch.live.LiveInputs.news`), so no row before it gains or loses a
line, and the window holds the same variables from the same apps (an MCAP file: the same
channels of the same schemas), which are what the rows are made of.
The stitching is lazy: windows are only noted until a view asks for the mission.
:meth:`SoFar.kept_before` tells a view which rows of the mission it is given are those
of the one it was given before (the rows before the first window's ``from_ns``, the
same rows), so that it need not compare them.

The metadata is what ``ingest`` of the whole copies gives, made as follows:

- ``t0`` and each stream's rows, span and median rate (``streams``): of the stitched
  tables (:meth:`~cptlogs.dataset.mission.Mission.build`, as the ingest builds them).
- ``provenance``: each copy's SHA-256, carried on over the bytes the copy gained (a copy
  is only appended to while windows hold; a file read again takes a whole snapshot,
  which starts over), and its ``messages``: an alog's newlines, counted likewise; an
  MCAP file's messages, those before its window's start (noted at each snapshot's
  length of the copy, where every later window starts) and the window's own; the topics
  an MCAP file left unread, every piece's; the mission id, origin, chem, source and the
  rest: the last whole snapshot's, which every window keeps (:mod:`cptlogs.watch.live`
  checks them).
- ``ingest``: the profile and each input's notes as the last whole snapshot's (an alog's
  notes depend only on which variables it holds and from which app, and on damage,
  below; an MCAP file being recorded has one note, that it ends without its footer
  after so many bytes and messages, made again for the copy's length and messages);
  each input's rows and span per stream, which count the rows as read, before
  cleaning drops any, are of the readers' row times (``InputReport.times``), stitched
  as the tables are; the notes on the merge are the streams' overlap
  (:func:`~cptlogs.ingest.pipeline.span_notes`) of the stitched tables.

Cleaning's own counts (rows dropped, duplicates, values nulled) are in no mission, only
in an ingest's result.  What cannot be reproduced falls back to the ingest of the whole
copies (:meth:`SoFar.mission` gives ``None``): an input that is neither a plain alog nor
an MCAP file being recorded; a damaged input (its malformed lines are counted, and the
first one numbered, over the whole file; an MCAP file with any note but the missing
footer); a time offset; merge notes other than the overlap (disagreeing metadata, an
origin the logs override), which an alog does not give.
"""

import hashlib
import weakref
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from cptlogs.dataset import Mission
from cptlogs.dataset.meta import InputRecord, InputStream, Provenance
from cptlogs.dataset.schema import PROFILE, STREAMS
from cptlogs.ingest import IngestResult
from cptlogs.ingest.mcaploss import unfinished
from cptlogs.ingest.pipeline import span_notes
from cptlogs.ingest.provenance import captured_warnings, new_notes
from cptlogs.timefmt import iso_utc

READ_BYTES = 1 << 20
"""Bytes of a copy hashed at a time."""
FIRST_NS = int(np.iinfo(np.int64).min)
"""Where a whole snapshot's rows start (ns since the epoch): before any."""
TABLES = (*STREAMS, PROFILE)
"""The mission's tables, in the documented order."""


@dataclass(frozen=True)
class Piece:
    """One snapshot's share of the mission so far: its ``mission``'s rows from
    ``from_ns`` (ns since the epoch) on, its readers' row times per input and stream
    (``raw_ns``, ns), each copy's length then (``sizes``, bytes) and, per MCAP copy, the
    messages the whole copy held then (``read``; ``None`` for an alog)."""

    mission: Mission
    raw_ns: tuple[dict[str, np.ndarray], ...]
    from_ns: int
    sizes: tuple[int, ...]
    read: tuple[int | None, ...]
    ignored: tuple[tuple[str, ...], ...]
    """Per copy, the topics its reader left unread (an MCAP file's; ``()`` for an alog)."""


class CopyDigest:
    """The SHA-256 and the newline count of a copy's first bytes, carried on as it
    grows."""

    def __init__(self, path: Path) -> None:
        self.path, self.size, self.lines = path, 0, 0
        self.sha = hashlib.sha256()

    def upto(self, size: int) -> tuple[str, int]:
        """The SHA-256 (hex) and newline count of the copy's first ``size`` bytes (at
        least those already read)."""
        with open(self.path, "rb") as f:
            f.seek(self.size)
            while self.size < size:
                block = f.read(min(READ_BYTES, size - self.size))
                if not block:
                    raise ValueError(f"{self.path} is shorter than {size} bytes")
                self.sha.update(block)
                self.lines += block.count(b"\n")
                self.size += len(block)
        return self.sha.hexdigest(), self.lines


class SoFar:
    """The mission of the whole ``copies`` at the last snapshot (see the module
    docstring); fed every snapshot of the copies."""

    def __init__(self, copies: list[Path]) -> None:
        self.copies = copies
        self.pieces: list[Piece] = []
        self.digests: list[CopyDigest] = []
        self.stitch: tuple[Mission, weakref.ref[Mission], int] | None = None
        """The last stitch: the mission it made, the mission whose rows it kept (not kept
        alive for it) and the time (ns since the epoch) before which it kept them."""
        self.read_at: list[dict[int, int]] = []
        """Per copy, the messages an MCAP copy held at each length a snapshot saw."""

    def reset(self) -> None:
        """Forget the mission (a snapshot that did not ingest)."""
        self.pieces, self.read_at = [], []

    def restart(self, result: IngestResult) -> None:
        """A snapshot of the whole copies: its mission is the mission so far."""
        self.digests = [CopyDigest(c) for c in self.copies]
        self.pieces = []
        sizes = self._sizes()
        if not _kept(result, sizes):
            self.read_at = []
            return
        read = tuple(_messages(result, i) for i in range(len(self.copies)))
        self._note_read(read, sizes)
        self.pieces = [Piece(result.mission, _raw(result), FIRST_NS, sizes, read,
                             _ignored(result))]

    def _note_read(self, read: tuple[int | None, ...], sizes: tuple[int, ...]) -> None:
        """Note the messages each MCAP copy held at its length ``sizes``: a later window
        starts at one of them (the lengths of an earlier snapshot of the same copies,
        kept until a snapshot is not kept)."""
        if len(self.read_at) != len(sizes):
            self.read_at = [{} for _ in sizes]
        for at, n, size in zip(self.read_at, read, sizes, strict=True):
            if n is not None:
                at[size] = n

    def extend(self, result: IngestResult, from_ns: int, offsets: tuple[int, ...]) -> None:
        """A window snapshot whose rows from ``from_ns`` (ns since the epoch) on are the
        whole copies' rows; ``offsets``: where each copy's window started (bytes)."""
        base = self.pieces[0].mission.meta.ingest if self.pieces else None
        record = result.mission.meta.ingest
        windows = tuple(Path(p.file).stat().st_size for p in result.mission.meta.provenance)
        read = self._read(result, offsets)
        if base is None or record is None or read is None or not _kept(result, windows) or (
                record.profile_name, record.profile) != (base.profile_name, base.profile):
            self.pieces, self.read_at = [], []
            return
        sizes = self._sizes()
        self._note_read(read, sizes)
        self.pieces = [p for p in self.pieces if p.from_ns < from_ns]
        self.pieces.append(Piece(result.mission, _raw(result), from_ns, sizes, read,
                                 _ignored(result)))

    def _read(self, result: IngestResult, offsets: tuple[int, ...]
              ) -> tuple[int | None, ...] | None:
        """Per MCAP copy, the messages the whole copy holds: those before its window's
        start (a length an earlier snapshot saw) and the window's own (``None`` when
        that start is not known)."""
        read = []
        if len(self.read_at) != len(offsets):
            return None
        for i, (at, offset) in enumerate(zip(self.read_at, offsets, strict=True)):
            n = _messages(result, i)
            if n is not None and offset not in at:
                return None
            read.append(None if n is None else at[offset] + n)
        return tuple(read)

    def mission(self) -> Mission | None:
        """The mission of the whole copies at the last snapshot (``None``: not kept;
        ingest them)."""
        if not self.pieces:
            return None
        if len(self.pieces) > 1:
            earlier, from_ns = self.pieces[0].mission, self.pieces[1].from_ns
            self.pieces = [self._stitched()]
            self.stitch = (self.pieces[0].mission, weakref.ref(earlier), from_ns)
        return self.pieces[0].mission

    def kept_before(self, earlier: Mission, mission: Mission) -> int | None:
        """The time (ns since the epoch) before which the rows of every table of
        ``mission`` are those of ``earlier`` (both given by :meth:`mission`), or ``None``
        when that is not known (``mission`` is not the last stitch onto ``earlier``)."""
        if self.stitch is None:
            return None
        made, base, from_ns = self.stitch
        return from_ns if made is mission and base() is earlier else None

    def _sizes(self) -> tuple[int, ...]:
        return tuple(c.stat().st_size for c in self.copies)

    def _stitched(self) -> Piece:
        """The pieces made one: the first one's metadata, every piece's rows up to the
        next one's ``from_ns``."""
        pieces, base = self.pieces, self.pieces[0].mission.meta
        until = [p.from_ns for p in pieces[1:]] + [None]
        tables = {name: _rows(name, pieces, until) for name in TABLES}
        raw = tuple({name: times for name in STREAMS
                     if len(times := _times(name, i, pieces, until))}
                    for i in range(len(self.copies)))
        sizes, read = pieces[-1].sizes, pieces[-1].read
        digests = [d.upto(size) for d, size in zip(self.digests, sizes, strict=True)]
        ignored = [tuple(sorted({t for p in pieces for t in p.ignored[i]}))
                   for i in range(len(self.copies))]
        provenance = tuple(replace(p, sha256=sha, messages=lines if n is None else n,
                                   ignored=topics)
                           for p, (sha, lines), n, topics in zip(
                               base.provenance, digests, read, ignored, strict=True))
        record = base.ingest
        if record is None:
            raise ValueError("a kept mission has its ingest record")
        inputs = tuple(_input(i, r, p, size)
                       for i, r, p, size in zip(raw, record.inputs, provenance, sizes,
                                                strict=True))
        mission = Mission.build(base.mission_id, **{s: tables[s] for s in STREAMS},
                                flow_profile=tables[PROFILE], origin=base.origin,
                                chem_info=base.chem, source=base.source, provenance=provenance,
                                attributes=base.attributes, ingest=record)
        record = replace(record, inputs=inputs, notes=merge_notes(mission))
        return Piece(mission.with_meta(ingest=record), raw, FIRST_NS, sizes, read,
                     tuple(ignored))


def _kept(result: IngestResult, sizes: tuple[int, ...]) -> bool:
    """Whether the mission of ``result``, read from files of ``sizes`` (bytes), can be
    carried on (see the module docstring)."""
    meta = result.mission.meta
    record = meta.ingest
    return (record is not None and len(result.inputs) == len(record.inputs)
            == len(meta.provenance) == len(sizes)
            and all(_plain(r.format, p, i, size) for r, p, i, size in zip(
                result.inputs, meta.provenance, record.inputs, sizes, strict=True))
            and all(i.time_offset_s == 0 and PROFILE not in i.streams
                    and all(s.time_offset_s == 0 for s in i.streams.values())
                    for i in record.inputs)
            and record.notes == merge_notes(result.mission))


def _plain(fmt: str, provenance: Provenance, record: InputRecord, size: int) -> bool:
    """Whether an input read whole is one the kept mission follows: an alog read without
    damage, or an MCAP file being recorded whose only note is that it has no footer yet
    (``size``: its length)."""
    if fmt == "alog":
        return provenance.complete
    return fmt == "mcap" and not provenance.complete and record.notes == (
        unfinished(provenance.file, size, provenance.messages),)


def merge_notes(mission: Mission) -> tuple[str, ...]:
    """The notes an ingest makes on the merge of inputs that give nothing else to note:
    the overlap of ``mission``'s streams, and the warnings on it that are logged."""
    spans = {}
    for stream in mission.streams:
        t_ns = mission.column(stream, "time")
        spans[stream] = (int(t_ns[0]), int(t_ns[-1]))
    with captured_warnings() as logged:
        notes = span_notes(spans)
    return (*notes, *new_notes(notes, logged))


def _raw(result: IngestResult) -> tuple[dict[str, np.ndarray], ...]:
    """Per input, the row times its reader gave each stream the mission takes from it."""
    record = result.mission.meta.ingest
    inputs = record.inputs if record is not None else ()
    return tuple({name: report.times[name] for name in i.streams}
                 for report, i in zip(result.inputs, inputs, strict=True))


def _rows(name: str, pieces: list[Piece], until: list[int | None]) -> pd.DataFrame | None:
    """Table ``name`` of the pieces, each piece's rows from its ``from_ns`` on and
    before the next one's (``None``: when no piece has a row)."""
    parts = []
    for piece, end in zip(pieces, until, strict=True):
        mission = piece.mission
        table = mission.flow_profile if name == PROFILE else mission.table_or_none(name)
        if table is None:
            continue
        t_ns = mission.column(name, "time")
        a = int(np.searchsorted(t_ns, piece.from_ns, side="left"))
        b = len(t_ns) if end is None else int(np.searchsorted(t_ns, end, side="left"))
        if b > a:
            parts.append(table.iloc[a:b])
    return pd.concat(parts, ignore_index=True) if parts else None


def _times(name: str, i: int, pieces: list[Piece], until: list[int | None]) -> np.ndarray:
    """The row times input ``i``'s reader gave ``name``, stitched as the tables are."""
    parts = []
    for piece, end in zip(pieces, until, strict=True):
        t_ns = piece.raw_ns[i].get(name)
        if t_ns is not None:
            keep = t_ns >= piece.from_ns
            if end is not None:
                keep &= t_ns < end
            parts.append(t_ns[keep])
    return np.concatenate(parts) if parts else np.zeros(0, dtype=np.int64)


def _input(raw: dict[str, np.ndarray], record: InputRecord, provenance: Provenance,
           size: int) -> InputRecord:
    """The ingest record of one input over the stitched rows: each stream's rows and span
    as read (no time offset: :func:`_kept`), and an MCAP file's note on its end (its
    length ``size`` and the messages read, ``provenance``)."""
    streams = {name: InputStream(rows=len(t_ns), start_utc=iso_utc(int(t_ns.min())),
                                 end_utc=iso_utc(int(t_ns.max())), time_offset_s=0.0)
               for name, t_ns in raw.items()}
    notes = record.notes if record.format == "alog" else (
        unfinished(provenance.file, size, provenance.messages),)
    return replace(record, streams=streams, notes=notes)


def _messages(result: IngestResult, i: int) -> int | None:
    """The messages input ``i`` of ``result`` read (``None``: not an MCAP file)."""
    if result.inputs[i].format != "mcap":
        return None
    return result.mission.meta.provenance[i].messages


def _ignored(result: IngestResult) -> tuple[tuple[str, ...], ...]:
    return tuple(p.ignored for p in result.mission.meta.provenance)
