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
channels of the same schemas; a CSV folder: the same columns of the same types), which
are what the rows are made of.
The stitching is lazy: windows are only noted until a view asks for the mission.
:meth:`SoFar.kept_before` tells a view which rows of the mission it is given are those
of the one it was given before (the rows before the first window's ``from_ns``, the
same rows), so that it need not compare them.

The metadata is what ``ingest`` of the whole copies gives, made as follows:

- ``t0`` and each stream's rows, span and median rate (``streams``): of the stitched
  tables (:meth:`~cptlogs.dataset.mission.Mission.build`, as the ingest builds them).
- ``provenance``: each file's SHA-256 (a copy, or a file of a CSV folder's copy), carried
  on over the bytes it gained (a copy is only appended to while windows hold; a file
  read again takes a whole snapshot, which starts over), and its ``messages``: an
  alog's newlines, counted likewise; an MCAP file's messages and a CSV file's rows,
  those before its window's start (noted at each snapshot's length of the file, where
  every later window starts) and the window's own (none for a CSV file the window left
  out: it gained none); the topics an MCAP file left unread, every piece's; the mission
  id, origin, chem, source and the rest: the last whole snapshot's, which every window
  keeps (:mod:`cptlogs.watch.live` checks them).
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
copies (:meth:`SoFar.mission` gives ``None``): an input that is neither a plain alog, a
CSV folder nor an MCAP file being recorded (a PD0 file, whose notes count the whole
file, a single CSV file); a damaged input (its malformed lines are counted, and the
first one numbered, over the whole file; an MCAP file with any note but the missing
footer); a time offset; merge notes other than the overlap (disagreeing metadata, an
origin the logs override), which these inputs do not give.

With ``rows_only`` (every view draws the rows alone: the live Foxglove server) the kept
mission is the whole copies' tables and the log's own metadata (id, origin, chem,
source, attributes: the last whole snapshot's, which every window keeps); a stitched one
has no provenance and no ingest record.  It then follows every input that windows read,
a PD0 file too, and a window read with the clock correction pinned.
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
from cptlogs.watch.window import Checkpoint

READ_BYTES = 1 << 20
"""Bytes of a copy hashed at a time."""
FIRST_NS = int(np.iinfo(np.int64).min)
"""Where a whole snapshot's rows start (ns since the epoch): before any."""
TABLES = (*STREAMS, PROFILE)
"""The mission's tables, in the documented order."""


Key = tuple[int, str]
"""A file the mission's provenance names: its input's index and, in a CSV folder, its
name (``""`` for an input that is one file)."""


@dataclass(frozen=True)
class Piece:
    """One snapshot's share of the mission so far: its ``mission``'s rows from
    ``from_ns`` (ns since the epoch) on, its readers' row times per input and stream
    (``raw_ns``, ns), and per file of the provenance its length then (``sizes``, bytes),
    the records the whole file held then (``read``: an MCAP file's messages, a CSV
    file's rows; ``None`` for an alog, whose lines are counted) and the topics its
    reader left unread (``ignored``)."""

    mission: Mission
    raw_ns: tuple[dict[str, np.ndarray], ...]
    from_ns: int
    sizes: dict[Key, int]
    read: dict[Key, int | None]
    ignored: dict[Key, tuple[str, ...]]

    @classmethod
    def rows(cls, mission: Mission, from_ns: int) -> "Piece":
        """A piece of a mission kept for its rows alone (``SoFar.rows_only``): nothing
        of its files."""
        return cls(mission, (), from_ns, {}, {}, {})


class CopyDigest:
    """The SHA-256 and the newline count of a file's first bytes, carried on as it
    grows."""

    def __init__(self, path: Path) -> None:
        self.path, self.size, self.lines = path, 0, 0
        self.sha = hashlib.sha256()

    def upto(self, size: int) -> tuple[str, int]:
        """The SHA-256 (hex) and newline count of the file's first ``size`` bytes (at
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

    def __init__(self, copies: list[Path], rows_only: bool = False) -> None:
        self.copies, self.rows_only = copies, rows_only
        self.pieces: list[Piece] = []
        self.keys: list[Key] = []
        """The files of the last whole snapshot's provenance, in its order."""
        self.formats: list[str] = []
        """Their formats."""
        self.digests: dict[Key, CopyDigest] = {}
        self.stitch: tuple[Mission, weakref.ref[Mission], int] | None = None
        """The last stitch: the mission it made, the mission whose rows it kept (not kept
        alive for it) and the time (ns since the epoch) before which it kept them."""
        self.read_at: dict[Key, dict[int, int]] = {}
        """Per MCAP or CSV file, the records it held at each length a snapshot saw."""

    def reset(self) -> None:
        """Forget the mission (a snapshot that did not ingest)."""
        self.pieces, self.read_at = [], {}

    def restart(self, result: IngestResult) -> None:
        """A snapshot of the whole copies: its mission is the mission so far."""
        self.pieces = []
        if self.rows_only:
            self.pieces = [Piece.rows(result.mission, FIRST_NS)]
            return
        keys = _keys(result)
        sizes = self._sizes(keys or [])
        if keys is None or not _kept(result, keys, sizes):
            self.read_at = {}
            return
        self.keys = keys
        self.formats = [p.format for p in result.mission.meta.provenance]
        self.digests = {k: CopyDigest(self._path(k)) for k in keys}
        read = {k: _count(p) for k, p in zip(keys, result.mission.meta.provenance,
                                             strict=True)}
        self._note_read(read, sizes)
        self.pieces = [Piece(result.mission, _raw(result), FIRST_NS, sizes, read,
                             _ignored(result, keys))]

    def extend(self, result: IngestResult, from_ns: int, start: Checkpoint | None) -> None:
        """A window snapshot whose rows from ``from_ns`` (ns since the epoch) on are the
        whole copies' rows; ``start``: where each copy's window started."""
        if self.rows_only:
            self._append(Piece.rows(result.mission, from_ns))
            return
        base = self.pieces[0].mission.meta.ingest if self.pieces else None
        record = result.mission.meta.ingest
        keys = _keys(result)
        sizes = self._sizes(self.keys)
        read = None if keys is None or start is None else self._read(result, keys, start,
                                                                      sizes)
        windows = {k: Path(p.file).stat().st_size
                   for k, p in zip(keys or [], result.mission.meta.provenance, strict=True)}
        if base is None or record is None or keys is None or read is None or not _kept(
                result, keys, windows) or (record.profile_name, record.profile) != (
                base.profile_name, base.profile):
            self.pieces, self.read_at = [], {}
            return
        self._note_read(read, sizes)
        ignored = {**{k: () for k in self.keys}, **_ignored(result, keys)}
        self._append(Piece(result.mission, _raw(result), from_ns, sizes, read, ignored))

    def _append(self, piece: Piece) -> None:
        """Add a window's piece: the rows from its ``from_ns`` on replace the pieces'."""
        if self.pieces:
            self.pieces = [p for p in self.pieces if p.from_ns < piece.from_ns]
            self.pieces.append(piece)

    def _read(self, result: IngestResult, keys: list[Key], start: Checkpoint,
              sizes: dict[Key, int]) -> dict[Key, int | None] | None:
        """Per file of the whole snapshot, the records the whole file holds: those before
        its window's start (a length an earlier snapshot saw, or none from the file's
        start) and the window's own, none for a CSV file the window left out (it gained
        none since); ``None`` when a window's start is not known, or the window names a
        file the snapshot did not."""
        window = dict(zip(keys, result.mission.meta.provenance, strict=True))
        if not set(window) <= set(self.keys):
            return None
        read: dict[Key, int | None] = {}
        for key, fmt in zip(self.keys, self.formats, strict=True):
            at, offset = self.read_at.get(key), _offset(start, key)
            provenance = window.get(key)
            if fmt == "alog":
                read[key] = None
                continue
            before = 0 if offset == 0 else None if at is None else at.get(offset)
            if before is None or (provenance is None and offset != sizes[key]):
                return None
            read[key] = before + (0 if provenance is None else provenance.messages)
        return read

    def _note_read(self, read: dict[Key, int | None], sizes: dict[Key, int]) -> None:
        """Note the records each MCAP or CSV file held at its length ``sizes``: a later
        window starts at one of them (the lengths of an earlier snapshot of the same
        copies, kept until a snapshot is not kept)."""
        for key, n in read.items():
            if n is not None:
                self.read_at.setdefault(key, {})[sizes[key]] = n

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

    def _path(self, key: Key) -> Path:
        copy = self.copies[key[0]]
        return copy / key[1] if key[1] else copy

    def _sizes(self, keys: list[Key]) -> dict[Key, int]:
        return {k: self._path(k).stat().st_size for k in keys}

    def _stitched(self) -> Piece:
        """The pieces made one: the first one's metadata, every piece's rows up to the
        next one's ``from_ns``."""
        pieces, base = self.pieces, self.pieces[0].mission.meta
        until = [p.from_ns for p in pieces[1:]] + [None]
        tables = {name: _rows(name, pieces, until) for name in TABLES}
        if self.rows_only:
            mission = Mission.build(base.mission_id, **{s: tables[s] for s in STREAMS},
                                    flow_profile=tables[PROFILE], origin=base.origin,
                                    chem_info=base.chem, source=base.source,
                                    provenance=(), attributes=base.attributes, ingest=None)
            return Piece.rows(mission, FIRST_NS)
        raw = tuple({name: times for name in STREAMS
                     if len(times := _times(name, i, pieces, until))}
                    for i in range(len(self.copies)))
        last = pieces[-1]
        ignored = {k: tuple(sorted({t for p in pieces for t in p.ignored.get(k, ())}))
                   for k in self.keys}
        provenance = []
        for key, p in zip(self.keys, base.provenance, strict=True):
            sha, lines = self.digests[key].upto(last.sizes[key])
            n = last.read[key]
            provenance.append(replace(p, sha256=sha, messages=lines if n is None else n,
                                      ignored=ignored[key]))
        record = base.ingest
        if record is None:
            raise ValueError("a kept mission has its ingest record")
        inputs = tuple(_input(times, r, [(p, last.sizes[k]) for k, p in zip(
                           self.keys, provenance, strict=True) if k[0] == index])
                       for index, (times, r) in enumerate(zip(raw, record.inputs,
                                                              strict=True)))
        mission = Mission.build(base.mission_id, **{s: tables[s] for s in STREAMS},
                                flow_profile=tables[PROFILE], origin=base.origin,
                                chem_info=base.chem, source=base.source,
                                provenance=tuple(provenance), attributes=base.attributes,
                                ingest=record)
        record = replace(record, inputs=inputs, notes=merge_notes(mission))
        return Piece(mission.with_meta(ingest=record), raw, FIRST_NS, last.sizes, last.read,
                     ignored)


def _keys(result: IngestResult) -> list[Key] | None:
    """The file of each entry of ``result``'s provenance: the input that is that file, or
    the CSV folder that holds it (``None``: an entry of neither, or one named twice)."""
    record = result.mission.meta.ingest
    if record is None:
        return None
    keys: list[Key] = []
    for p in result.mission.meta.provenance:
        file = Path(p.file)
        found = [(i, "") for i, r in enumerate(record.inputs) if Path(r.path) == file] or [
            (i, file.name) for i, r in enumerate(record.inputs)
            if r.format == "csv" and Path(r.path) == file.parent]
        if len(found) != 1 or found[0] in keys:
            return None
        keys.append(found[0])
    return keys


def _offset(start: Checkpoint, key: Key) -> int:
    """Where the window of ``key``'s file started (bytes)."""
    i, name = key
    files = start.files[i] if start.files else None
    return start.sizes[i] if files is None else dict(files.sizes).get(name, -1)


def _kept(result: IngestResult, keys: list[Key], sizes: dict[Key, int]) -> bool:
    """Whether the mission of ``result``, whose provenance names the files ``keys`` of
    ``sizes`` (bytes), can be carried on (see the module docstring)."""
    meta = result.mission.meta
    record = meta.ingest
    return (record is not None and len(result.inputs) == len(record.inputs)
            and {k[0] for k in keys} == set(range(len(record.inputs)))
            and all(_plain(r.format, [(p, sizes[k]) for k, p in zip(
                keys, meta.provenance, strict=True) if k[0] == n], i)
                    for n, (r, i) in enumerate(zip(result.inputs, record.inputs,
                                                   strict=True)))
            and all(i.time_offset_s == 0 and PROFILE not in i.streams
                    and all(s.time_offset_s == 0 for s in i.streams.values())
                    for i in record.inputs)
            and record.notes == merge_notes(result.mission))


def _plain(fmt: str, files: list[tuple[Provenance, int]], record: InputRecord) -> bool:
    """Whether an input read whole (its ``files``: each one's provenance and length) is
    one the kept mission follows: an alog or a CSV folder read without damage, or an
    MCAP file being recorded whose only note is that it has no footer yet."""
    if fmt in ("alog", "csv"):
        return all(p.complete for p, _ in files) and (fmt == "alog" or not record.notes)
    return fmt == "mcap" and len(files) == 1 and not files[0][0].complete and (
        record.notes == _notes_of(record, files))


def _notes_of(record: InputRecord, files: list[tuple[Provenance, int]]) -> tuple[str, ...]:
    """The notes of an input over the stitched rows: an MCAP file's note on its end (its
    length and the messages read) made again; an alog's or a CSV folder's as they were."""
    if record.format != "mcap":
        return record.notes
    (provenance, size), = files
    return (unfinished(provenance.file, size, provenance.messages),)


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


def _input(raw: dict[str, np.ndarray], record: InputRecord,
           files: list[tuple[Provenance, int]]) -> InputRecord:
    """The ingest record of one input over the stitched rows: each stream's rows and span
    as read (no time offset: :func:`_kept`), and its notes (:func:`_notes_of`)."""
    streams = {name: InputStream(rows=len(t_ns), start_utc=iso_utc(int(t_ns.min())),
                                 end_utc=iso_utc(int(t_ns.max())), time_offset_s=0.0)
               for name, t_ns in raw.items()}
    return replace(record, streams=streams, notes=_notes_of(record, files))


def _count(provenance: Provenance) -> int | None:
    """The records a file of ``result`` held: an MCAP file's messages, a CSV file's rows
    (``None``: an alog's, whose lines are counted)."""
    return None if provenance.format == "alog" else provenance.messages


def _ignored(result: IngestResult, keys: list[Key]) -> dict[Key, tuple[str, ...]]:
    return {k: p.ignored for k, p in zip(keys, result.mission.meta.provenance, strict=True)}
