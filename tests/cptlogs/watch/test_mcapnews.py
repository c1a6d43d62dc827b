"""The messages an MCAP copy gained since an offset, told from their headers: the log
times and topics the ``mcap`` library reads after that record boundary, inside chunks
and outside, each with the streams its topic feeds; nothing told after a record that may
change more than rows (a metadata record, a new channel), for a channel of a source the
snapshot did not pin, for a topic whose time is a field of its messages, or for a
message not after what the settled steps read."""

import io

import mcap.writer
import pytest
from mcap.records import Message
from mcap.stream_reader import StreamReader

from cptlogs.ingest.mcap import by_topic, mapped_specs
from cptlogs.ingest.profile import Profile, parse_profile
from cptlogs.watch.mcapnews import McapNews
from tests.cptlogs.watch.test_mcapwindow import _data_records, rewritten

SOURCES = {("/nav", "cptlogs.json"), ("/adcp", "cptlogs.json"),
           ("/fluorometer", "cptlogs.json"), ("/behavior", "cptlogs.json")}
STREAMS = {"/nav": "nav", "/adcp": "flow", "/fluorometer": "chem", "/behavior": "behavior"}
NONE_READ = {"nav": -1, "flow": -1, "chem": -1, "behavior": -1}
"""The settled steps read nothing yet: every message is after what they read."""


def _topics(profile: Profile | None = None):
    return by_topic(mapped_specs(profile or Profile()))


def _placed(data: bytes) -> list[tuple[int, int, frozenset[str]]]:
    """The mcap library's messages of ``data``: where the top-level record holding each
    ends, its log time and the stream of its topic."""
    topics, out, stream = {}, [], io.BytesIO(data)
    for record in StreamReader(stream).records:
        if type(record).__name__ == "Channel":
            topics[record.id] = record.topic
        elif isinstance(record, Message):
            out.append((stream.tell(), record.log_time,
                        frozenset({STREAMS[topics[record.channel_id]]})))
    return out


@pytest.mark.parametrize("chunked", [True, False])
def test_the_messages_after_an_offset_are_those_the_mcap_library_reads(simulated, tmp_path,
                                                                       chunked):
    log = rewritten(simulated["mcap"], tmp_path / "log.mcap", chunked)
    data = log.read_bytes()
    ends = [end for end, _ in _data_records(data)]
    placed = _placed(data)
    news, told = McapNews(), 0
    for i in range(len(ends) // 3, len(ends) - 4, max(1, len(ends) // 7)):
        offset, end = ends[i], ends[i + 3]  # the copy as long as the writer had got
        copy = tmp_path / "copy.mcap"
        copy.write_bytes(data[:end])
        got = news.gained(copy, offset, SOURCES, _topics(), NONE_READ)
        assert got == [(t, s) for at, t, s in placed if offset < at <= end]
        told += len(got)
    assert told > 0


def _plain(tmp_path, records) -> tuple:
    """An unchunked MCAP of a nav and a chem channel, then ``records(writer, ids)``: the
    file, and where the first part ends."""
    path = tmp_path / "plain.mcap"
    with open(path, "wb") as out:
        writer = mcap.writer.Writer(out, use_chunking=False)
        writer.start()
        schema = writer.register_schema("cptlogs.json", "jsonschema", b"{}")
        ids = {t: writer.register_channel(t, "json", schema) for t in ("/nav", "/fluorometer")}
        for k in range(3):
            writer.add_message(ids["/nav"], 10**18 + k, b'{"x": 1, "y": 2}', 10**18 + k)
        out.flush()
        offset = out.tell()
        records(writer, ids, schema)
    return path, offset


def _chem(writer, ids, _schema, t_ns: int = 10**18 + 5) -> None:
    writer.add_message(ids["/fluorometer"], t_ns, b'{"value": 0.1}', t_ns + 7)


def _flow(writer, schema) -> None:
    channel = writer.register_channel("/adcp", "json", schema)
    writer.add_message(channel, 10**18 + 5, b'{"east": 0.1, "north": 0.0}', 10**18 + 5)


@pytest.mark.parametrize(("records", "expected"), [
    (_chem, [(10**18 + 5, {"chem"})]),
    (lambda w, ids, s: (_chem(w, ids, s), w.add_metadata("cpt", {"threshold": "1"})), None),
    (lambda w, ids, s: _flow(w, s), None),  # a new channel
    (lambda w, ids, s: _chem(w, ids, s, 10**18 + 1), None),  # not after what was read
])
def test_what_the_gained_records_make_or_why_not(tmp_path, records, expected):
    path, offset = _plain(tmp_path, records)
    read_to = {**NONE_READ, "chem": 10**18 + 2}
    got = McapNews().gained(path, offset, SOURCES, _topics(), read_to)
    assert got == (None if expected is None else [(t, frozenset(s)) for t, s in expected])


def test_the_clock_a_profile_names_and_one_no_header_holds(tmp_path):
    path, offset = _plain(tmp_path, _chem)
    publish = parse_profile({"chem": {"time": "publish_time"}}, "p")
    field = parse_profile({"chem": {"time": "stamp"}}, "p")
    news = McapNews()
    assert news.gained(path, offset, SOURCES, _topics(publish), NONE_READ) == [
        (10**18 + 12, frozenset({"chem"}))]
    assert news.gained(path, offset, SOURCES, _topics(field), NONE_READ) is None
    unpinned = SOURCES - {("/fluorometer", "cptlogs.json")}
    assert news.gained(path, offset, unpinned, _topics(), NONE_READ) is None


def test_a_message_shorter_than_its_header_is_not_told(tmp_path):
    """The reader reads such a record as damage: the poll must ingest to say so."""
    path, offset = _plain(tmp_path, _chem)
    with open(path, "ab") as f:
        f.write(bytes([0x05]) + (4).to_bytes(8, "little") + b"\x01\x00\x00\x00")
    assert McapNews().gained(path, offset, SOURCES, _topics(), NONE_READ) is None
