"""Windows of MCAP files being recorded: a window is a valid MCAP file that the ``mcap``
library reads as the copy's messages from the offset on, with every definition before
it (a schema id defined again as the MCAP reader takes it); a watch of a chunked or an
unchunked MCAP written in pieces reads most polls from windows, each window's rows
those of an ingest of the whole copies and the events and the dataset ``declare``'s
and ``ingest``'s; a message written late or a channel of a new schema makes the poll
that reads it take the whole copies, a damaged record every poll from then on, and
the finished file (its footer) the last; a live Foxglove view publishes what one
rebuilding every message does."""

import io
from collections.abc import Callable
from pathlib import Path

import mcap.reader
import mcap.writer
import numpy as np
import pandas as pd
import pytest
from mcap.data_stream import RecordBuilder
from mcap.records import Channel, Chunk, DataEnd, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk

from cptlogs.dataset import Mission
from cptlogs.ingest import ingest
from cptlogs.ingest.mcap import McapReader
from cptlogs.ingest.mcapscan import MAGIC
from cptlogs.ingest.profile import Profile
from cptlogs.watch.foxglove import FoxgloveSink, ServeAddress
from cptlogs.watch.live import Settled, Snapshot
from cptlogs.watch.mcapwindow import McapPreambles
from cptlogs.watch.session import Watch, WatchParams
from tests.cptlogs.watch.cases import (
    PLAIN,
    FakeClock,
    assert_declare_equal,
    assert_same_dataset,
)
from tests.cptlogs.watch.chunks import write_in_chunks
from tests.cptlogs.watch.test_foxglove_updates import Rebuilding
from tests.cptlogs.watch.test_window import Polls

CHUNK_BYTES = 8192
"""The uncompressed size of a chunk in the rewritten logs (the simulator's writer takes
1 MiB: two chunks for a short mission)."""
CHEM = "/fluorometer"
LATE_NS = 500_000_000
"""How long after the first chem message the message written late is (ns)."""
LATE_HIT = b'{"value": 9.0}'
NEW_SCHEMA = "cptlogs.json.v2"
CHECK_EVERY = 4
"""Of the windowed snapshots, how often one is checked against the whole copies (each
check is an ingest of them)."""


def rewritten(source: Path, target: Path, chunked: bool = True, late: bool = False,
              new_channel: bool = False, unread_topic: bool = False) -> Path:
    """``source`` (the simulator's MCAP) rewritten with small chunks (or none), its ``cpt``
    metadata first; ``late``: a hit half a second after the first chem message, written
    after half the messages; ``new_channel``: from half-way, the chem messages on a
    second channel, of a new schema; ``unread_topic``: from half-way, a message of a
    topic no stream reads after every tenth message."""
    with open(source, "rb") as f:
        reader = mcap.reader.make_reader(f)
        messages = list(reader.iter_messages())
        metadata = list(reader.iter_metadata())
    with open(target, "wb") as out:
        writer = mcap.writer.Writer(out, chunk_size=CHUNK_BYTES, use_chunking=chunked)
        writer.start()
        for record in metadata:
            writer.add_metadata(record.name, record.metadata)
        ids: dict[tuple[str, str], int] = {}

        def channel_id(schema: Schema, channel: Channel, name: str | None = None) -> int:
            key = (channel.topic, name or schema.name)
            if key not in ids:
                schema_id = writer.register_schema(key[1], schema.encoding, schema.data)
                ids[key] = writer.register_channel(channel.topic, channel.message_encoding,
                                                   schema_id)
            return ids[key]

        chem = next((s, c, m) for s, c, m in messages if c.topic == CHEM)
        half = len(messages) // 2
        for i, (schema, channel, message) in enumerate(messages):
            if late and i == half:
                at = chem[2].log_time + LATE_NS
                writer.add_message(channel_id(chem[0], chem[1]), at, LATE_HIT, at)
            name = NEW_SCHEMA if new_channel and i >= half and channel.topic == CHEM \
                else None
            writer.add_message(channel_id(schema, channel, name), message.log_time,
                               message.data, message.publish_time)
            if unread_topic and i >= half and i % 10 == 0:
                camera = Channel(id=0, topic="/camera", message_encoding="json",
                                 metadata={}, schema_id=0)
                writer.add_message(channel_id(schema, camera), message.log_time, b"{}",
                                   message.log_time)
        writer.finish()
    return target


def _data_records(data: bytes) -> list[tuple[int, int]]:
    """Each top-level record before the data end: where it ends and how many messages it
    holds, as the ``mcap`` library reads them."""
    stream = io.BytesIO(data)
    out = []
    for record in StreamReader(stream, emit_chunks=True).records:
        if isinstance(record, DataEnd):
            break
        inner = breakup_chunk(record) if isinstance(record, Chunk) else [record]
        out.append((stream.tell(), sum(isinstance(r, Message) for r in inner)))
    return out


def _messages(data: bytes) -> list[tuple]:
    """The messages and metadata of an MCAP, with their channels' topics and schema names."""
    schemas, channels, out = {}, {}, []
    for record in StreamReader(io.BytesIO(data)).records:
        kind = type(record).__name__
        if kind == "Schema":
            schemas[record.id] = record.name
        elif kind == "Channel":
            channels[record.id] = (record.topic, schemas[record.schema_id])
        elif isinstance(record, Message):
            out.append((channels[record.channel_id], record.log_time, record.data))
        elif isinstance(record, Metadata):
            out.append((record.name, record.metadata))
    return out


@pytest.mark.parametrize("chunked", [True, False])
def test_a_window_reads_as_the_copy_from_its_offset(simulated, tmp_path, chunked):
    log = rewritten(simulated["mcap"], tmp_path / "log.mcap", chunked)
    data = log.read_bytes()
    whole = _messages(data)
    messages = [m for m in whole if len(m) == 3]
    metadata = [m for m in whole if len(m) == 2]
    records = _data_records(data)
    every = len(records) // 12
    preambles, before, checked = McapPreambles(), 0, 0
    for i, (end, held) in enumerate(records):
        before += held
        if i % every:
            continue
        window = tmp_path / "window.mcap"
        assert preambles.write(log, window, end)
        got = _messages(window.read_bytes())
        assert [m for m in got if len(m) == 3] == messages[before:]
        assert [m for m in got if len(m) == 2] == metadata  # the cpt record comes first
        checked += 1
    assert checked >= 12


def test_a_finished_file_has_no_window(simulated, tmp_path):
    data = simulated["mcap"].read_bytes()
    assert not McapPreambles().write(simulated["mcap"], tmp_path / "w.mcap", len(data))


class CheckedPolls(Polls):
    """:class:`Polls` that also note each poll's copy length and check windowed
    snapshots (the first, and every ``every``-th) against an ingest of the
    whole copies: each stream's rows from the first one still needed on are the same."""

    def __init__(self, watch: Watch, every: int = CHECK_EVERY) -> None:
        super().__init__(watch)
        self.sizes: list[int] = []
        self.window: list[bool] = []
        """Per poll, whether it ingested a window."""
        live = watch.live
        snapshot = live.snapshot

        def checked(settled: Settled | None = None) -> Snapshot:
            got = snapshot(settled)
            if got.window:
                assert settled is not None and got.result is not None
                if sum(self.window) % every == 0:
                    _assert_same_rows(got.result.mission, live.whole(),
                                      settled.first_needed_ns)
                self.window[-1] = True
            return got

        live.snapshot = checked  # type: ignore[method-assign]

    def __call__(self) -> None:
        self.window.append(False)
        super().__call__()
        copy = self.watch.live.copies[0]
        self.sizes.append(copy.stat().st_size if copy.exists() else 0)

    def first_holding(self, offset: int) -> int:
        """The first poll whose copy holds the byte at ``offset``."""
        return next(i for i, size in enumerate(self.sizes) if size > offset)


def _assert_same_rows(window: Mission, whole: Mission, from_ns: int) -> None:
    """Each stream's rows from ``from_ns`` on are the same in both (a stream absent from
    one: none there)."""
    for stream in ("nav", "flow", "chem", "behavior"):
        rows = [_rows_from(m, stream, from_ns) for m in (window, whole)]
        assert len(rows[0]) == len(rows[1]), stream
        assert not len(rows[1]) or rows[0].equals(rows[1]), stream
        assert len(rows[1]) or stream == "behavior"  # a log of changes


def _rows_from(mission: Mission, stream: str, from_ns: int) -> pd.DataFrame:
    if stream not in mission.streams:
        return pd.DataFrame()
    table = mission.table(stream)
    return table[mission.column(stream, "time") >= from_ns].reset_index(drop=True)


def follow(log: Path, tmp_path: Path, chunks: int = 30, seed: int = 5):
    """Write ``log`` to ``tmp_path/live`` in ``chunks`` pieces, polling a watch after each:
    its events and polls (the windows, the events and the dataset checked against
    ``ingest`` and ``declare``)."""
    live = tmp_path / "live" / log.name
    events: list = []
    with Watch([live], events.append, output=tmp_path / "watched", ingest_options=PLAIN,
               params=WatchParams(verbose=True), clock=FakeClock()) as watch:
        polls = CheckedPolls(watch)
        write_in_chunks([(log, live)], np.random.default_rng(seed), chunks, polls)
        watch.finish("test")
        reported = [*watch.reported["declarer"], *watch.reported["behaviour"]]
    reference = ingest(live, tmp_path / "ingested", **PLAIN.kwargs())
    assert_same_dataset(tmp_path / "watched", tmp_path / "ingested")
    assert_declare_equal(reported, reference.mission)
    assert not any(w and v for w, v in zip(polls.whole, polls.window, strict=True))
    return events, polls


def _end_of(data: bytes, holds: Callable[[object], bool]) -> int:
    """Where the first top-level record holding a record for which ``holds`` ends
    (a chunk holds its records)."""
    stream = io.BytesIO(data)
    for record in StreamReader(stream, emit_chunks=True).records:
        inner = breakup_chunk(record) if isinstance(record, Chunk) else [record]
        if any(holds(r) for r in inner):
            return stream.tell()
    raise AssertionError("no such record")


@pytest.mark.parametrize("chunked", [True, False])
def test_an_mcap_being_recorded_is_read_by_windows(simulated, tmp_path, chunked):
    log = rewritten(simulated["mcap"], tmp_path / "log.mcap", chunked)
    events, polls = follow(log, tmp_path)
    assert not any(e.kind == "revised" for e in events)
    finished = polls.first_holding(log.stat().st_size - 1)
    assert sum(polls.whole[:finished]) <= 2 and sum(polls.window) > 20
    assert polls.whole[finished]  # with its footer, the file is no longer being recorded


def _is(kind: type, **fields: object) -> Callable[[object], bool]:
    return lambda r: isinstance(r, kind) and all(getattr(r, k) == v for k, v in fields.items())


def _taken_whole_once(log: Path, tmp_path: Path, holds: Callable[[object], bool]) -> list:
    """Follow ``log``: the poll that first reads the record for which ``holds`` takes the
    whole copies, the polls before and after it windows; the events."""
    events, polls = follow(log, tmp_path)
    at = polls.first_holding(_end_of(log.read_bytes(), holds) - 1)
    assert polls.whole[at] and not any(polls.whole[3:at])
    assert any(polls.window[:at]) and any(polls.window[at + 1:])
    return events


def test_a_message_written_late_takes_the_whole_copies(simulated, tmp_path):
    log = rewritten(simulated["mcap"], tmp_path / "log.mcap", chunked=False, late=True)
    events = _taken_whole_once(log, tmp_path, _is(Message, data=LATE_HIT))
    assert any(e.kind == "revised" for e in events)  # the late hit changed the past


def test_a_channel_of_a_new_schema_takes_the_whole_copies(simulated, tmp_path):
    """Its schema and channel records inside a chunk."""
    log = rewritten(simulated["mcap"], tmp_path / "log.mcap", new_channel=True)
    events = _taken_whole_once(log, tmp_path, _is(Schema, name=NEW_SCHEMA))
    assert not any(e.kind == "revised" for e in events)


@pytest.mark.parametrize("chunked", [True, False])
def test_a_damaged_record_takes_the_whole_copies_from_then_on(simulated, tmp_path, chunked):
    """A record's opcode flipped three quarters of the way (read through as damage, or a
    chunk recovered by its CRC): no window from the poll that reads it on."""
    log = rewritten(simulated["mcap"], tmp_path / "log.mcap", chunked)
    data = bytearray(log.read_bytes())
    records = _data_records(bytes(data))
    start = records[3 * len(records) // 4][0]  # the end of one record: the next one's start
    data[start] ^= 0x40
    log.write_bytes(data)
    _, polls = follow(log, tmp_path)
    at = polls.first_holding(start)
    assert any(polls.window[:at]) and polls.whole[at] and not any(polls.window[at:])


def test_a_schema_id_defined_again_is_taken_as_the_reader_takes_it(tmp_path):
    """Schema 1 defined twice, differently (against the specification), each time before
    a channel: in a window, as in the whole file, each channel has the schema before it."""
    builder = RecordBuilder()
    builder.write(MAGIC)
    Header(profile="", library="test").write(builder)
    for n, name in enumerate(("chem.a", "chem.b"), start=1):
        Schema(id=1, name=name, encoding="jsonschema", data=b"{}").write(builder)
        Channel(id=n, schema_id=1, topic=CHEM, message_encoding="json", metadata={}).write(builder)
    offset = builder.count
    for n in (1, 2):
        Message(channel_id=n, sequence=n, log_time=n * 10**9, publish_time=n * 10**9,
                data=b'{"value": 1.0}').write(builder)
    log = tmp_path / "log.mcap"
    log.write_bytes(builder.end())
    window = tmp_path / "window.mcap"
    assert McapPreambles().write(log, window, offset)
    orders = [McapReader().read(path, Profile(), None).order for path in (log, window)]
    assert orders[0].sources == orders[1].sources == ((CHEM, "chem.a"), (CHEM, "chem.b"))


def test_a_live_foxglove_view_over_windows_publishes_what_a_rebuilding_one_does(
        simulated, tmp_path):
    """The mission kept for the live views over an MCAP read by windows (the ingest of
    the whole copies): the Foxglove view publishes, poll by poll, what a view rebuilding
    every message publishes."""
    log = rewritten(simulated["mcap"], tmp_path / "log.mcap")
    target = tmp_path / "live" / log.name
    sink, full = FoxgloveSink(ServeAddress("127.0.0.1", 0)), Rebuilding()
    with Watch(target, lambda event: None, ingest_options=PLAIN, params=WatchParams(),
               sinks=[sink, full], clock=FakeClock()) as watch:
        polls = Polls(watch)

        def step() -> None:
            polls()
            assert sink.published == full.sink.published

        write_in_chunks([(log, target)], np.random.default_rng(7), 10, step)
        watch.finish("test")
        assert sink.published == full.sink.published
    assert sum(polls.whole) <= 3 < len(polls.whole) - sum(polls.whole)
