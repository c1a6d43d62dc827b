"""The messages an MCAP file being recorded gained since a snapshot, told without an ingest.

A watch poll that gains only records that cannot move the lag gate's horizon ingests
nothing (:meth:`cptlogs.watch.gate.LagGate.still`); for that it needs the time and the
streams of every row the new records make.  An MCAP message makes one row of each
stream its topic feeds, at its ``log_time`` or ``publish_time`` (the reader's clocks,
:mod:`cptlogs.ingest.mcap`), so both are read from the message's header alone, inside
chunks as well as outside.  :class:`McapNews` tells them for a copy from an offset (the
copy's length at the last snapshot, a record boundary) when nothing else may change:
only messages of channels defined before the offset, from the sources the snapshot
pinned, on topics whose streams take one of those clocks (a time field in the message
needs its decoding: not told), and no metadata, definition or end of the data.
"""

from collections.abc import Iterator, Mapping
from pathlib import Path

from cptlogs.ingest.mcapscan import (
    CHUNK,
    MESSAGE,
    MESSAGE_HEAD,
    RECORD_HEAD,
    Damaged,
    chunk_records,
    decompress_chunk,
)
from cptlogs.ingest.profile import StreamSpec
from cptlogs.watch.mcapwindow import STEPPED, USER_OPCODES, McapPreambles

CLOCKS = {None: 0, "log_time": 0, "publish_time": 1}
"""Each ``time`` of a stream spec that a message's header holds: its index among the
header's two times."""

Gained = list[tuple[int, frozenset[str]]]


class McapNews:
    """The gained messages of MCAP copies; each copy's channels are read once, as its
    offsets move on."""

    def __init__(self) -> None:
        self.known = McapPreambles()

    def reset(self) -> None:
        """Forget every copy (one read again from its start)."""
        self.known.reset()

    def gained(self, copy: Path, offset: int, sources: set[tuple[str, str]],
               topics: Mapping[str, list[StreamSpec]], read_to_ns: Mapping[str, int]
               ) -> Gained | None:
        """Each row the messages of ``copy`` after ``offset`` make: its time (ns since the
        epoch) and the streams its topic feeds (``topics``: the reader's specs of each
        topic).  ``None`` when that cannot be told or may change the settled past: a
        record other than a message (or one the reader steps over), a channel not
        defined before ``offset`` or not among ``sources`` (``(topic, schema name)``
        pairs), a time the reader refuses, a topic whose streams take a time from the
        message's data, or a row not after ``read_to_ns`` of each stream it feeds (the
        latest row the settled steps read)."""
        channels = self.known.channels(copy, offset)
        if channels is None:
            return None
        with open(copy, "rb") as f:
            f.seek(offset)
            data = f.read()
        out: Gained = []
        try:
            for channel_id, times in _messages(data):
                defined = channels.get(channel_id)
                if defined is None or defined not in sources:
                    return None
                specs = topics.get(defined[0])
                if not specs:
                    continue
                clock = {CLOCKS.get(s.time, -1) for s in specs}
                if len(clock) != 1 or -1 in clock or (times[0] | times[1]) >> 63:
                    return None
                t_ns, fed = times[clock.pop()], frozenset(s.stream for s in specs)
                if not all(s in read_to_ns and t_ns > read_to_ns[s] for s in fed):
                    return None
                out.append((t_ns, fed))
        except Untold:
            return None
        return out


class Untold(Exception):
    """A record that may change more than the rows of its messages."""


def _messages(data: bytes) -> Iterator[tuple[int, tuple[int, int]]]:
    """Each message of the top-level records ``data``, inside chunks too: its channel id
    and its log and publish times.  Untold at any record that is not a message, a chunk
    or one stepped over (a definition inside a chunk too), and at bytes that do not end a
    record."""
    pos = 0
    while pos < len(data):
        if pos + RECORD_HEAD.size > len(data):
            raise Untold("a record header cut short")
        op, length = RECORD_HEAD.unpack_from(data, pos)
        body, end = pos + RECORD_HEAD.size, pos + RECORD_HEAD.size + length
        if end > len(data):
            raise Untold("a record runs past the end")
        if op == MESSAGE:
            if length < MESSAGE_HEAD.size:
                raise Untold("a message shorter than its header")
            channel_id, _, log_time, publish_time = MESSAGE_HEAD.unpack_from(data, body)
            yield channel_id, (log_time, publish_time)
        elif op == CHUNK:
            yield from _chunk_messages(data[body:end])
        elif op not in STEPPED and op < USER_OPCODES:
            raise Untold(f"record 0x{op:02x}")
        pos = end


def _chunk_messages(body: bytes) -> Iterator[tuple[int, tuple[int, int]]]:
    """The messages of a chunk record's ``body``, as :func:`_messages` gives them."""
    try:
        for record in chunk_records(decompress_chunk(body)):
            if not isinstance(record, tuple):
                raise Untold("a definition inside a chunk")
            yield record[0], (record[2], record[3])
    except Damaged as err:
        raise Untold(str(err)) from err
