"""The complete part of a growing file: lines, MCAP records, PD0 ensembles."""

import io
import struct
from pathlib import Path

import pytest
from mcap.exceptions import EndOfFile
from mcap.records import Message, Metadata
from mcap.stream_reader import StreamReader

from cptlogs.watch.framing import (
    MCAP_MAGIC,
    Framer,
    LineFramer,
    McapFramer,
    Pd0Framer,
    framer_for,
)

DUCK = Path(__file__).parents[3] / "data_samples" / "duck_mission.mcap"
WINRIVER = Path(__file__).parents[2] / "data" / "adcp" / "winriver01.PD0"


def test_lines_end_at_the_last_newline():
    framer = LineFramer()
    assert framer.complete(b"a b\nc d\ne f") == 8
    assert framer.complete(b"no newline yet") == 0
    assert framer.complete(b"") == 0


def _record_ends(data: bytes) -> list[int]:
    """Every top-level record's end, walked by hand from the MCAP specification's
    layout (opcode, uint64 length, body), after the magic."""
    ends, at = [], len(MCAP_MAGIC)
    while at < len(data) - len(MCAP_MAGIC):
        (length,) = struct.unpack_from("<Q", data, at + 1)
        at += 9 + length
        ends.append(at)
    return ends


def test_mcap_complete_part_ends_on_a_record_boundary_whatever_the_cut():
    data = DUCK.read_bytes()
    ends = _record_ends(data)
    for cut in (0, 5, 8, 9, 20, ends[0], ends[0] + 1, ends[3] - 1, ends[3], len(data) - 9,
                len(data) - 1):
        n = McapFramer().complete(data[:cut])
        before = [e for e in [8, *ends[:-1]] if e <= cut]
        assert n == (max(before) if before else 0), cut
    assert McapFramer().complete(data) == len(data)  # footer and closing magic


def test_mcap_complete_part_reads_as_whole_records():
    data = DUCK.read_bytes()
    cut = McapFramer().complete(data[:700_000])
    records = []
    with pytest.raises(EndOfFile):  # the reference reader reads to the cut, then finds no more
        for record in StreamReader(io.BytesIO(data[:cut])).records:
            records.append(record)
    assert sum(isinstance(r, Message) for r in records) > 1000 and cut < 700_000
    assert any(isinstance(r, Metadata) and r.name == "cpt" for r in records)


def test_mcap_framer_holds_back_a_record_cut_in_its_length():
    framer = McapFramer()
    head = MCAP_MAGIC + bytes([0x01]) + struct.pack("<Q", 4)[:3]
    assert framer.complete(head) == len(MCAP_MAGIC)


def test_mcap_damaged_length_passes_the_rest_through():
    framer = McapFramer()
    data = MCAP_MAGIC + bytes([0x05]) + struct.pack("<Q", 1 << 40) + b"xx"
    assert framer.complete(data) == len(data)


def _ensembles(data: bytes) -> list[int]:
    """Ensemble ends from each ensemble's own length field (bytes 2-3, little-endian,
    the checksum's two bytes after)."""
    ends, at = [], 0
    while at + 4 <= len(data) and data[at:at + 2] == b"\x7f\x7f":
        (length,) = struct.unpack_from("<H", data, at + 2)
        at += length + 2
        ends.append(at)
    return ends


@pytest.mark.parametrize("cut", [3, 700, 5000, 12345, 100_000])
def test_pd0_complete_part_is_whole_ensembles(cut):
    data = WINRIVER.read_bytes()
    ends = _ensembles(data)
    assert ends[-1] == len(data)
    n = Pd0Framer().complete(data[:cut])
    assert n == max([0, *(e for e in ends if e <= cut)])


def test_framer_chosen_by_content():
    assert isinstance(framer_for(DUCK.read_bytes()[:16], "a.log"), McapFramer)
    assert isinstance(framer_for(WINRIVER.read_bytes()[:16], "a.txt"), Pd0Framer)
    assert isinstance(framer_for(b"%% LOGSTART 1.0\n", "a.alog"), LineFramer)
    assert type(framer_for(b"\x1f\x8b\x08\x00" + bytes(12), "a.alog.gz")) is Framer
    assert framer_for(b"\x89MC", "a.mcap") is None  # too few bytes to tell
    assert framer_for(b"time,x", "nav.csv") is None
