"""The records of an MCAP file, read through damage (MCAP format specification, version 0).

:class:`RecordScanner` walks the data section record by record.  Chunks are
decompressed with a bounded output (at most the size they declare, itself at most
:data:`MAX_CHUNK_BYTES`) and checked against their CRC.  A record that does not
parse -- unknown opcode, a length the file cannot hold, fields that disagree with
the length, a CRC mismatch, a decompression error, a file cut short -- is
*damage*: the scanner notes its byte range, searches forward for the next
plausible record (a known opcode, a length that fits, a body that parses, a CRC
that matches and, for records without a CRC, a plausible record after it) and
goes on from there.  A record whose opcode is damaged but whose body is a chunk
with a matching CRC is read as that chunk.

:func:`read_summary` reads the summary section (schemas, channels, statistics,
metadata index) when the footer's CRC proves it: where the footer points, or
after the last DataEnd record when damage earlier in the file moved it.

:meth:`RecordScanner.records` yields messages as plain tuples ``(channel_id,
sequence, log_time, publish_time, data)``; schemas, channels and metadata as
``mcap.records`` objects.  :meth:`RecordScanner.messages` is the same stream with
each message as a :data:`RawMessage` tuple ``(channel, sequence, log_time,
publish_time, data)`` carrying its channel record (and so its topic): the records
the MCAP reader ingests.

A file is read *complete* only when it ends with its footer record and closing
magic (``ends_with_footer`` of :class:`RecordScanner`): a file without them is cut
short, or still being written, even when it ends on a record boundary.
"""

import io
import struct
import zlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import lz4.frame
import numpy as np
import zstandard
from mcap.records import Channel, Metadata, Schema, Statistics

MAGIC = b"\x89MCAP0\r\n"
MAX_CHUNK_BYTES = 256 * 2**20
"""The largest uncompressed chunk read, in bytes; a chunk declaring more is damage
(this bounds the memory a small "zstd bomb" can take)."""
MAX_SUMMARY_BYTES = 256 * 2**20
"""The largest summary section read, in bytes; a larger one is ignored."""
SCAN_BLOCK_BYTES = 1 << 20
"""Bytes searched at a time for the next plausible record after damage."""
SUMMARY_SEARCH_BYTES = 16 * 2**20
"""How far before the footer a summary moved by damage is looked for, in bytes."""
METADATA_SEARCH_BYTES = 16 * 2**20
"""How far from its indexed offset a metadata record moved by damage is looked for, in bytes."""

(HEADER, FOOTER, SCHEMA, CHANNEL, MESSAGE, CHUNK, MESSAGE_INDEX, CHUNK_INDEX, ATTACHMENT,
 ATTACHMENT_INDEX, STATISTICS, METADATA, METADATA_INDEX, SUMMARY_OFFSET, DATA_END) = range(1, 16)
_KNOWN = np.zeros(256, dtype=bool)
_KNOWN[HEADER:DATA_END + 1] = True

RECORD_HEAD = struct.Struct("<BQ")
"""A record's opcode (uint8) and body length (uint64 little-endian)."""
MESSAGE_HEAD = struct.Struct("<HIQQ")
"""A message record's channel id (uint16), sequence (uint32), log and publish times
(uint64 ns), before its data."""
_U16, _U32, _U64 = struct.Struct("<H"), struct.Struct("<I"), struct.Struct("<Q")
_FOOTER_BYTES = 9 + 20
_DATA_END_HEAD = RECORD_HEAD.pack(DATA_END, 4)

MessageTuple = tuple[int, int, int, int, bytes]
"""``(channel_id, sequence, log_time, publish_time, data)`` of a message record."""
Record = Schema | Channel | Metadata | MessageTuple


RawMessage = tuple[Channel, int, int, int, bytes]
"""``(channel, sequence, log_time, publish_time, data)`` of a message record, with its
channel record (``channel.topic`` is its topic; times in ns since the epoch).  A plain
tuple, like :data:`MessageTuple`: a named tuple per message makes the scan half again
as slow."""


class Damaged(Exception):
    """A record that does not parse (the reason is the message)."""


@dataclass(frozen=True)
class Damage:
    """A byte range ``[start, end)`` of the file that could not be read, and why."""

    start: int
    end: int
    reason: str


@dataclass
class Summary:
    """What an intact summary section says about the file."""

    start: int
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    statistics: Statistics | None = None
    metadata_index: dict[str, list[tuple[int, int]]] = field(default_factory=dict)
    """Per metadata name, the ``(offset, length)`` of its records (length with the 9-byte
    opcode and length prefix)."""


class _Cursor:
    """Fields read in order from ``buf[pos:end]``; running past ``end`` is damage."""

    def __init__(self, buf: bytes, pos: int = 0, end: int | None = None) -> None:
        self.buf, self.pos = buf, pos
        self.end = len(buf) if end is None else end

    def take(self, n: int) -> bytes:
        if n > self.end - self.pos:
            raise Damaged("fields run past the record's length")
        self.pos += n
        return self.buf[self.pos - n:self.pos]

    def u16(self) -> int:
        return _U16.unpack(self.take(2))[0]

    def u32(self) -> int:
        return _U32.unpack(self.take(4))[0]

    def u64(self) -> int:
        return _U64.unpack(self.take(8))[0]

    def text(self) -> str:
        try:
            return self.take(self.u32()).decode()
        except UnicodeDecodeError as err:
            raise Damaged(f"text field is not UTF-8 ({err.reason})") from err

    def text_map(self) -> dict[str, str]:
        inner = self.section()
        out = {}
        while inner.pos < inner.end:
            key = inner.text()
            out[key] = inner.text()
        return out

    def section(self) -> "_Cursor":
        """A cursor over the next u32-length-prefixed field."""
        length = self.u32()
        self.take(length)
        return _Cursor(self.buf, self.pos - length, self.pos)

    def done(self) -> None:
        if self.pos != self.end:
            raise Damaged("record length disagrees with its fields")


def _schema(c: _Cursor) -> Schema:
    sid, name, encoding = c.u16(), c.text(), c.text()
    return Schema(id=sid, name=name, encoding=encoding, data=c.take(c.u32()))


def _channel(c: _Cursor) -> Channel:
    cid, schema_id, topic, encoding = c.u16(), c.u16(), c.text(), c.text()
    return Channel(id=cid, schema_id=schema_id, topic=topic, message_encoding=encoding,
                   metadata=c.text_map())


def _metadata(c: _Cursor) -> Metadata:
    return Metadata(name=c.text(), metadata=c.text_map())


def _statistics(c: _Cursor) -> Statistics:
    fields = dict(message_count=c.u64(), schema_count=c.u16(), channel_count=c.u32(),
                  attachment_count=c.u32(), metadata_count=c.u32(), chunk_count=c.u32(),
                  message_start_time=c.u64(), message_end_time=c.u64())
    counts = c.section()
    per_channel = {}
    while counts.pos < counts.end:
        cid = counts.u16()
        per_channel[cid] = counts.u64()
    return Statistics(channel_message_counts=per_channel, **fields)


def _skip_fields(*kinds: str):
    """A parser that checks a record's fixed layout (``u16``, ``u32``, ``u64``, ``text``)."""
    def parse(c: _Cursor) -> None:
        for kind in kinds:
            getattr(c, kind)()
    return parse


def _message_index(c: _Cursor) -> None:
    c.u16()
    entries = c.u32()
    if entries % 16:
        raise Damaged("message index length is not a whole number of entries")
    c.take(entries)


_PARSERS = {
    HEADER: _skip_fields("text", "text"),
    FOOTER: _skip_fields("u64", "u64", "u32"),
    SCHEMA: _schema,
    CHANNEL: _channel,
    MESSAGE_INDEX: _message_index,
    STATISTICS: _statistics,
    METADATA: _metadata,
    METADATA_INDEX: _skip_fields("u64", "u64", "text"),
    SUMMARY_OFFSET: _skip_fields("u16", "u64", "u64"),
    DATA_END: _Cursor.u32,
}
_OPAQUE = {CHUNK_INDEX, ATTACHMENT, ATTACHMENT_INDEX}
"""Records skipped by their length without a look inside."""
_INDEXES = {MESSAGE_INDEX, CHUNK_INDEX, ATTACHMENT_INDEX, METADATA_INDEX, SUMMARY_OFFSET}
"""Records that only index others: nothing checks their bodies, no data is lost with them."""


def parse_body(op: int, body: bytes) -> Any:
    """The body of a record of opcode ``op`` (one with fields of its own: not a message,
    a chunk or one skipped by its length) parsed: a :class:`Schema`, :class:`Channel` or
    :class:`Metadata`, ``None`` for the others; :class:`Damaged` when its fields do not
    fill its length."""
    c = _Cursor(body)
    record = _PARSERS[op](c)
    c.done()
    return record


_ZSTD = zstandard.ZstdDecompressor()


def decompress_chunk(body: bytes) -> bytes:
    """The records of a chunk record's body: decompressed, size- and CRC-checked."""
    c = _Cursor(body)
    c.take(16)
    size, crc, compression = c.u64(), c.u32(), c.text()
    data = c.take(c.u64())
    c.done()
    if size > MAX_CHUNK_BYTES:
        raise Damaged(f"chunk declares {size} bytes uncompressed, over the limit of "
                      f"{MAX_CHUNK_BYTES} bytes")
    try:
        if compression == "zstd":
            declared = zstandard.frame_content_size(data)
            if declared > size:
                raise Damaged(f"zstd frame declares {declared} bytes, the chunk {size}")
            data = _ZSTD.decompress(data, max_output_size=size)
        elif compression == "lz4":
            data = lz4.frame.LZ4FrameDecompressor().decompress(data, max_length=size)
        elif compression:
            raise Damaged(f"unknown chunk compression {compression[:20]!r}")
    except (zstandard.ZstdError, RuntimeError) as err:
        raise Damaged(f"{compression} data does not decompress ({err})") from err
    if len(data) != size:
        raise Damaged(f"chunk decompresses to {len(data)} bytes, not the {size} it declares")
    if crc and zlib.crc32(data) != crc:
        raise Damaged("chunk CRC mismatch")
    return data


def chunk_spans(data: bytes) -> Iterator[tuple[int, int, int]]:
    """Each record of a decompressed chunk: its opcode, and where it starts and ends
    (its head included), in order.

    Raises :class:`Damaged` at the first record that runs past the chunk's end
    (after yielding the ones before it).
    """
    pos, n = 0, len(data)
    head = RECORD_HEAD.unpack_from
    while pos < n:
        if n - pos < RECORD_HEAD.size:
            raise Damaged("chunk ends inside a record header")
        op, length = head(data, pos)
        end = pos + RECORD_HEAD.size + length
        if end > n:
            raise Damaged(f"record of {length} bytes runs past the end of its chunk")
        yield op, pos, end
        pos = end


def chunk_records(data: bytes) -> Iterator[Record]:
    """The schemas, channels and messages of a decompressed chunk, in order.

    Raises :class:`Damaged` at the first record that does not parse (after
    yielding the ones before it).
    """
    message, body = MESSAGE_HEAD.unpack_from, RECORD_HEAD.size
    for op, pos, end in chunk_spans(data):
        if op == MESSAGE:
            if end - pos - body < MESSAGE_HEAD.size:
                raise Damaged("message record shorter than its header")
            channel_id, sequence, log_time, publish_time = message(data, pos + body)
            yield (channel_id, sequence, log_time, publish_time,
                   data[pos + body + MESSAGE_HEAD.size:end])
        elif op in (SCHEMA, CHANNEL):
            c = _Cursor(data, pos + body, end)
            record = _PARSERS[op](c)
            c.done()
            yield record
        elif op not in _PARSERS and op not in _OPAQUE and op < 0x80:
            raise Damaged(f"unknown opcode 0x{op:02x} inside a chunk")


def read_summary(f: io.BufferedReader, size: int) -> Summary | None:
    """The summary section, when the footer's CRC proves it and it parses.

    The section is where the footer says, or, when damage earlier in the file
    moved it (a span deleted or repeated), right after the last DataEnd record
    within :data:`SUMMARY_SEARCH_BYTES` of the footer.
    """
    tail = _footer(f, size)
    if tail is None:
        return None
    footer_at = size - len(tail)
    start, _, crc = struct.unpack_from("<QQI", tail, 9)
    for candidate in (start, _after_data_end(f, footer_at)):
        summary = _summary_at(f, candidate, footer_at, tail[:25], crc)
        if summary is not None:
            return summary
    return None


def _footer(f: io.BufferedReader, size: int) -> bytes | None:
    """The footer record and closing magic that end the file, else None (cut short)."""
    footer_at = size - len(MAGIC) - _FOOTER_BYTES
    if footer_at < len(MAGIC):
        return None
    f.seek(footer_at)
    tail = f.read(_FOOTER_BYTES + len(MAGIC))
    op, length = RECORD_HEAD.unpack_from(tail)
    if tail[-len(MAGIC):] != MAGIC or op != FOOTER or length != 20:
        return None
    return tail


def _after_data_end(f: io.BufferedReader, footer_at: int) -> int:
    """Where a summary would start after the last DataEnd record before the footer (-1: none)."""
    low = max(len(MAGIC), footer_at - SUMMARY_SEARCH_BYTES)
    f.seek(low)
    at = f.read(footer_at - low).rfind(_DATA_END_HEAD)
    return -1 if at < 0 else low + at + len(_DATA_END_HEAD) + 4


def _summary_at(f: io.BufferedReader, start: int, footer_at: int, footer_head: bytes,
                crc: int) -> Summary | None:
    """The summary section ``[start, footer_at)`` if ``crc`` (when set) proves it and it parses."""
    if not len(MAGIC) <= start <= footer_at or footer_at - start > MAX_SUMMARY_BYTES:
        return None
    f.seek(start)
    section = f.read(footer_at - start)
    if crc and zlib.crc32(footer_head, zlib.crc32(section)) != crc:
        return None
    try:
        return _summary(section, start)
    except Damaged:
        return None


def _summary(section: bytes, start: int) -> Summary:
    summary = Summary(start=start)
    pos = 0
    while pos < len(section):
        if len(section) - pos < 9:
            raise Damaged("summary ends inside a record header")
        op, length = RECORD_HEAD.unpack_from(section, pos)
        c = _Cursor(section, pos + 9, pos + 9 + length)
        if c.end > len(section):
            raise Damaged("summary record runs past the footer")
        if op == SCHEMA:
            schema = _schema(c)
            summary.schemas[schema.id] = schema
        elif op == CHANNEL:
            channel = _channel(c)
            summary.channels[channel.id] = channel
        elif op == STATISTICS:
            summary.statistics = _statistics(c)
        elif op == METADATA_INDEX:
            offset, length, name = c.u64(), c.u64(), c.text()
            summary.metadata_index.setdefault(name, []).append((offset, length))
        else:
            c.pos = c.end
        c.done()
        pos = c.end
    return summary


class RecordScanner:
    """The records of a file's data section, read through damage (see the module docstring).

    ``damage`` lists what could not be read; ``recovered`` the records read
    despite a damaged opcode; ``orphans`` the messages :meth:`messages` dropped
    for want of a channel record.  ``position`` is the byte offset reached.
    ``ends_with_footer`` says whether the file ends with its footer record and
    closing magic; a file without them is cut short, or still being written.
    ``data_crc_mismatch`` says that a scan which found no damage reached a DataEnd
    record whose data section CRC does not match the bytes before it: a record that
    no other check covers (a message of an unchunked file, metadata, an index, a
    length that lands on a record boundary) is damaged.
    """

    def __init__(self, f: io.BufferedReader, size: int, summary: Summary | None) -> None:
        self.f = f
        self.size = size
        self.summary = summary
        self.end = summary.start if summary else size
        self.ends_with_footer = summary is not None or _footer(f, size) is not None
        self.cut_short_at_end = summary is None  # the last record may be cut off
        self.damage: list[Damage] = []
        self.recovered: set[int] = set()
        self.orphans = 0
        self.data_crc_mismatch = False
        self.position = 0
        self._crc, self._crc_at = zlib.crc32(MAGIC), len(MAGIC)
        """The CRC of the bytes ``[0, _crc_at)``, read in order without damage."""
        self._known_channels = set(summary.channels) if summary else set()

    def messages(self) -> Iterator[Schema | Channel | Metadata | RawMessage]:
        """:meth:`records` with each message as a :data:`RawMessage`, in file order.

        A channel is the first record of its id.  A message whose channel record
        was lost to damage takes the summary's copy, yielded (with its schema, when
        that was lost too) just before the message, as if read there; a message of
        a channel declared nowhere is counted in ``orphans`` and dropped.
        """
        channels: dict[int, Channel] = {}
        schemas: set[int] = set()
        for record in self.records():
            if isinstance(record, tuple):
                channel = channels.get(record[0])
                if channel is None:
                    yield from self._summary_channel(record[0], channels, schemas)
                    channel = channels.get(record[0])
                    if channel is None:
                        self.orphans += 1
                        continue
                yield (channel, *record[1:])
                continue
            if type(record) is Channel:
                channels.setdefault(record.id, record)
            elif type(record) is Schema:
                schemas.add(record.id)
            yield record

    def _summary_channel(self, channel_id: int, channels: dict[int, Channel], schemas: set[int]
                         ) -> Iterator[Schema | Channel]:
        """The summary's channel ``channel_id`` (after its schema, if not read), if it has one."""
        if self.summary is None:
            return
        channel = self.summary.channels.get(channel_id)
        if channel is None:
            return
        schema = self.summary.schemas.get(channel.schema_id)
        if channel.schema_id not in schemas and schema is not None:
            schemas.add(schema.id)
            yield schema
        channels[channel_id] = channel
        yield channel

    def records(self) -> Iterator[Record]:
        """Schemas, channels, metadata and message tuples in file order.

        Damage right after an index record (whose body nothing checks) may be that
        record's own length, damaged, running into what follows: the search for the
        next record then starts inside it, so the records it swallowed are found.
        """
        pos, index_at = len(MAGIC), None
        while pos < self.end:
            try:
                op, body, nxt = self._read(pos)
            except Damaged as err:
                start = pos if index_at is None else index_at
                nxt = self._resync(start + 1)
                self.damage.append(Damage(start, nxt, str(err)))
                pos = self.position = nxt
                index_at = None
                continue
            index_at = pos if op in _INDEXES else None
            if op == CHUNK:
                yield from self._chunk(body, pos, nxt)
            elif op == DATA_END:
                self._check_data_crc(pos, body)
                break
            elif op == FOOTER:
                break
            elif body is not None:
                yield body
            pos = self.position = nxt

    def _check_data_crc(self, pos: int, crc: int) -> None:
        """Compare the DataEnd record's CRC (0: none) with the bytes read before ``pos``."""
        if (crc and self._crc_at == pos and not self.damage and not self.recovered
                and crc != self._crc):
            self.data_crc_mismatch = True

    def _chunk(self, data: bytes, pos: int, nxt: int) -> Iterator[Record]:
        try:
            for record in chunk_records(data):
                if type(record) is Channel:
                    self._known_channels.add(record.id)
                yield record
        except Damaged as err:
            self.damage.append(Damage(pos, nxt, f"inside the chunk: {err}"))

    def _read(self, pos: int) -> tuple[int, Any, int]:
        """The record at ``pos``: opcode, parsed body (a chunk's data), next position."""
        if self.f.tell() != pos:
            self.f.seek(pos)
        head = self.f.read(9)
        if len(head) < 9:
            raise Damaged("file cut short inside a record header")
        op, length = RECORD_HEAD.unpack(head)
        if length > self.end - pos - 9:
            raise Damaged(f"record length {length} runs past the end of the data "
                          "(file cut short or length damaged)")
        body = self.f.read(length)
        nxt = pos + 9 + length
        if pos == self._crc_at and op != DATA_END:
            self._crc, self._crc_at = zlib.crc32(body, zlib.crc32(head, self._crc)), nxt
        if not _KNOWN[op]:
            return self._as_chunk(pos, body, nxt, Damaged(f"unknown opcode 0x{op:02x}"))
        if op == MESSAGE:
            if length < MESSAGE_HEAD.size:
                raise Damaged("message record shorter than its header")
            channel_id, sequence, log_time, publish_time = MESSAGE_HEAD.unpack_from(body)
            record = (channel_id, sequence, log_time, publish_time, body[MESSAGE_HEAD.size:])
            if self._known_channels and channel_id not in self._known_channels:
                raise Damaged(f"message on unknown channel {channel_id}")
        elif op == CHUNK:
            return op, decompress_chunk(body), nxt
        elif op in _OPAQUE:
            record = None
        else:
            try:
                record = parse_body(op, body)
            except Damaged as err:
                return self._as_chunk(pos, body, nxt, err)
            if op == CHANNEL:
                self._known_channels.add(record.id)
        if not self._followed_by_record(nxt):
            raise Damaged("record not followed by a plausible record")
        return op, record, nxt

    def _as_chunk(self, pos: int, body: bytes, nxt: int, err: Damaged
                  ) -> tuple[int, bytes, int]:
        """A record with a damaged opcode read as a chunk when its CRC proves it, else ``err``."""
        if len(body) < 28 or not _U32.unpack_from(body, 24)[0]:
            raise err
        try:
            data = decompress_chunk(body)
        except Damaged:
            raise err from None
        self.recovered.add(pos)
        return CHUNK, data, nxt

    def _followed_by_record(self, pos: int) -> bool:
        """Whether a record could start at ``pos``: its length fits, or its opcode is
        known (a record with a damaged length is then itself the damage).  In a file
        without summary the last record may be cut off inside its header."""
        if pos == self.end:
            return True
        head = self.f.read(9)
        self.f.seek(pos)
        if len(head) < 9:
            return self.cut_short_at_end
        op, length = RECORD_HEAD.unpack(head)
        return bool(_KNOWN[op]) or length <= self.end - pos - 9

    def find_metadata(self, name: str, offset: int, length: int) -> Metadata | None:
        """The metadata record ``name`` that the summary indexes at ``offset`` (``length``
        bytes), searched within :data:`METADATA_SEARCH_BYTES` of it: damage before it
        (a span deleted or repeated) moves it, and resynchronising can step over it."""
        head = (RECORD_HEAD.pack(METADATA, length - 9) + _U32.pack(len(name.encode()))
                + name.encode())
        low = max(len(MAGIC), offset - METADATA_SEARCH_BYTES)
        self.f.seek(low)
        window = self.f.read(min(self.end, offset + METADATA_SEARCH_BYTES) - low)
        at = window.find(head)
        while at >= 0 and at + length <= len(window):
            c = _Cursor(window, at + 9, at + length)
            try:
                record = _metadata(c)
                c.done()
                return record
            except Damaged:
                at = window.find(head, at + 1)
        return None

    def _resync(self, start: int) -> int:
        """The position of the next record after ``start`` that reads, else the end."""
        block = start
        while block < self.end:
            self.f.seek(block)
            buf = np.frombuffer(self.f.read(min(SCAN_BLOCK_BYTES + 8, self.end - block)),
                                dtype=np.uint8)
            for offset in _candidates(buf, self.end - block):
                try:
                    self._read(block + int(offset))
                except Damaged:
                    continue
                return block + int(offset)
            block += SCAN_BLOCK_BYTES
        return self.end


def _candidates(buf: np.ndarray, room: int) -> np.ndarray:
    """Offsets in ``buf`` holding a known opcode and a length that fits in ``room`` bytes."""
    starts = np.flatnonzero(_KNOWN[buf[:max(len(buf) - 8, 0)]])
    if not len(starts):
        return starts
    length = np.zeros(len(starts), dtype=np.uint64)
    for k in range(8):
        length |= buf[starts + 1 + k].astype(np.uint64) << np.uint64(8 * k)
    remaining = room - 9 - starts
    fits = (remaining >= 0) & (length <= np.maximum(remaining, 0).astype(np.uint64))
    return starts[fits & (starts < SCAN_BLOCK_BYTES)]
