"""An independent walk over an MCAP file's records, to count what a mutation leaves intact.

It follows the MCAP specification directly (opcode, u64 length, body;
chunks decompressed with ``zstandard``/``lz4``) and does not use the ``mcap``
package that cptlogs reads with, so the counts are a fact about the file.
"""

import struct
from dataclasses import dataclass

import lz4.frame
import zstandard

from fuzzkit.mutate import Mutation

MAGIC_LEN = 8
OP_HEADER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK, OP_METADATA = 1, 3, 4, 5, 6, 12


@dataclass(frozen=True)
class Record:
    """One top-level record: opcode and byte range ``[start, end)`` in the file."""

    op: int
    start: int
    end: int


@dataclass(frozen=True)
class McapLayout:
    """The file's records, its channels' topics and each chunk's messages."""

    records: tuple[Record, ...]
    topics: dict[int, str]
    channel_records: dict[int, tuple[Record, ...]]
    chunk_messages: dict[int, tuple[tuple[int, int], ...]]
    """chunk start offset -> (channel id, log_time ns) of its messages."""

    def intact_times(self, mutation: Mutation) -> dict[str, set[int]]:
        """log_time of every message, per topic, whose chunk and channel record survive."""
        known = {cid for cid, recs in self.channel_records.items()
                 if any(mutation.intact(r.start, r.end) for r in recs)}
        times: dict[str, set[int]] = {}
        for record in self.records:
            if record.op != OP_CHUNK or not mutation.intact(record.start, record.end):
                continue
            for cid, t in self.chunk_messages[record.start]:
                if cid in known:
                    times.setdefault(self.topics[cid], set()).add(t)
        return times

    def header_intact(self, mutation: Mutation) -> bool:
        """Whether the magic and the header record survive."""
        header = self.records[0]
        return header.op == OP_HEADER and mutation.intact(0, header.end)

    def metadata_intact(self, mutation: Mutation) -> bool:
        """Whether every metadata record survives."""
        return all(mutation.intact(r.start, r.end) for r in self.records if r.op == OP_METADATA)


def _records(data: bytes, start: int, end: int) -> list[tuple[int, int, int]]:
    """(opcode, body start, body end) of the records in ``data[start:end]``."""
    out, pos = [], start
    while pos + 9 <= end:
        op, length = data[pos], struct.unpack_from("<Q", data, pos + 1)[0]
        out.append((op, pos + 9, pos + 9 + length))
        pos += 9 + length
    return out


def _chunk_body(data: bytes, start: int) -> bytes:
    """The decompressed records of the chunk whose body starts at ``start``."""
    (clen,) = struct.unpack_from("<I", data, start + 28)
    compression = data[start + 32:start + 32 + clen].decode()
    at = start + 32 + clen
    (rlen,) = struct.unpack_from("<Q", data, at)
    raw = data[at + 8:at + 8 + rlen]
    if compression == "zstd":
        return zstandard.ZstdDecompressor().decompress(raw, max_output_size=1 << 30)
    if compression == "lz4":
        return lz4.frame.decompress(raw)
    return raw


def _topic(body: bytes) -> tuple[int, str]:
    cid = struct.unpack_from("<H", body, 0)[0]
    (tlen,) = struct.unpack_from("<I", body, 4)
    return cid, body[8:8 + tlen].decode()


def layout(data: bytes) -> McapLayout:
    """Walk an intact MCAP file."""
    records, topics, channels, chunks = [], {}, {}, {}
    for op, start, end in _records(data, MAGIC_LEN, len(data) - MAGIC_LEN):
        record = Record(op, start - 9, end)
        records.append(record)
        if op == OP_CHANNEL:
            cid, topics[cid] = _topic(data[start:end])
            channels.setdefault(cid, []).append(record)
        elif op == OP_CHUNK:
            body, messages = _chunk_body(data, start), []
            for iop, istart, iend in _records(body, 0, len(body)):
                if iop == OP_MESSAGE:
                    messages.append((struct.unpack_from("<H", body, istart)[0],
                                     struct.unpack_from("<Q", body, istart + 6)[0]))
                elif iop == OP_CHANNEL:
                    cid, topics[cid] = _topic(body[istart:iend])
                    channels.setdefault(cid, []).append(record)
            chunks[record.start] = tuple(messages)
    return McapLayout(tuple(records), topics, {k: tuple(v) for k, v in channels.items()}, chunks)
