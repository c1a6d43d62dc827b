"""The RDI PD0 reader on the real ADCP files, and on copies patched or damaged byte by byte."""

import functools
import logging
import struct
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from cptlogs.cli.main import cli
from cptlogs.dataset.mission import Mission
from cptlogs.dataset.validate import validate
from cptlogs.errors import IngestError, MissingExtraError, ProfileError
from cptlogs.geo import LocalFrame
from cptlogs.ingest import ingest
from cptlogs.ingest.adcp import (
    average_cells,
    cells_to_use,
    parse_bins,
    sidelobe_limit_m,
    spike_cells,
)
from cptlogs.ingest.pd0 import Pd0Reader, good_cells
from cptlogs.ingest.profile import FlowSpec, Profile
from cptlogs.ingest.source import InputData
from tests.conftest import CLI_MAIN

ADCP = Path(__file__).parents[2] / "data" / "adcp"  # real files, see its README.md
BEAM = ADCP / "RDI_test01.000"  # beam coordinates, no bottom track
WITH_BT = ADCP / "RDI_withBT.000"  # earth coordinates, bottom track
WINRIVER = ADCP / "winriver01.PD0"  # ship coordinates, bottom track, GPS


@functools.cache
def read(path: Path, bins: str | None = None, reference: str = "auto") -> InputData:
    profile = Profile(flow=FlowSpec(bins=bins, reference=reference))
    return Pd0Reader().read(path, profile, None)


def speeds(flow: pd.DataFrame) -> np.ndarray:
    return np.hypot(flow["east_mps"], flow["north_mps"]).to_numpy()


def coherence(flow: pd.DataFrame) -> float:
    """Length of the mean unit vector of the flow directions: 1 = all one direction."""
    s = speeds(flow)
    return float(np.hypot(np.mean(flow["east_mps"] / s), np.mean(flow["north_mps"] / s)))


def note(data: InputData, text: str) -> str:
    found = [n for n in data.notes if text in n]
    assert found, f"no note with {text!r} in {data.notes}"
    return found[0]


# --- PD0 bytes, for patched copies (RDI "WorkHorse Commands and Output Data Format") ------

def ensembles(data: bytes) -> list[tuple[int, int]]:
    """(start, length without checksum) of every complete ensemble."""
    out, pos = [], 0
    while pos + 4 <= len(data):
        length = struct.unpack_from("<H", data, pos + 2)[0]
        if pos + length + 2 > len(data):
            break
        out.append((pos, length))
        pos += length + 2
    return out


def block(data: bytearray, start: int, type_id: int) -> int:
    """Start of the data type ``type_id`` (0x0000 fixed leader, 0x0080 variable leader, ...)."""
    for i in range(data[start + 5]):
        offset = start + struct.unpack_from("<H", data, start + 6 + 2 * i)[0]
        if struct.unpack_from("<H", data, offset)[0] == type_id:
            return offset
    raise KeyError(type_id)


def patched(src: Path, dst: Path, edit: Callable[[bytearray, int, int], None]) -> Path:
    """A copy of ``src`` with ``edit(data, start, index)`` run on each ensemble; checksums fixed."""
    data = bytearray(src.read_bytes())
    for index, (start, length) in enumerate(ensembles(data)):
        edit(data, start, index)
        struct.pack_into("<H", data, start + length, sum(data[start:start + length]) & 0xFFFF)
    dst.write_bytes(bytes(data))
    return dst


N_BEAMS = 4


def cell_offset(data: bytearray, start: int, type_id: int, cell: int, size: int) -> int:
    """Byte of beam 1 of 0-based ``cell`` in a per-cell data type of ``size`` bytes per beam."""
    return block(data, start, type_id) + 2 + cell * N_BEAMS * size


# --- the real files -------------------------------------------------------------------

@pytest.mark.parametrize(("path", "complete", "ensembles_read"), [
    (BEAM, False, 22), (WITH_BT, False, 1721), (WINRIVER, True, 262),
])
def test_provenance_and_counts(path, complete, ensembles_read):
    data = read(path)
    prov = data.provenance[0]
    assert (prov.format, prov.complete, prov.messages) == ("pd0", complete, ensembles_read)
    assert prov.file == str(path) and len(prov.sha256) == 64
    assert len(ensembles(path.read_bytes())) >= ensembles_read
    if not complete:  # README: 20000 and 1000000 bytes, cut inside the last ensemble
        assert "file ends inside an ensemble" in note(data, "ends inside")


@pytest.mark.parametrize("path", [BEAM, WITH_BT, WINRIVER])
def test_flow_is_a_valid_raw_stream(path):
    flow = read(path).streams["flow"]
    assert list(flow.columns) == ["time_ns", "east_mps", "north_mps", "reference"]
    assert set(flow["reference"]) == {"none" if path == BEAM else "bottom-track"}
    assert flow["time_ns"].dtype == np.int64
    assert np.isfinite(flow[["east_mps", "north_mps"]].to_numpy()).all()
    assert (np.diff(flow["time_ns"]) > 0).all()
    assert speeds(flow).max() < 5.0  # no sentinel (-32.768) or wild value survives


def test_beam_file_rotated_to_earth():
    # A Workhorse at 215 m in beam coordinates; README: 22 ensembles of 2 Hz pings.
    flow = read(BEAM).streams["flow"]
    assert len(flow) == 22
    assert np.median(np.diff(flow["time_ns"])) == 500_000_000
    assert pd.Timestamp(flow["time_ns"].iloc[0], tz="UTC") == pd.Timestamp("2011-02-10T18:00Z")
    # One steady current: speed ~0.9 m/s toward the south-east, all in one direction.
    assert 0.7 < speeds(flow).mean() < 1.1
    assert coherence(flow) > 0.95
    assert (flow["east_mps"] > 0).all() and (flow["north_mps"] < 0).all()


def test_bottom_track_sign_against_gps():
    """Removing the bottom track must add the boat's own velocity, which GPS measures."""
    on, off = read(WINRIVER, reference="bottom-track"), read(WINRIVER, reference="none")
    nav = on.streams["nav"]
    frame = LocalFrame(float(nav["lat"].iloc[0]), float(nav["lon"].iloc[0]))
    x, y = frame.to_xy(nav["lat"].to_numpy(), nav["lon"].to_numpy())
    t_s = nav["time_ns"].to_numpy() / 1e9
    gps = np.array([np.gradient(x, t_s), np.gradient(y, t_s)])  # boat over ground, m/s
    assert on.streams["flow"]["time_ns"].equals(off.streams["flow"]["time_ns"])
    t_flow = on.streams["flow"]["time_ns"].to_numpy() / 1e9
    boat = [np.interp(t_s, t_flow, on.streams["flow"][c] - off.streams["flow"][c])
            for c in ("east_mps", "north_mps")]
    boat = np.array(boat)
    ratio = np.hypot(*boat).mean() / np.hypot(*gps).mean()
    cos = (boat * gps).sum(axis=0) / (np.hypot(*boat) * np.hypot(*gps))
    assert 0.9 < ratio < 1.1  # ~1.9 m/s both ways
    # Same direction up to the compass error (~21 deg); the wrong sign would give ~180 deg.
    assert np.median(cos) > np.cos(np.radians(35))
    # The corrected current is slower than the boat and keeps one direction (a tidal flow).
    current = on.streams["flow"]
    assert 0.3 < speeds(current).mean() < 1.0
    assert coherence(current) > 0.7
    assert speeds(off.streams["flow"]).mean() > 1.5  # relative to the boat: boat motion inside


def test_with_bt_speeds_plausible_for_a_coastal_site():
    data = read(WITH_BT)
    flow = data.streams["flow"]
    assert 0.1 < speeds(flow).mean() < 0.5
    assert np.percentile(speeds(flow), 99) < 1.0
    assert coherence(flow) > 0.8
    # The first ~500 ensembles hold no valid cell (instrument not yet in the water).
    assert "809 of 1721 ensembles dropped: no good cell" in note(data, "no good cell")
    assert "901 bottom-track; 11 without a reference dropped" in note(data, "reference 'auto'")
    assert len(flow) == 1721 - 809 - 11


def test_winriver_gps_nav_and_utc_clock():
    data = read(WINRIVER)
    nav = data.streams["nav"]
    assert list(nav.columns) == ["time_ns", "lat", "lon"] and len(nav) == 34
    assert nav["lat"].between(44.91, 44.93).all() and nav["lon"].between(-67.0, -66.98).all()
    # The ADCP clock ran on local time (UTC-4) plus 26 s; the GPS gives UTC.
    assert "+14425.92 s" in note(data, "GPS UTC minus ADCP clock")
    first = pd.Timestamp(data.streams["flow"]["time_ns"].iloc[0], tz="UTC")
    assert first == pd.Timestamp("2017-04-05T12:09:44.64Z")
    assert data.fallback == frozenset({"nav"})


def test_winriver_notes_compare_gps_and_bottom_track():
    text = note(read(WINRIVER), "GPS vs bottom track")
    assert "over 34 ensembles that have both" in text
    assert "1.97 m/s (GPS), 1.92 m/s (-bottom track)" in text
    assert "-21.4 deg" in text


def test_reference_none_and_a_reference_the_file_lacks():
    assert "ensembles 262 none" in note(read(WINRIVER, reference="none"), "reference 'none'")
    with pytest.raises(IngestError, match=r"RDI_test01.000: \[flow\] reference = 'bottom-track' "
                                          r"but the file has no bottom-track velocity") as err:
        read(BEAM, reference="bottom-track")
    assert err.value.option == "reference"
    with pytest.raises(IngestError, match=r"reference = 'gps' but the file has no GPS velocity"):
        read(WITH_BT, reference="gps")


# --- bins -----------------------------------------------------------------------------

def test_bins_cells_and_metres_agree():
    # RDI_test01 cells are 0.5 m: cell centres 2.0, 2.5, 3.0 m are cells 1-3.
    cells = read(BEAM, bins="1-3").streams["flow"]
    metres = read(BEAM, bins="2.0m-3.0m").streams["flow"]
    pd.testing.assert_frame_equal(cells, metres)
    singles = [read(BEAM, bins=str(i)).streams["flow"] for i in (1, 2, 3)]
    mean_east = sum(s["east_mps"] for s in singles) / 3  # all three cells good here
    np.testing.assert_allclose(cells["east_mps"], mean_east, rtol=1e-6)
    assert "bins: '1-3'; used cells 1-3 (2.00-3.00 m)" in note(read(BEAM, bins="1-3"), "bins")
    far = read(BEAM, bins="30-36").streams["flow"]
    assert not np.allclose(far["east_mps"].to_numpy()[:5], cells["east_mps"].to_numpy()[:5])


def test_default_bins_are_the_first_good_cells():
    text = note(read(BEAM), "bins")
    assert "bins: default, the first 3 good cells" in text
    default, cells = read(BEAM).streams["flow"], read(BEAM, bins="1-3").streams["flow"]
    pd.testing.assert_frame_equal(default, cells)


@pytest.mark.parametrize(("text", "cells"), [
    ("2", (2, 2)), ("1-3", (1, 3)), (" 4 - 6 ", (4, 6)),
])
def test_parse_bins_cells(text, cells):
    selection = parse_bins(text)
    assert (selection.first_cell, selection.last_cell) == cells


@pytest.mark.parametrize(("text", "metres"), [
    ("2.0m-4.5m", (2.0, 4.5)), ("2-4.5m", (2.0, 4.5)), ("3m - 3m", (3.0, 3.0)),
])
def test_parse_bins_metres(text, metres):
    selection = parse_bins(text)
    assert (selection.min_range_m, selection.max_range_m) == metres


@pytest.mark.parametrize("text", ["0-2", "3-1", "a", "2m-1m", "1.5", "2.0m-4.5", "-3", ""])
def test_parse_bins_rejects(text):
    with pytest.raises(ProfileError, match=r"\[flow\] bins = .*: expected cell numbers"):
        parse_bins(text)


def test_bins_selecting_no_cell():
    with pytest.raises(IngestError, match=r"bins = '40-45' selects no cell; the file has "
                                          r"cells 1-36 at 2.00-19.50 m"):
        read(BEAM, bins="40-45")


# --- the quality screen, on hand-made arrays and on patched files ---------------------

def test_good_cells_beam_and_earth():
    vel = np.zeros((4, 3, 2))
    vel[1, 0, 0] = np.nan  # cell 1, ensemble 1: a missing component
    vel[2, 1, 1] = -32.768  # cell 2, ensemble 2: the RDI sentinel
    pg = np.full((4, 3, 2), 100)
    pg[3, 2, 0] = 40  # cell 3, ensemble 1: one beam below 50 %
    beam = good_cells(vel, pg, "beam")
    assert beam.tolist() == [[False, True], [True, False], [False, True]]
    # Earth coordinates: fields 1 (3-beam) + 4 (4-beam solutions) are the good share.
    pg_earth = np.zeros((4, 3, 2))
    pg_earth[3] = 100
    pg_earth[3, 2, 1], pg_earth[0, 2, 1] = 20, 30  # 20 % 4-beam + 30 % 3-beam = 50 %: good
    pg_earth[3, 0, 1] = 49
    earth = good_cells(vel, pg_earth, "earth")
    assert earth.tolist() == [[False, False], [True, False], [True, True]]
    # No percent-good data in the file: only missing values and sentinels count.
    assert good_cells(vel, None, "earth").tolist() == [[False, True], [True, False], [True, True]]


def test_sidelobe_limit():
    dist = np.array([[10.0, 0.0], [12.0, 0.0], [11.0, 0.0], [0.0, 0.0]])
    limit = sidelobe_limit_m(dist, 20.0)
    assert limit[0] == pytest.approx(10.0 * np.cos(np.radians(20.0)))
    assert limit[1] == np.inf


def test_first_good_cells_and_average():
    good = np.array([[False, True], [True, True], [True, False], [True, True], [True, True]])
    use = cells_to_use(good, None)
    assert use.tolist() == [[False, True], [True, True], [True, False], [True, True],
                            [False, False]]
    component = np.arange(10.0).reshape(5, 2)
    np.testing.assert_allclose(average_cells(component, use), [(2 + 4 + 6) / 3, (1 + 3 + 7) / 3])
    none = np.zeros((5, 2), bool)
    assert np.isnan(average_cells(component, none)).all()


def test_spike_cells():
    # One ensemble, 6 cells: cell 3 is 2 m/s off the median 0.6 of cells 1-5; cell 5 (1.6)
    # is the median of its own window (2.6, 0.6, 1.6); cell 6 is bad at first.
    east = np.array([[0.5], [0.6], [2.6], [0.6], [1.6], [9.0]])
    north = np.zeros_like(east)
    good = np.array([[True], [True], [True], [True], [True], [False]])
    assert spike_cells(east, north, good)[:, 0].tolist() == [False, False, True, False, False,
                                                             False]
    east[5, 0], good[5, 0] = 9.0, True  # 9 m/s vs the median 1.6 of cells 4-6: a spike
    assert spike_cells(east, north, good)[:, 0].tolist() == [False, False, True, False, False,
                                                             True]
    north[0, 0] = 1.2  # 1.2 m/s north of its neighbours: below the 1.5 m/s limit
    assert not spike_cells(east, north, good)[0, 0]


def test_spikes_on_the_real_files():
    assert note(read(WINRIVER), "spike cells").startswith(f"{WINRIVER}: 515 spike cells")
    assert note(read(WITH_BT), "spike cells").startswith(f"{WITH_BT}: 0 spike cells")
    # Without the screen, 3-beam spikes of 5-6 m/s reach the first cells of winriver01.
    assert speeds(read(WINRIVER).streams["flow"]).max() < 2.0


def test_sentinel_and_low_percent_good_cells_are_dropped(tmp_path):
    def edit(data: bytearray, start: int, index: int) -> None:
        if index == 0:  # cell 1, beam 2: bad velocity (-32768 mm/s)
            struct.pack_into("<h", data, cell_offset(data, start, 0x0100, 0, 2) + 2, -32768)
        if index == 1:  # cell 1, beam 4: 0 % good
            data[cell_offset(data, start, 0x0400, 0, 1) + 3] = 0

    path = patched(BEAM, tmp_path / "bad.000", edit)
    data = Pd0Reader().read(path, Profile(flow=FlowSpec(bins="1")), None)
    original = read(BEAM, bins="1").streams["flow"]
    assert "2 of 22 ensembles dropped: no good cell" in note(data, "no good cell")
    np.testing.assert_array_equal(data.streams["flow"]["time_ns"], original["time_ns"][2:])
    # With cells 1-2 both ensembles keep cell 2 alone.
    two = Pd0Reader().read(path, Profile(flow=FlowSpec(bins="1-2")), None).streams["flow"]
    np.testing.assert_allclose(two["east_mps"][:2], read(BEAM, bins="2").streams["flow"][
        "east_mps"][:2])


def test_no_heading_is_no_earth_reference(tmp_path):
    def edit(data: bytearray, start: int, index: int) -> None:
        data[block(data, start, 0x0000) + 30] &= ~0x10  # sensor source: no heading sensor
        struct.pack_into("<H", data, block(data, start, 0x0080) + 18, 0)  # heading 0.00 deg

    path = patched(BEAM, tmp_path / "nohead.000", edit)
    with pytest.raises(IngestError, match=r"nohead.000: velocities are in beam coordinates and "
                                          r"the file has no heading"):
        Pd0Reader().read(path, Profile(), None)


# --- detection, damaged input, missing extra ------------------------------------------

def test_sniff_by_content(tmp_path):
    renamed = tmp_path / "adcp_log.bin"
    renamed.write_bytes(WINRIVER.read_bytes())
    reader = Pd0Reader()
    assert reader.sniff(renamed, renamed.read_bytes()[:16])
    assert len(reader.read(renamed, Profile(), None).streams["flow"]) == 262
    assert not reader.sniff(tmp_path / "x.000", b"\x89MCAP0\r\n" + bytes(8))
    assert not reader.sniff(tmp_path / "x.000", b"\x7f\x7f\x10\x00\x00\x07\x05\x00" + bytes(8))
    assert reader.sniff(tmp_path / "x.pd0", b"\x7f\x7f")
    assert not reader.sniff(tmp_path / "x.txt", b"\x7f\x7f")
    assert set(reader.suffixes) == {".000", ".pd0", ".adc"}


def test_not_a_pd0_file(tmp_path):
    path = tmp_path / "junk.000"
    path.write_bytes(b"\x7f\x7f" + bytes(range(256)) * 4)
    with pytest.raises(IngestError, match=r"junk.000: not a readable RDI PD0 file"):
        Pd0Reader().read(path, Profile(), None)


def test_missing_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "mhkit", None)
    with pytest.raises(MissingExtraError, match=r"reading RDI PD0 files needs the optional "
                                                r"package 'mhkit'.*pip install 'cptlogs\[adcp\]'"):
        Pd0Reader().read(BEAM, Profile(), None)


def test_progress_reports_the_file_size():
    sizes = []
    Pd0Reader().read(BEAM, Profile(), sizes.append)
    assert sum(sizes) == BEAM.stat().st_size == 20000


# --- end to end through cptlogs.ingest ------------------------------------------------

def test_ingest_winriver_into_a_valid_mission(tmp_path):
    renamed = tmp_path / "transect.bin"  # recognised by content, not by name
    renamed.write_bytes(WINRIVER.read_bytes())
    out = tmp_path / "M"
    ingest([renamed], out)
    assert validate(out) == []
    mission = Mission.open(out)
    assert len(mission.flow) == 262 and len(mission.nav) == 34
    assert mission.flow["time"].iloc[0] == pd.Timestamp("2017-04-05T12:09:44.64Z")
    assert mission.meta.provenance[0].format == "pd0"
    # The origin is the first GPS fix, so the first nav position is (0, 0) m.
    assert mission.nav["x_m"].iloc[0] == pytest.approx(0.0, abs=1e-6)
    assert mission.nav["lat"].between(44.91, 44.93).all()
    np.testing.assert_allclose(mission.flow["east_mps"], read(WINRIVER).streams["flow"][
        "east_mps"])


# --- damage: single-bit flips in real files keep every intact ensemble ------------------

WINDOW_ENSEMBLES = 15
FLIPS_PER_WINDOW = 10


def window(path: Path, first: int) -> bytes:
    """Ensembles ``first`` .. ``first + WINDOW_ENSEMBLES - 1`` of a real file, to its end if
    they reach the last one (keeping its cut-short tail); a short file whole."""
    data = path.read_bytes()
    spans = ensembles(data)
    last = min(first + WINDOW_ENSEMBLES, len(spans)) - 1
    end = len(data) if last == len(spans) - 1 else spans[last][0] + spans[last][1] + 2
    return data[spans[first][0]:end]


def checksum_ok(data: bytes, spans: list[tuple[int, int]]) -> list[bool]:
    """Per ensemble of the undamaged layout ``spans``: does its checksum still match?"""
    return [sum(data[start:start + length]) & 0xFFFF
            == struct.unpack_from("<H", data, start + length)[0] for start, length in spans]


def is_subsequence(rows: np.ndarray, reference: np.ndarray) -> bool:
    """Every row of ``rows`` appears in ``reference``, exactly and in the same order."""
    remaining = iter(map(tuple, reference))
    return all(row in remaining for row in map(tuple, rows))


@pytest.mark.parametrize(("path", "first", "seed"), [
    (BEAM, 0, 0), (BEAM, 0, 1), (BEAM, 0, 2),  # 22 ensembles and a cut-short one: all of it
    (WITH_BT, 1000, 3), (WITH_BT, 1400, 4), (WITH_BT, 1706, 5),  # the last: to the cut end
    (WINRIVER, 0, 6), (WINRIVER, 120, 7), (WINRIVER, 247, 8),  # the last: to the clean end
])
def test_single_bit_flips_keep_every_intact_ensemble(tmp_path, path, first, seed):
    original = window(path, first)
    spans = ensembles(original)
    (tmp_path / "intact.000").write_bytes(original)
    reference = Pd0Reader().read(tmp_path / "intact.000", Profile(), None)
    reference_rows = reference.streams["flow"][["east_mps", "north_mps"]].to_numpy()
    rng = np.random.default_rng(seed)
    for flip in range(FLIPS_PER_WINDOW):
        byte, bit = int(rng.integers(len(original))), int(rng.integers(8))
        damaged = bytearray(original)
        damaged[byte] ^= 1 << bit
        target = tmp_path / f"flip{flip}.000"
        target.write_bytes(damaged)
        where = f"byte {byte} bit {bit} of {path.name} from ensemble {first}"
        data = Pd0Reader().read(target, Profile(), None)
        ok = checksum_ok(bytes(damaged), spans)
        # Every intact ensemble, the last one too: DOLfYN on the file itself leaves out the
        # last ensemble of a file that ends on it, the reader decodes it (docs/ingest.md).
        expected = sum(ok)
        prov = data.provenance[0]
        assert prov.messages == expected, where
        rows = data.streams["flow"][["east_mps", "north_mps"]].to_numpy()
        assert is_subsequence(rows, reference_rows), where  # untouched ensembles: identical
        assert len(reference_rows) - len(rows) <= ok.count(False), where
        if not all(ok):
            assert not prov.complete, where
            text = " ".join(data.notes)
            assert (f"1 of {len(spans)} ensembles damaged (checksum or header) and dropped"
                    in text or (not ok[-1] and "file ends inside an ensemble" in text)), where


def test_damage_note_names_the_bytes(tmp_path):
    data = bytearray(BEAM.read_bytes())
    start, length = ensembles(data)[5]
    data[start + 300] ^= 0x10  # inside the velocities of ensemble 6
    (tmp_path / "flip.000").write_bytes(data)
    damaged = Pd0Reader().read(tmp_path / "flip.000", Profile(), None)
    assert (f"1 of 22 ensembles damaged (checksum or header) and dropped, bytes "
            f"{start}-{start + length + 1}") in note(damaged, "damaged")
    assert damaged.provenance[0].messages == 21
    times = read(BEAM).streams["flow"]["time_ns"].to_numpy()
    np.testing.assert_array_equal(damaged.streams["flow"]["time_ns"], np.delete(times, 5))


def test_cli_ingests_a_damaged_file_into_a_valid_mission(tmp_path):
    data = bytearray(WINRIVER.read_bytes())
    start = ensembles(data)[100][0]
    data[start + 1000] ^= 0x01
    (tmp_path / "transect.PD0").write_bytes(data)
    runner = CliRunner()
    result = runner.invoke(cli, ["ingest", str(tmp_path / "transect.PD0"), "-o",
                                 str(tmp_path / "m")])
    assert result.exit_code == 0, result.output
    assert "1 of 262 ensembles damaged (checksum or header) and dropped" in result.output
    assert validate(tmp_path / "m") == []
    mission = Mission.open(tmp_path / "m")
    assert len(mission.flow) == 261 and not mission.meta.provenance[0].complete
    strict = runner.invoke(cli, ["ingest", str(tmp_path / "transect.PD0"), "-o",
                                 str(tmp_path / "s"), "--strict"])
    assert strict.exit_code == 2
    assert "is damaged or cut short, and strict reading refuses damaged inputs (--strict)" \
        in strict.stderr
    assert not (tmp_path / "s").exists()


def test_no_intact_ensemble_is_not_a_pd0_file(tmp_path):
    data = bytearray(BEAM.read_bytes()[:874 * 3])  # three ensembles, each with a flipped bit
    for i in range(3):
        data[874 * i + 100] ^= 1
    (tmp_path / "broken.000").write_bytes(data)
    with pytest.raises(IngestError, match=r"broken.000: not a readable RDI PD0 file: no "
                                          r"ensemble with a consistent header and a matching"):
        Pd0Reader().read(tmp_path / "broken.000", Profile(), None)


def test_a_single_intact_ensemble(tmp_path):
    data = bytearray(BEAM.read_bytes()[:874 * 2])
    data[100] ^= 1
    (tmp_path / "one.000").write_bytes(data)
    with pytest.raises(IngestError, match=r"one.000: only 1 intact PD0 ensemble in the file"):
        Pd0Reader().read(tmp_path / "one.000", Profile(), None)


def test_errors_that_cancel_in_the_checksum(tmp_path):
    """Two flips the 16-bit sum cannot see, one of them in a data-type ID: the ensemble goes."""
    data = bytearray(BEAM.read_bytes())
    start, length = ensembles(data)[2]
    correlation = block(data, start, 0x0200)
    data[correlation + 1] += 0x20  # ID 0x0200 -> 0x2200: +0x20 to the sum
    low = next(i for i in range(correlation + 2, start + length) if data[i] >= 0x20)
    data[low] -= 0x20  # and -0x20 elsewhere: the checksum still matches
    assert checksum_ok(bytes(data), ensembles(data))[2]
    (tmp_path / "cancel.000").write_bytes(data)
    damaged = Pd0Reader().read(tmp_path / "cancel.000", Profile(), None)
    assert damaged.provenance[0].messages == 21 and not damaged.provenance[0].complete
    assert f"bytes {start}-{start + length + 1}" in note(damaged, "damaged")


# --- DOLfYN's own log lines -------------------------------------------------------------

def unknown_id(data: bytearray, start: int, index: int) -> None:
    """Echo intensity (0x0300) relabelled 0x0E00, an ID DOLfYN does not know: it warns."""
    struct.pack_into("<H", data, block(data, start, 0x0300), 0x0E00)


def test_dolfyn_log_lines_go_through_our_logger(tmp_path, caplog):
    path = patched(BEAM, tmp_path / "unknown_id.000", unknown_id)
    with caplog.at_level(logging.INFO):
        data = Pd0Reader().read(path, Profile(), None)
    assert [r.getMessage() for r in caplog.records if r.name == "root"] == []
    ours = [r.getMessage() for r in caplog.records if r.name == "cptlogs.ingest.pd0"]
    assert any("DOLfYN: Unrecognized ID code: 0E00 (" in m and " times)" in m for m in ours)
    assert len(data.streams["flow"]) == 22


def test_dolfyn_log_lines_do_not_reach_stderr(tmp_path):
    """In a fresh process, as a user runs it: the root logger has no handler there."""
    path = patched(BEAM, tmp_path / "unknown_id.000", unknown_id)
    done = subprocess.run([sys.executable, "-c", CLI_MAIN, "ingest",
                           str(path), "-o", str(tmp_path / "m")],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "WARNING:root" not in done.stderr
    assert all(line.startswith("cptlogs: ") for line in done.stderr.splitlines()), done.stderr
    assert "cptlogs: warning: DOLfYN: Unrecognized ID code: 0E00" in done.stderr


# --- ensembles without a usable velocity --------------------------------------------------

JUNK_BLOCK = b"\x7f\x79\x0a\x00" + bytes(8)
"""A 0x7F79 block, as RDI_7f79.000 (MHKiT) starts with; DOLfYN skips it by its length."""


def bad_velocities(beams: range, every: int) -> Callable[[bytearray, int, int], None]:
    """An edit setting ``beams`` (0-based) of every cell to the sentinel in every ``every``-th
    ensemble."""
    def edit(data: bytearray, start: int, index: int) -> None:
        if index % every == 0:
            for cell in range(36):
                for beam in beams:
                    struct.pack_into("<h", data, cell_offset(data, start, 0x0100, cell, 2)
                                     + 2 * beam, -32768)
    return edit


def test_ensembles_without_earth_velocity_are_counted_as_dropped(tmp_path):
    # Beam 4 bad, beams 1-3 good: valid as recorded, NaN after the rotation to earth.
    path = patched(BEAM, tmp_path / "half.000", bad_velocities(range(3, 4), 2))
    path.write_bytes(JUNK_BLOCK + path.read_bytes())
    data = Pd0Reader().read(path, Profile(), None)
    assert ("11 of 22 ensembles dropped: no good cell (0 with no valid cell as recorded, "
            "11 with no earth velocity after the rotation, 0 with every cell screened out)"
            ) in note(data, "no good cell")
    flow = data.streams["flow"]
    assert np.isfinite(flow[["east_mps", "north_mps"]].to_numpy()).all()
    times = read(BEAM).streams["flow"]["time_ns"].to_numpy()
    np.testing.assert_array_equal(flow["time_ns"], times[1::2])
    assert "1 0x7F79 blocks between ensembles skipped" in note(data, "0x7F79")
    assert f"at byte {19228 + len(JUNK_BLOCK)};" in note(data, "ends inside")
    assert not [n for n in data.notes if "byte 0" in n]


@pytest.mark.parametrize(("beams", "counts"), [
    (range(3, 4), "0 with no valid cell as recorded, 22 with no earth velocity after the "
                  "rotation"),
    (range(4), "22 with no valid cell as recorded, 0 with no earth velocity"),
])
def test_no_usable_ensemble_is_a_one_line_error(tmp_path, beams, counts):
    path = patched(BEAM, tmp_path / "bad.000", bad_velocities(beams, 1))
    path.write_bytes(JUNK_BLOCK + path.read_bytes())
    with pytest.raises(IngestError, match=r"bad.000: no ensemble gives a usable water "
                                          r"velocity; 22 of 22 ensembles dropped: no good "
                                          r"cell \(" + counts):
        Pd0Reader().read(path, Profile(), None)
    result = CliRunner().invoke(cli, ["ingest", str(path), "-o", str(tmp_path / "m")])
    assert result.exit_code == 2
    assert result.stderr.startswith("cptlogs: error: ") and result.stderr.count("\n") == 1
    assert not (tmp_path / "m").exists()


def test_a_cut_that_trips_dolfyn_keeps_the_intact_ensembles(tmp_path):
    """Found by the long fuzz profile: DOLfYN fails on this cut tail ("unpack requires a
    buffer of 2 bytes"); the ensembles before it are decoded from a copy of them alone."""
    cut = tmp_path / "cut.000"
    cut.write_bytes(WITH_BT.read_bytes()[:851749])
    data = Pd0Reader().read(cut, Profile(), None)
    flow, whole = data.streams["flow"], read(WITH_BT).streams["flow"]
    assert data.provenance[0].complete is False
    assert len(flow) >= 640
    kept = whole[whole["time_ns"] <= flow["time_ns"].max()]
    pd.testing.assert_frame_equal(flow.reset_index(drop=True), kept.reset_index(drop=True))


def test_a_given_gps_clock_offset_replaces_the_median_of_the_fixes():
    data = read(WINRIVER)
    given = Pd0Reader().read(WINRIVER, Profile(flow=FlowSpec(gps_clock_offset_s=14426.92)), None)
    for stream in ("flow", "nav"):  # the median is +14425.92 s: one second later throughout
        np.testing.assert_array_equal(given.streams[stream]["time_ns"],
                                      data.streams[stream]["time_ns"] + 1_000_000_000)
    assert "+14426.92 s (gps_clock_offset_s given)" in note(given, "GPS UTC minus ADCP clock")


def test_the_order_says_what_a_part_of_the_file_read_alone_needs():
    from mhkit import dolfyn

    order = read(WINRIVER).order
    fixes = read(WINRIVER).streams["nav"]["time_ns"].to_numpy()
    flow = read(WINRIVER).streams["flow"]["time_ns"].to_numpy()
    assert order.local and order.ordered
    assert (order.first_ns, order.last_ns) == (flow[0], flow[-1])
    assert order.reach_ns == max(fixes[3:] - fixes[:-3])  # three intervals: 31 s here
    assert order.final_ns == fixes[-1]  # its last fix is 2.6 s before its last ensemble
    ds = dolfyn.read(str(WINRIVER))
    hdw = ds["hdwtime_gps"].values.astype("int64")
    assert order.clock == tuple(zip(hdw, ds["time_gps"].values.astype("int64") - hdw,
                                    strict=True))
    # winriver02's GPS ends 201 s before its last ensemble: no fix to come is differenced
    assert read(ADCP / "winriver02.PD0").order.final_ns is None
    assert read(WITH_BT).order.final_ns is None and read(WITH_BT).order.clock == ()
    # RiverPro's fixed leaders change their cell count (byte 9) from ensemble to ensemble
    river = ADCP / "RiverPro_test01.PD0"
    raw = river.read_bytes()
    cells = {raw[s + struct.unpack_from("<H", raw, s + 6)[0] + 9]
             for s in range(len(raw) - 8) if raw[s:s + 2] == b"\x7f\x7f"
             and raw[s + struct.unpack_from("<H", raw, s + 6)[0]:][:2] == b"\x00\x00"}
    assert len(cells) > 1 and not read(river).order.local
