"""The PD0 reader's own decoding: which files it declines, and that the reader uses it.

A real file (``RDI_withBT.000``, ``vmdas01_wh.ENX``) with one byte of one ensemble
changed and its checksum made good again, so the ensemble stays intact: a fixed leader
that differs from the others, a clock or a GPS date that is not a date make the
decoder decline the file (DOLfYN then decodes it).  Values against DOLfYN:
``tests/realfiles/test_pd0_decode.py``.
"""

import struct
from pathlib import Path

import numpy as np
import pytest

import cptlogs.ingest.pd0 as pd0
from cptlogs.ingest.pd0decode import decode, takes_none
from cptlogs.ingest.pd0scan import layout

DATA = Path(__file__).resolve().parents[2] / "data" / "adcp"
WITH_BT, VMDAS = DATA / "RDI_withBT.000", DATA / "vmdas01_wh.ENX"
ENSEMBLES = 40


def first_ensembles(path: Path, start: int = 0) -> bytearray:
    """``ENSEMBLES`` ensembles of ``path`` from its ``start``-th on."""
    data = np.fromfile(path, dtype=np.uint8)
    spans = layout(data).ensembles
    return bytearray(data[spans[start, 0]:spans[start + ENSEMBLES - 1, 1]].tobytes())


def block(raw: bytearray, ensemble: int, index: int) -> tuple[int, int]:
    """Where ``ensemble``'s start and its ``index``-th data block lie."""
    start = 0
    for _ in range(ensemble):
        start += struct.unpack_from("<H", raw, start + 2)[0] + 2
    return start, start + struct.unpack_from("<H", raw, start + 6 + 2 * index)[0]


def changed(raw: bytearray, ensemble: int, index: int, *bytes_set: tuple[int, int]
            ) -> np.ndarray:
    """``raw`` with bytes of a block set (offset, value), its checksum made good."""
    out = bytearray(raw)
    start, at = block(out, ensemble, index)
    for offset, value in bytes_set:
        out[at + offset] = value
    length = struct.unpack_from("<H", out, start + 2)[0]
    struct.pack_into("<H", out, start + length, sum(out[start:start + length]) & 0xFFFF)
    return np.frombuffer(bytes(out), dtype=np.uint8)


def decoded(data: np.ndarray):
    found = layout(data)
    assert len(found.ensembles) == ENSEMBLES and not len(found.damaged)
    return decode(data, found)


def test_the_unchanged_part_is_decoded():
    for path in (WITH_BT, VMDAS):
        assert decoded(np.frombuffer(bytes(first_ensembles(path)), dtype=np.uint8)) is not None


@pytest.mark.parametrize(("what", "index", "bytes_set"), [
    ("beam coordinates", 0, [(25, 0x07)]),
    ("another cell count", 0, [(9, 16)]),
    ("another cell size", 0, [(12, 7)]),
    ("another firmware", 0, [(2, 50)]),
    ("a month 13", 1, [(59, 13)]),  # firmware 51.41: the Y2K clock, bytes 57-64
    ("an hour 24", 1, [(61, 24)]),
    ("a 31 February", 1, [(59, 2), (60, 31)]),
])
def test_one_ensemble_unlike_the_others_declines_the_file(what, index, bytes_set):
    raw = first_ensembles(WITH_BT)
    assert decoded(changed(raw, 10, index, *bytes_set)) is None, what


def test_a_gps_date_that_is_not_one_declines_the_file():
    raw = first_ensembles(VMDAS)
    nav = next(i for i in range(raw[5]) if struct.unpack_from(
        "<H", raw, block(raw, 0, i)[1])[0] == 0x2000)
    assert decoded(changed(raw, 7, nav, (3, 0))) is None  # month 0


def test_an_unknown_data_type_declines_the_file_and_a_file_of_them_takes_none():
    raw = first_ensembles(WITH_BT)
    data = changed(raw, 3, 2, (1, 0x77))  # the velocity block's ID: 0x7700
    assert decoded(data) is None
    assert not takes_none(data, layout(data))  # the other ensembles are taken alone


def test_the_reader_decodes_a_taken_file_without_dolfyn(tmp_path, monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("DOLfYN called")

    part = tmp_path / "part.ENX"
    part.write_bytes(bytes(first_ensembles(VMDAS)))
    monkeypatch.setattr(pd0, "dolfyn_read", refuse)
    found = pd0.read_ensembles(part)
    assert len(found.profile.time_ns) == ENSEMBLES and found.order.local
    with pytest.raises(AssertionError, match="DOLfYN called"):
        pd0.read_ensembles(DATA / "winriver02.PD0")


def test_a_file_dolfyn_decodes_with_ensembles_taken_alone_is_not_read_by_windows(tmp_path):
    """One ensemble in beam coordinates: DOLfYN decodes the file, while a part without
    that ensemble would be decoded here, otherwise; so a watch reads it whole."""
    raw = first_ensembles(WITH_BT, 900)  # the first ones have no valid cell
    mixed, plain = tmp_path / "mixed.000", tmp_path / "plain.000"
    mixed.write_bytes(changed(raw, 10, 0, (25, 0x07)).tobytes())
    plain.write_bytes(bytes(raw))
    assert pd0.read_ensembles(plain).order.local
    order = pd0.read_ensembles(mixed).order
    assert not order.local and order.ordered


def test_a_single_ensemble_it_takes_is_read(tmp_path):
    """DOLfYN decodes files of two ensembles or more; one the own decoding takes is read
    alone."""
    one = tmp_path / "one.000"
    data = np.frombuffer(bytes(first_ensembles(WITH_BT, 900)), dtype=np.uint8)
    one.write_bytes(data[:layout(data).ensembles[0, 1]].tobytes())
    found = pd0.read_ensembles(one)
    assert len(found.profile.time_ns) == 1 and len(found.flow.flow) == 1
