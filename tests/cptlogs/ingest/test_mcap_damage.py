"""Damaged MCAP files: every intact chunk is kept and what was lost is said.

What each chunk holds is found with the ``mcap`` library on the intact file
(its summary's chunk index and its own chunk decoder), or from how the test
wrote the file, never from cptlogs' reader.
"""

import io
import json
import re
import struct
import subprocess
import sys
import zlib
from pathlib import Path

import pytest
import zstandard
from click.testing import CliRunner
from mcap.data_stream import ReadDataStream
from mcap.exceptions import EndOfFile
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, Message
from mcap.stream_reader import StreamReader, breakup_chunk

from cptlogs import Mission
from cptlogs.cli.main import cli
from cptlogs.errors import IngestError
from cptlogs.ingest import ingest
from cptlogs.ingest.jsondepth import MAX_JSON_DEPTH
from cptlogs.ingest.mcap import McapReader, McapScan
from cptlogs.ingest.mcapscan import MAX_CHUNK_BYTES
from cptlogs.ingest.profile import Profile

T = 1_600_000_000 * 10**9
DUCK = Path(__file__).parents[3] / "data_samples" / "duck_mission.mcap"
N = 3000
CHUNK_DATA = 53
"""Bytes from a chunk record's start to its compressed data (zstd: 4-byte name)."""


def _log(tmp_path, json_mcap, **kw) -> Path:
    """Chem values 0..N-1 (unique, in order) in several zstd chunks, plus a few nav fixes."""
    messages = [("/fluorometer", T + i * 10**7, {"value": float(i)}) for i in range(N)]
    messages += [("/nav", T + i * 10**9, {"x": float(i), "y": 0.0}) for i in range(30)]
    messages.sort(key=lambda m: m[1])
    return json_mcap(tmp_path / "a.mcap", messages, chunk_size=8192, **kw)


def _chunks(path: Path) -> list[tuple[int, int, list[Message]]]:
    """``(start, length, messages)`` of every chunk, by the mcap library on the intact file."""
    with open(path, "rb") as f:
        indexes = make_reader(f).get_summary().chunk_indexes
        out = []
        for index in indexes:
            f.seek(index.chunk_start_offset + 9)
            chunk = Chunk.read(ReadDataStream(f))
            messages = [r for r in breakup_chunk(chunk) if isinstance(r, Message)]
            out.append((index.chunk_start_offset, index.chunk_length, messages))
    return out


def _total(path: Path) -> int:
    """The messages the intact file's Statistics record counts, by the mcap library."""
    with open(path, "rb") as f:
        return make_reader(f).get_summary().statistics.message_count


def _flip(path: Path, at: int, mask: int = 0x10) -> None:
    data = bytearray(path.read_bytes())
    data[at] ^= mask
    path.write_bytes(bytes(data))


def _chem(messages: list[Message]) -> list[float]:
    return [json.loads(m.data)["value"] for m in messages if b"value" in m.data]


def test_bit_flip_in_chunk_1_keeps_the_other_chunks(tmp_path, json_mcap):
    log = _log(tmp_path, json_mcap)
    chunks = _chunks(log)
    assert len(chunks) >= 4
    start, length, lost = chunks[0]
    _flip(log, start + length // 2)
    result = ingest([log], tmp_path / "m")
    back = Mission.open(tmp_path / "m")
    expected = [v for _, _, messages in chunks[1:] for v in _chem(messages)]
    assert back.chem["value"].tolist() == expected
    (prov,) = back.meta.provenance
    assert prov.complete is False
    assert prov.messages == N + 30 - len(lost)
    (note,) = [n for n in result.notes if "lost" in n]
    assert f"{len(lost)} of {N + 30} messages lost" in note
    assert f"bytes {start}-{start + length}" in note
    assert note in back.meta.ingest.inputs[0].notes  # the recovery is kept in mission.json


def test_bit_flip_in_chunk_1_of_the_duck_mission(tmp_path):
    """Chunk 1 holds the channel records: the summary's copies name the channels."""
    log = tmp_path / "duck.mcap"
    log.write_bytes(DUCK.read_bytes())
    chunks = _chunks(log)
    start, length, lost = chunks[0]
    _flip(log, start + length // 2)
    result = ingest([log], tmp_path / "m")
    (prov,) = Mission.open(tmp_path / "m").meta.provenance
    assert prov.complete is False
    assert prov.messages == sum(len(m) for _, _, m in chunks[1:])
    assert any(f"{len(lost)} of {_total(DUCK)} messages lost" in n for n in result.notes)


def test_span_deleted_in_chunk_1_finds_the_moved_summary(tmp_path):
    """Deleting bytes moves the summary away from where the footer says it starts:
    its CRC still proves it, so chunk 2's messages keep the channels it names."""
    chunks = _chunks(DUCK)
    start, length, lost = chunks[0]
    data = DUCK.read_bytes()
    cut = start + length // 2
    log = tmp_path / "duck.mcap"
    log.write_bytes(data[:cut] + data[cut + 448:])
    result = ingest([log], tmp_path / "m")
    (prov,) = Mission.open(tmp_path / "m").meta.provenance
    assert prov.complete is False
    assert prov.messages == sum(len(m) for _, _, m in chunks[1:])
    assert any(f"{len(lost)} of {_total(DUCK)} messages lost" in n for n in result.notes)


def test_span_deleted_in_a_message_index_loses_no_message(tmp_path):
    """Found by the long fuzz profile: a message index cut short still claims its old
    length and swallows the cpt metadata record and the start of chunk 2 behind it.
    The search for the next record starts inside the index, so both are found.

    The span (as the fuzz case found it on the earlier sample: 64,901 bytes into chunk 1's
    /fluorometer message index) is as long as needed for that index's stated end to fall
    47 bytes into chunk 2, past the /behavior index and the metadata record."""
    with open(DUCK, "rb") as f:
        summary = make_reader(f).get_summary()
    (index,) = summary.metadata_indexes
    offsets = {summary.channels[c].topic: offset
               for c, offset in summary.chunk_indexes[0].message_index_offsets.items()}
    chunk_2 = summary.chunk_indexes[1].chunk_start_offset
    cut, span = offsets["/fluorometer"] + 64901, chunk_2 - offsets["/behavior"] + 47
    assert offsets["/fluorometer"] < cut < offsets["/behavior"] < index.offset < chunk_2
    data = DUCK.read_bytes()
    log = tmp_path / "duck.mcap"
    log.write_bytes(data[:cut] + data[cut + span:])
    ingest([log], tmp_path / "m")
    back, intact = Mission.open(tmp_path / "m"), ingest([DUCK], None).mission
    assert back.meta.provenance[0].messages == _total(DUCK)
    assert back.meta.origin == intact.meta.origin and back.meta.source == intact.meta.source
    assert len(back.chem) == len(intact.chem)


def test_flipped_chunk_opcode_is_read_as_the_chunk_its_crc_proves(tmp_path, json_mcap):
    log = _log(tmp_path, json_mcap)
    start = _chunks(log)[1][0]
    _flip(log, start)
    result = ingest([log], tmp_path / "m")
    back = Mission.open(tmp_path / "m")
    assert back.chem["value"].tolist() == [float(i) for i in range(N)]
    assert back.meta.provenance[0].complete is False
    assert any(f"records at bytes {start} have a damaged opcode" in n for n in result.notes)


def test_flipped_chunk_opcode_of_a_damaged_chunk_is_counted_lost(tmp_path, json_mcap):
    log = _log(tmp_path, json_mcap)
    chunks = _chunks(log)
    start, length, lost = chunks[1]
    _flip(log, start)
    _flip(log, start + length // 2)
    result = ingest([log], tmp_path / "m")
    back = Mission.open(tmp_path / "m")
    expected = [v for i, (_, _, m) in enumerate(chunks) if i != 1 for v in _chem(m)]
    assert back.chem["value"].tolist() == expected
    assert back.meta.provenance[0].complete is False
    assert any(f"{len(lost)} of {N + 30} messages lost" in n for n in result.notes)


def test_corrupt_zstd_data_is_damage_not_a_traceback(tmp_path, json_mcap):
    log = _log(tmp_path, json_mcap)
    chunks = _chunks(log)
    start, _, lost = chunks[0]
    _flip(log, start + CHUNK_DATA, 0xFF)  # the zstd magic number
    result = ingest([log], tmp_path / "m")
    assert any("does not decompress" in n and f"{len(lost)} of" in n for n in result.notes)
    assert Mission.open(tmp_path / "m").chem["value"].tolist() == [
        v for _, _, m in chunks[1:] for v in _chem(m)]


def test_flipped_metadata_opcode_refuses_instead_of_moving_the_frame(tmp_path):
    log = tmp_path / "duck.mcap"
    log.write_bytes(DUCK.read_bytes())
    with open(log, "rb") as f:
        (index,) = make_reader(f).get_summary().metadata_indexes
    _flip(log, index.offset, 0x01)
    with pytest.raises(IngestError, match=rf"the cpt metadata record \(byte {index.offset}\) is "
                                          r"damaged: origin/source unknown; give the origin"):
        ingest([log], tmp_path / "m")
    out = CliRunner().invoke(cli, ["ingest", str(log), "-o", str(tmp_path / "m")])
    assert out.exit_code == 2
    assert "cpt metadata record" in out.output and "Traceback" not in out.output
    assert not (tmp_path / "m").exists()


def test_flipped_metadata_opcode_with_the_origin_given(tmp_path):
    log = tmp_path / "duck.mcap"
    log.write_bytes(DUCK.read_bytes())
    with open(log, "rb") as f:
        reader = make_reader(f)
        (index,) = reader.get_summary().metadata_indexes
        meta = next(reader.iter_metadata()).metadata
    _flip(log, index.offset, 0x01)
    profile = Profile(mission={"origin_lat": 36.0, "origin_lon": -75.0})
    result = ingest([log], tmp_path / "m", profile=profile)
    back = Mission.open(tmp_path / "m")
    assert (back.meta.origin.lat, back.meta.origin.lon) == (36.0, -75.0)
    assert float(meta["origin_lat"]) != 36.0
    assert back.meta.provenance[0].complete is False
    assert any("cpt metadata record" in n for n in result.notes)


def test_flipped_metadata_opcode_with_the_ingest_origin(tmp_path):
    log = tmp_path / "duck.mcap"
    log.write_bytes(DUCK.read_bytes())
    with open(log, "rb") as f:
        (index,) = make_reader(f).get_summary().metadata_indexes
    _flip(log, index.offset, 0x01)
    out = CliRunner().invoke(cli, ["ingest", str(log), "-o", str(tmp_path / "m"),
                                   "--origin", "36.0,-75.0"])
    assert out.exit_code == 0, out.output
    back = Mission.open(tmp_path / "m")
    assert (back.meta.origin.lat, back.meta.origin.lon) == (36.0, -75.0)
    assert back.meta.provenance[0].complete is False


def test_log_time_beyond_int64_is_dropped_as_damage(tmp_path):
    from mcap.writer import Writer

    with open(tmp_path / "a.mcap", "wb") as f:
        w = Writer(f)
        w.start()
        ch = w.register_channel("/fluorometer", "json", 0)
        for i in range(10):
            t = 2**63 + i if i in (3, 7) else T + i
            w.add_message(ch, log_time=t, publish_time=T + i, data=b'{"value": %d}' % i)
        w.finish()
    result = ingest([tmp_path / "a.mcap"], tmp_path / "m")
    back = Mission.open(tmp_path / "m")
    assert back.chem["value"].tolist() == [0, 1, 2, 4, 5, 6, 8, 9]
    assert back.meta.provenance[0].complete is False
    assert any("2 messages on /fluorometer have a time at or after 2**63" in n
               for n in result.notes)


DEEP = """
import sys
from cptlogs.errors import CptlogsError
from cptlogs.ingest import ingest
try:
    ingest([sys.argv[1]], sys.argv[2])
except CptlogsError as err:
    print(err, file=sys.stderr)
    sys.exit(2)
"""


def test_deeply_nested_json_is_refused_in_one_line(tmp_path):
    """Run in a child process: a segfault there (exit -11) fails the test, not pytest."""
    from mcap.writer import Writer

    with open(tmp_path / "a.mcap", "wb") as f:
        w = Writer(f)
        w.start()
        ch = w.register_channel("/fluorometer", "json", 0)
        w.add_message(ch, log_time=T, publish_time=T, data=b'{"value": 1}')
        deep = b'{"value": 2, "x": ' + b"[" * 100_000 + b"]" * 100_000 + b"}"
        w.add_message(ch, log_time=T + 1, publish_time=T + 1, data=deep)
        w.finish()
    run = subprocess.run([sys.executable, "-c", DEEP, str(tmp_path / "a.mcap"),
                          str(tmp_path / "m")], capture_output=True, text=True, timeout=120)
    assert run.returncode == 2, run.stderr[-2000:]
    assert run.stderr.count("\n") == 1
    assert (f"topic /fluorometer: message 1 of this batch nests JSON deeper than "
            f"{MAX_JSON_DEPTH} levels; refused") in run.stderr


def _record(op: int, body: bytes) -> bytes:
    return struct.pack("<BQ", op, len(body)) + body


def _text(s: str) -> bytes:
    return struct.pack("<I", len(s)) + s.encode()


def _chunk(records: bytes, compressed: bytes, declared: int) -> bytes:
    body = (struct.pack("<QQQI", T, T, declared, zlib.crc32(records)) + _text("zstd")
            + struct.pack("<Q", len(compressed)) + compressed)
    return _record(0x06, body)


def _hand_made(path: Path, bomb: bytes) -> None:
    """Magic, header, a bomb chunk, then an intact chunk of 5 messages (no summary)."""
    channel = _record(0x04, struct.pack("<HH", 1, 0) + _text("/fluorometer") + _text("json")
                      + struct.pack("<I", 0))
    messages = b"".join(_record(0x05, struct.pack("<HIQQ", 1, i, T + i, T + i)
                                + b'{"value": %d}' % i) for i in range(5))
    good = channel + messages
    path.write_bytes(_file(bomb + _chunk(good, zstandard.compress(good), len(good))))


def _file(records: bytes) -> bytes:
    """Magic, header, ``records``, DataEnd and footer (no summary, no CRCs) and magic."""
    return (b"\x89MCAP0\r\n" + _record(0x01, _text("") + _text("test")) + records
            + _record(0x0F, struct.pack("<I", 0))
            + _record(0x02, struct.pack("<QQI", 0, 0, 0)) + b"\x89MCAP0\r\n")


def test_chunk_declaring_more_than_the_limit_is_refused(tmp_path):
    zeros = b"\0" * 1000
    _hand_made(tmp_path / "a.mcap", _chunk(zeros, zstandard.compress(zeros), 2**40))
    result = ingest([tmp_path / "a.mcap"], tmp_path / "m")
    assert any(f"chunk declares {2**40} bytes uncompressed, over the limit of "
               f"{MAX_CHUNK_BYTES} bytes" in n for n in result.notes)
    assert Mission.open(tmp_path / "m").chem["value"].tolist() == [0, 1, 2, 3, 4]


def test_zstd_bomb_is_decompressed_only_up_to_the_declared_size(tmp_path):
    """A 300 MiB zstd frame without a content size in a chunk that declares 1 MiB."""
    compressor = zstandard.ZstdCompressor(write_content_size=False).compressobj()
    block = b"\0" * 2**20
    bomb = b"".join(compressor.compress(block) for _ in range(300)) + compressor.flush()
    assert len(bomb) < 64 * 1024
    _hand_made(tmp_path / "a.mcap", _chunk(block, bomb, len(block)))
    result = ingest([tmp_path / "a.mcap"], tmp_path / "m")
    assert any("zstd data does not decompress" in n for n in result.notes)
    assert Mission.open(tmp_path / "m").chem["value"].tolist() == [0, 1, 2, 3, 4]


def test_intact_file_is_complete_without_notes(tmp_path, json_mcap):
    log = _log(tmp_path, json_mcap)
    result = ingest([log], tmp_path / "m")
    assert not [n for n in result.notes if str(log) in n]
    assert Mission.open(tmp_path / "m").meta.provenance[0].complete is True


def test_json_key_that_is_not_utf8_is_a_one_line_error(tmp_path, json_mcap):
    log = json_mcap(tmp_path / "a.mcap", [("/fluorometer", T, {"value": 1.0})], chunked=False)
    data = log.read_bytes()
    log.write_bytes(data.replace(b'{"value": 1.0}', b'{"\xf6alue": 1.0}'))
    with pytest.raises(IngestError, match=r"topic /fluorometer: message 0 of this batch is not "
                                          r"JSON: 'utf-8' codec can't decode"):
        ingest([log], tmp_path / "m")


def test_damaged_record_length_in_an_unchunked_file_costs_that_message(tmp_path, json_mcap):
    log = _log(tmp_path, json_mcap, chunked=False)
    data = log.read_bytes()
    record = data.index(b'{"value": 1500.0}') - 31  # opcode, length, message header
    assert data[record] == 0x05
    _flip(log, record + 6, 0x01)  # the length now runs past the end of the file
    result = ingest([log], tmp_path / "m")
    back = Mission.open(tmp_path / "m")
    assert back.chem["value"].tolist() == [float(i) for i in range(N) if i != 1500]
    assert back.meta.provenance[0].complete is False
    assert any(f"1 of {N + 30} messages lost" in n for n in result.notes)


STREAM_OF_TOPIC = {"/nav": "nav", "/adcp": "flow", "/fluorometer": "chem", "/behavior": "behavior"}


def _boundaries(data: bytes) -> list[int]:
    """Every offset where a top-level record ends, walked by opcode and length: from the
    end of the opening magic to the end of the footer record (before the closing magic)."""
    pos, out = 8, [8]
    while pos < len(data) - 8:
        op, length = struct.unpack_from("<BQ", data, pos)
        pos += 9 + length
        out.append(pos)
        if op == 0x02:
            break
    return out


def _library_topics(data: bytes) -> dict[str, int]:
    """Messages per topic in the whole records of ``data``, by the mcap library's stream
    reader (which raises where a file cut short ends)."""
    topics, counts = {}, {}
    try:
        for record in StreamReader(io.BytesIO(data), skip_magic=False).records:
            if isinstance(record, Channel):
                topics.setdefault(record.id, record.topic)
            elif isinstance(record, Message):
                counts[topics[record.channel_id]] = counts.get(topics[record.channel_id], 0) + 1
    except EndOfFile:
        pass
    return counts


def test_every_cut_at_a_record_boundary_reads_as_cut_short(tmp_path):
    """A copy of the duck mission ends at each boundary of its top-level records in turn
    (the last one keeps the footer but not the closing magic): the reader keeps every
    message of the records before the cut and says the file is cut short, complete:
    false; the ingest of the first cut with messages, and of the last, keeps them all."""
    data = DUCK.read_bytes()
    cuts = _boundaries(data)
    assert cuts[-1] == len(data) - 8 and len(cuts) >= 20
    log = tmp_path / "duck.mcap"
    ingested = []
    for cut in cuts:
        log.write_bytes(data[:cut])
        counts = _library_topics(data[:cut])
        note = (f"{log}: ends at byte {cut} without the footer record and closing magic of a "
                f"finished MCAP file: cut short, or still being written")
        if not counts:
            with pytest.raises(IngestError, match=re.escape(note)):
                ingest([log], None)
            continue
        read = McapReader().read(log, Profile(), None)
        (prov,) = read.provenance
        assert prov.complete is False, cut
        assert prov.messages == sum(counts.values()), cut
        assert any(n.startswith(note) for n in read.notes), cut
        for topic, stream in STREAM_OF_TOPIC.items():
            rows = len(read.streams[stream]) if stream in read.streams else 0
            assert rows == counts.get(topic, 0), (cut, topic)
        if not ingested or cut == cuts[-1]:
            mission = ingest([log], None).mission
            ingested.append(cut)
            for topic, stream in STREAM_OF_TOPIC.items():
                assert len(getattr(mission, stream)) == counts.get(topic, 0), (cut, topic)
    assert len(ingested) == 2
    assert sum(_library_topics(data).values()) == _total(DUCK)


def test_file_without_summary_but_with_its_footer_is_complete(tmp_path):
    """A finished file need not have a summary: the footer and closing magic say it is."""
    from mcap.writer import Writer

    with open(tmp_path / "a.mcap", "wb") as f:
        w = Writer(f, use_summary_offsets=False, use_statistics=False, use_chunking=False,
                   repeat_channels=False, repeat_schemas=False)
        w.start()
        ch = w.register_channel("/fluorometer", "json", 0)
        for i in range(5):
            w.add_message(ch, log_time=T + i, publish_time=T + i, data=b'{"value": %d}' % i)
        w.finish()
    data = (tmp_path / "a.mcap").read_bytes()
    assert struct.unpack_from("<Q", data, len(data) - 8 - 20)[0] == 0  # no summary
    result = ingest([tmp_path / "a.mcap"], None)
    assert result.mission.chem["value"].tolist() == [0, 1, 2, 3, 4]
    assert result.mission.meta.provenance[0].complete is True
    assert not result.notes


def _unchunked_chem(tmp_path, data_crc: bool = True) -> tuple[Path, bytes, list[int]]:
    """Five chem messages 10..14 in an unchunked file with a data section CRC (which the
    mcap writers of the conformance files set) and no Statistics record to count them,
    and where each message record starts."""
    from mcap.writer import Writer

    log = tmp_path / "a.mcap"
    with open(log, "wb") as f:
        w = Writer(f, use_chunking=False, enable_data_crcs=data_crc, use_statistics=False)
        w.start()
        ch = w.register_channel("/fluorometer", "json", 0)
        for i in range(5):
            w.add_message(ch, log_time=T + i, publish_time=T + i, data=b'{"value": %d}' % (10 + i))
        w.finish()
    data = log.read_bytes()
    starts = [data.index(b'{"value": %d}' % (10 + i)) - 9 - 22 for i in range(5)]
    assert all(data[s] == 0x05 for s in starts)
    return log, data, starts


def test_flipped_digit_in_an_unchunked_message_fails_the_data_crc(tmp_path):
    """Nothing checks a message outside chunks but the DataEnd record's data section CRC."""
    log, data, _ = _unchunked_chem(tmp_path)
    log.write_bytes(data.replace(b'{"value": 12}', b'{"value": 13}'))
    result = ingest([log], None)
    assert result.mission.chem["value"].tolist() == [10, 11, 13, 13, 14]
    assert result.mission.meta.provenance[0].complete is False
    assert any("the data section's CRC (in its DataEnd record) does not match its bytes"
               in n for n in result.notes)


def test_length_that_swallows_the_next_message_fails_the_data_crc(tmp_path):
    """Message 1's length grows by exactly message 2's record: the scan goes on at message
    3 and every check but the data section CRC passes."""
    log, data, starts = _unchunked_chem(tmp_path)
    one, two, three = starts[1:4]
    length = struct.unpack_from("<Q", data, one + 1)[0] + (three - two)
    log.write_bytes(data[:one + 1] + struct.pack("<Q", length) + data[one + 9:])
    scan = McapScan(log, [])
    scan.run(None)
    notes, _ = scan.notes()
    assert scan.counts == {"/fluorometer": 4}
    assert notes == [f"{log}: the data section's CRC (in its DataEnd record) does not match "
                     "its bytes: a record that no other check covers is damaged, so messages "
                     "may be altered or lost; 4 messages read"]


def test_message_that_is_not_json_in_a_damaged_file_is_dropped(tmp_path):
    """The data section CRC proves the file damaged: the message is counted lost, the
    others kept (not the whole file refused)."""
    log, data, _ = _unchunked_chem(tmp_path)
    log.write_bytes(data.replace(b'{"value": 12}', b'{"value"; 12}'))
    result = ingest([log], None)
    assert result.mission.chem["value"].tolist() == [10, 11, 13, 14]
    (prov,) = result.mission.meta.provenance
    assert prov.complete is False and prov.messages == 4
    assert f"{log}: 1 messages on /fluorometer are not JSON objects in a damaged file " \
           "(damaged themselves) and were dropped" in result.notes


def test_message_that_is_not_json_in_an_intact_file_is_an_error(tmp_path):
    """Without proof of damage (no data section CRC here) the topic is not what it says."""
    log, data, _ = _unchunked_chem(tmp_path, data_crc=False)
    log.write_bytes(data.replace(b'{"value": 12}', b'{"value"; 12}'))
    with pytest.raises(IngestError, match=r"a\.mcap: topic /fluorometer: message 2 of this "
                                          r"batch is not JSON: Expecting ':' delimiter"):
        ingest([log], None)


def test_message_on_a_channel_declared_nowhere_is_an_error(tmp_path):
    """An intact chunk (its CRC matches) holding a message of a channel no record declares."""
    channel = _record(0x04, struct.pack("<HH", 1, 0) + _text("/fluorometer") + _text("json")
                      + struct.pack("<I", 0))
    records = channel + b"".join(_record(0x05, struct.pack("<HIQQ", cid, 0, T, T) + b'{"value": 1}')
                                 for cid in (1, 7))
    (tmp_path / "a.mcap").write_bytes(_file(_chunk(records, zstandard.compress(records),
                                                   len(records))))
    with pytest.raises(IngestError, match=r"a\.mcap: 1 messages on channels that no channel "
                                          r"record declares; the file is malformed"):
        ingest([tmp_path / "a.mcap"], None)
