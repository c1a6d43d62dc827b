"""Windows of MCAP files being recorded: a valid MCAP prefix holding a copy's end.

A window of an MCAP copy from an offset (a top-level record boundary: the copy's length
at an earlier poll, so between whole chunks of a chunked file) is the copy's magic and
header record, then every schema, channel and metadata record that came before the
offset, in file order (those inside chunks written out as plain records), then the
copy's bytes from the offset on.  The MCAP reader (:mod:`cptlogs.ingest.mcap`) reads it
as it reads the whole copy from the offset on: the same channels with the same schemas,
the same ``cpt`` metadata, the same messages.

:class:`McapPreambles` finds those records by reading each part of a copy once, as the
offsets move on; a copy whose records before the offset do not read (damage, a
finished file) has no window.
"""

import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO

from cptlogs.ingest.mcapscan import (
    ATTACHMENT,
    CHANNEL,
    CHUNK,
    HEADER,
    MAGIC,
    MESSAGE,
    MESSAGE_INDEX,
    METADATA,
    RECORD_HEAD,
    SCHEMA,
    Damaged,
    chunk_spans,
    decompress_chunk,
    parse_body,
)
from cptlogs.watch.windowfile import write_from

DEFINITIONS = frozenset({SCHEMA, CHANNEL})
"""The records that define what messages mean, each of an id."""
PASSED = frozenset({HEADER, SCHEMA, CHANNEL, METADATA, CHUNK})
"""The top-level records whose bodies the preamble reads."""
STEPPED = frozenset({MESSAGE, MESSAGE_INDEX, ATTACHMENT})
"""The records of a data section the preamble steps over (and those of opcodes 0x80 and
up, which the specification leaves to users); any other (a data end, a footer, a
summary's record) means the copy is not being recorded: it has no window."""
USER_OPCODES = 0x80


class NoPreamble(Exception):
    """The records before the offset do not read as those of a file being recorded."""


@dataclass
class _Preamble:
    """The preamble records of one copy found so far, and where the search stands."""

    at: int = 0
    records: list[bytes] = field(default_factory=list)
    latest: dict[tuple[int, int], bytes] = field(default_factory=dict)
    """Each definition's (opcode, id): the record last kept."""


class McapPreambles:
    """The preambles of the MCAP copies followed, each kept up to its latest offset."""

    def __init__(self) -> None:
        self.found: dict[Path, _Preamble] = {}

    def reset(self) -> None:
        """Forget every copy (one read again from its start)."""
        self.found.clear()

    def write(self, copy: Path, path: Path, offset: int) -> bool:
        """Write the window of ``copy`` from ``offset`` to ``path`` (False: it has none)."""
        try:
            preamble = self._upto(copy, offset)
        except NoPreamble:
            self.found.pop(copy, None)
            return False
        write_from(copy, path, preamble, offset)
        return True

    def channels(self, copy: Path, offset: int) -> dict[int, tuple[str, str]] | None:
        """Each channel ``copy`` defines before ``offset``: its id's topic and schema name
        (``""`` without a schema), as the MCAP reader pairs them in ``RecordOrder.sources``;
        None when the records before ``offset`` do not read, or a schema id is given
        two names."""
        try:
            self._upto(copy, offset)
        except NoPreamble:
            self.found.pop(copy, None)
            return None
        schemas: dict[int, str] = {}
        channels: dict[int, tuple[str, str]] = {}
        try:
            for record in self.found[copy].records:
                op = record[0]
                if op not in DEFINITIONS:
                    continue
                parsed = parse_body(op, record[RECORD_HEAD.size:])
                if op == SCHEMA and schemas.setdefault(parsed.id, parsed.name) != parsed.name:
                    return None
                if op == CHANNEL:
                    channels[parsed.id] = (parsed.topic, schemas.get(parsed.schema_id, ""))
        except Damaged:
            return None
        return channels

    def _upto(self, copy: Path, offset: int) -> bytes:
        """The magic and the preamble records of ``copy`` before ``offset``."""
        found = self.found.get(copy)
        if found is None or offset < found.at:
            found = self.found[copy] = _Preamble()
        with open(copy, "rb") as f:
            if found.at == 0:
                if f.read(len(MAGIC)) != MAGIC:
                    raise NoPreamble("no MCAP magic")
                found.at = len(MAGIC)
            f.seek(found.at)
            while found.at < offset:
                found.at = _record(f, found, offset)
        if not found.records or found.records[0][0] != HEADER:
            raise NoPreamble("no header record first")
        return MAGIC + b"".join(found.records)


def _record(f: BinaryIO, found: _Preamble, offset: int) -> int:
    """Read the top-level record at ``found.at`` (before ``offset``) into ``found``;
    returns where the next one starts."""
    head = f.read(RECORD_HEAD.size)
    if len(head) < RECORD_HEAD.size:
        raise NoPreamble("cut short")
    op, length = RECORD_HEAD.unpack(head)
    end = found.at + RECORD_HEAD.size + length
    if end > offset:
        raise NoPreamble("a record runs past the window's start")
    if op not in PASSED:
        if op not in STEPPED and op < USER_OPCODES:
            raise NoPreamble(f"record 0x{op:02x} before the window's start")
        f.seek(end)
        return end
    body = f.read(length)
    if op == CHUNK:
        try:
            data = decompress_chunk(body)
        except Damaged as err:
            raise NoPreamble(str(err)) from err
        _definitions(data, found)
    else:
        _keep(head + body, op, found)
    return end


def _definitions(data: bytes, found: _Preamble) -> None:
    """Keep the schema and channel records of a decompressed chunk."""
    try:
        for op, start, end in chunk_spans(data):
            if op in DEFINITIONS:
                _keep(data[start:end], op, found)
    except Damaged as err:
        raise NoPreamble(str(err)) from err


def _keep(record: bytes, op: int, found: _Preamble) -> None:
    """Keep ``record`` (opcode ``op``, with its head) as the MCAP reader takes it: every
    metadata record, the first header, the first channel of each id, and a schema unless
    it repeats the one its id last had (a channel takes the latest schema of its id)."""
    if op == HEADER:
        if found.records:
            raise NoPreamble("a second header record")
    elif op in DEFINITIONS:
        if len(record) < RECORD_HEAD.size + 2:
            raise NoPreamble("a definition without an id")
        key = (op, struct.unpack_from("<H", record, RECORD_HEAD.size)[0])
        last = found.latest.get(key)
        if last is not None and (op == CHANNEL or last == record):
            return
        found.latest[key] = record
    found.records.append(record)

