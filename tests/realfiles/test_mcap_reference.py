"""The MCAP reader against the ``mcap`` library, on every real MCAP file.

The corpus's MCAP files (the conformance variants and their JSON nav copies), the
sample ``data_samples/duck_mission.mcap`` and the MCAP storage file of the ROS 2 bag
(which the corpus lists as a bag folder) are read by cptlogs' scanner
(:meth:`~cptlogs.ingest.mcapscan.RecordScanner.messages`, what the reader ingests)
and by the library's :class:`~mcap.stream_reader.StreamReader`, which decompresses
chunks itself: both must give the same messages (topic, log time, publish time,
sequence, data bytes) in the same order.  ``make_reader(...).iter_messages()`` is
not the reference: mcap 1.6.0 raises ``KeyError: 1`` on the valid
``TenMessages-ch-chx-mx-st-sum-zstd.mcap``.

Each file is also cut at every boundary of its top-level records (walked here by
opcode and length): the reader marks it complete exactly when it ends with its
footer record and closing magic, and a cut copy keeps every message of the records
before the cut.  The duck mission's cuts are ingested whole by
``tests/cptlogs/ingest/test_mcap_damage.py`` instead (here they would take most of
the module's time).
"""

import io
import os
import struct
from datetime import UTC, datetime
from pathlib import Path

import pytest
from corpus import DATA, of_kind
from mcap.exceptions import EndOfFile
from mcap.records import Channel, Footer, Message
from mcap.stream_reader import StreamReader

from cptlogs.ingest import ingest
from cptlogs.ingest.mcap import McapScan
from cptlogs.ingest.mcapscan import MAGIC, RecordScanner, read_summary

ROOT = DATA.parent.parent
CORPUS = of_kind("mcap")
DUCK = ROOT / "data_samples" / "duck_mission.mcap"
FILES = sorted([e.path for e in CORPUS] + [DUCK, *(DATA / "rosbags").rglob("*.mcap")])
WALKED = [p for p in FILES if p != DUCK]
JSON_NAV = [e for e in CORPUS if e.path.parent.name == "json-nav"]
NAV_PROFILE = DATA / "mcap-conformance" / "json-nav" / "profile.toml"
NAV_START_NS = int(datetime(2026, 1, 1, tzinfo=UTC).timestamp()) * 10**9
FOOTER = 0x02

def _ids(paths: list[Path]) -> list[str]:
    return [p.relative_to(ROOT).as_posix() for p in paths]


MessageFacts = tuple[str, int, int, int, bytes]


def library_messages(data: bytes) -> tuple[list[MessageFacts], bool]:
    """The messages of ``data`` by the mcap library, and whether it ends with the footer
    record and closing magic.  A file cut short ends the library's stream with an
    error: the messages of the whole records before it are kept."""
    topics: dict[int, str] = {}
    out, footer = [], False
    try:
        for record in StreamReader(io.BytesIO(data), skip_magic=False).records:
            if isinstance(record, Channel):
                topics.setdefault(record.id, record.topic)
            elif isinstance(record, Message):
                out.append((topics[record.channel_id], record.log_time, record.publish_time,
                            record.sequence, record.data))
            elif isinstance(record, Footer):
                footer = True
    except EndOfFile:
        footer = False
    return out, footer and data.endswith(MAGIC)


def scanner_messages(f: io.BufferedReader | io.BytesIO, size: int
                     ) -> tuple[list[MessageFacts], RecordScanner]:
    """The messages cptlogs' scanner yields, with the scanner (its damage and footer)."""
    assert f.read(len(MAGIC)) == MAGIC
    scanner = RecordScanner(f, size, read_summary(f, size))
    out = [(channel.topic, log_time, publish_time, sequence, data)
           for channel, sequence, log_time, publish_time, data
           in (m for m in scanner.messages() if type(m) is tuple)]
    return out, scanner


def record_ends(data: bytes) -> list[int]:
    """Where each top-level record ends, from the opening magic to the footer record."""
    pos, out = len(MAGIC), [len(MAGIC)]
    while pos < len(data) - len(MAGIC):
        op, length = struct.unpack_from("<BQ", data, pos)
        pos += 9 + length
        out.append(pos)
        if op == FOOTER:
            break
    return out


@pytest.mark.parametrize("path", FILES, ids=_ids(FILES))
def test_scanner_yields_the_library_messages(path: Path):
    data = path.read_bytes()
    expected, finished = library_messages(data)
    assert finished
    with open(path, "rb") as f:
        got, scanner = scanner_messages(f, os.fstat(f.fileno()).st_size)
    assert got == expected
    assert not scanner.damage and not scanner.orphans and scanner.ends_with_footer


@pytest.mark.parametrize("path", WALKED, ids=_ids(WALKED))
def test_complete_exactly_with_footer_and_closing_magic(path: Path, tmp_path: Path):
    """The file and its copies cut at each record boundary, through the reader's own scan:
    no note (complete) only for the file that ends with its footer and closing magic."""
    data = path.read_bytes()
    ends = record_ends(data)
    assert ends[-1] == len(data) - len(MAGIC)
    cut = tmp_path / path.name
    for end in [*ends, len(data)]:
        cut.write_bytes(data[:end])
        expected, finished = library_messages(data[:end])
        assert finished == (end == len(data))
        scan = McapScan(cut, [])
        scan.run(None)
        notes, _ = scan.notes()
        assert (not notes) == finished, (end, notes)
        assert sum(scan.counts.values()) == len(expected), end


@pytest.mark.parametrize("entry", JSON_NAV, ids=[e.rel for e in JSON_NAV])
def test_json_nav_variant_gives_its_ten_nav_rows(entry):
    """x = i, y = 2 i at 0.1 s intervals from 2026-01-01T00:00:00Z, complete."""
    result = ingest([entry.path], None, profile=NAV_PROFILE)
    nav = result.mission.nav
    times = nav["time"].astype("int64").tolist()
    assert times == [NAV_START_NS + i * 10**8 for i in range(10)]
    assert nav["x_m"].tolist() == [float(i) for i in range(10)]
    assert nav["y_m"].tolist() == [2.0 * i for i in range(10)]
    assert result.mission.meta.provenance[0].complete is True
