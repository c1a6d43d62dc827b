"""The PD0 ensemble scan on the real files and on copies with garbage, gaps and blocks."""

import struct
from pathlib import Path

import numpy as np
import pytest

from cptlogs.errors import IngestError
from cptlogs.ingest.pd0scan import dropping, intact_bytes, layout, lone_data_types, read_layout

ADCP = Path(__file__).parents[2] / "data" / "adcp"  # real files, see its README.md
BEAM = (ADCP / "RDI_test01.000").read_bytes()  # 22 ensembles of 872 + 2 bytes, then a cut one
SIZE = 874


def scan(data: bytes):
    return layout(np.frombuffer(data, dtype=np.uint8).copy())


def walk(data: bytes) -> list[tuple[int, int]]:
    """Independently: [start, end) of the back-to-back ensembles whose checksum matches."""
    out, pos = [], 0
    while pos + 4 <= len(data) and data[pos:pos + 2] == b"\x7f\x7f":
        length = struct.unpack_from("<H", data, pos + 2)[0]
        if pos + length + 2 > len(data):
            break
        assert sum(data[pos:pos + length]) & 0xFFFF == struct.unpack_from("<H", data,
                                                                           pos + length)[0]
        out.append((pos, pos + length + 2))
        pos += length + 2
    return out


@pytest.mark.parametrize(("name", "count", "cut_at"), [
    ("RDI_test01.000", 22, 19228), ("RDI_withBT.000", 1721, 999901),
    ("winriver01.PD0", 262, None), ("winriver02.PD0", 75, None),
    ("RiverPro_test01.PD0", 273, None), ("vmdas01_wh.ENX", 3713, 3000104),
])
def test_real_files(name, count, cut_at):
    data, found = read_layout(ADCP / name)
    assert found.ensembles.tolist() == [list(span) for span in walk(data.tobytes())]
    assert len(found.ensembles) == count and found.cut_at == cut_at
    assert len(found.damaged) == 0 and found.other_blocks == 0
    assert found.damaged_ensembles == 0


def test_ensembles_with_many_data_types_are_intact():
    """WinRiver II ensembles of 19-68 data types (one 0x2022 block per NMEA sentence)."""
    data, found = read_layout(ADCP / "winriver02.PD0")
    types = data[found.ensembles[:, 0] + 5]
    assert types.min() == 19 and types.max() == 68
    lengths = found.ensembles[:, 1] - found.ensembles[:, 0]
    assert lengths.min() == 3766 + 2 and lengths.max() == 7293 + 2


def test_a_file_cut_inside_a_0x7f79_block_loses_no_ensemble():
    data, found = read_layout(ADCP / "RDI_7f79_2.000")
    assert len(found.ensembles) == 2 and found.other_blocks == 1230
    assert found.cut_at == 100316 and found.cut_block and len(found.damaged) == 0
    assert data[100316:100318].tobytes() == b"\x7f\x79"
    assert 100316 + struct.unpack_from("<H", data.tobytes(), 100318)[0] + 2 > len(data)


def test_garbage_between_ensembles_is_one_damaged_stretch():
    data = BEAM[:3 * SIZE] + b"\x7f\x7f" + bytes(98) + BEAM[3 * SIZE:]
    found = scan(data)
    assert found.damaged.tolist() == [[3 * SIZE, 3 * SIZE + 100]]
    assert len(found.ensembles) == 22 and found.damaged_ensembles == 1
    assert found.cut_at == 19228 + 100


def test_zeroed_ensembles_count_by_length():
    data = bytearray(BEAM)
    data[5 * SIZE:8 * SIZE] = bytes(3 * SIZE)
    found = scan(bytes(data))
    assert found.damaged.tolist() == [[5 * SIZE, 8 * SIZE]]
    assert len(found.ensembles) == 19 and found.damaged_ensembles == 3
    assert found.damage_text() == f"{5 * SIZE}-{8 * SIZE - 1}"


@pytest.mark.parametrize("byte", [0, 1, 2, 3, 5, 6, 300, 871, 872, 873])
def test_a_flip_anywhere_in_an_ensemble_drops_just_it(byte):
    data = bytearray(BEAM)
    data[4 * SIZE + byte] ^= 0x04
    found = scan(bytes(data))
    assert found.damaged.tolist() == [[4 * SIZE, 5 * SIZE]]
    assert len(found.ensembles) == 21 and found.cut_at == 19228


def test_7f79_blocks_are_skipped():
    block = b"\x7f\x79\x0a\x00" + bytes(8)
    found = scan(block + BEAM[:2 * SIZE] + block + BEAM[2 * SIZE:])
    assert found.other_blocks == 2 and len(found.damaged) == 0
    assert found.ensembles[0].tolist() == [12, 12 + SIZE]


def test_cut_inside_a_header():
    found = scan(BEAM[:2 * SIZE + 3])
    assert len(found.ensembles) == 2 and found.cut_at == 2 * SIZE and len(found.damaged) == 0


def test_nothing_intact():
    found = scan(b"\x7f\x7f" + bytes(range(256)) * 4)
    assert len(found.ensembles) == 0 and found.damaged.tolist() == [[0, 1026]]
    assert found.damaged_ensembles == 1
    empty = scan(b"")
    assert len(empty.ensembles) == 0 and len(empty.damaged) == 0 and empty.cut_at is None


def test_many_stretches_are_summarised():
    data = bytearray(BEAM)
    for i in range(0, 14, 2):
        data[i * SIZE + 100] ^= 1
    found = scan(bytes(data))
    assert found.damaged_ensembles == 7
    assert found.damage_text().endswith(f"{8 * SIZE}-{9 * SIZE - 1} and 2 more")


def test_intact_bytes_round_trip():
    data = bytearray(BEAM)
    data[7 * SIZE + 10] ^= 0x80
    array = np.frombuffer(bytes(data), dtype=np.uint8).copy()
    clean = intact_bytes(array, layout(array))
    assert len(clean) == 21 * SIZE
    again = scan(clean)
    assert len(again.ensembles) == 21 and len(again.damaged) == 0 and again.cut_at is None
    assert clean == BEAM[:7 * SIZE] + BEAM[8 * SIZE:22 * SIZE]


def test_unreadable_file(tmp_path):
    with pytest.raises(IngestError, match=r"cannot read .*missing.000"):
        read_layout(tmp_path / "missing.000")


def test_lone_data_types_and_dropping():
    data, found = read_layout(ADCP / "winriver01.PD0")  # 34 ensembles also hold GPS types
    assert not lone_data_types(data, found).any()
    changed = bytearray(BEAM)
    correlation = 3 * SIZE + struct.unpack_from("<H", changed, 3 * SIZE + 6 + 2 * 3)[0]
    assert changed[correlation:correlation + 2] == b"\x00\x02"
    changed[correlation + 1] = 0x22  # data type 0x0200 of ensemble 4 becomes 0x2200 (+0x20)
    low = next(i for i in range(correlation + 2, 4 * SIZE) if changed[i] >= 0x20)
    changed[low] -= 0x20  # the two errors cancel in the checksum
    array = np.frombuffer(bytes(changed), dtype=np.uint8).copy()
    found = layout(array)
    assert len(found.ensembles) == 22
    lone = lone_data_types(array, found)
    assert np.flatnonzero(lone).tolist() == [3]
    found = dropping(found, lone)
    assert len(found.ensembles) == 21 and found.damaged.tolist() == [[3 * SIZE, 4 * SIZE]]
