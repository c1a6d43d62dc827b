"""The Nortek AD2CP reader on the real files of tests/data/adcp (see its README.md).

Expected values come from the files' own record headers, parsed here by hand
(``records``), from the instrument's transformation matrix in its own
configuration text, and from DOLfYN's reading of the same bytes.  A dual-profile
file with velocities in both plans is spliced here from two real Signature 1000
files (``fuzzkit.ad2cpfile.dual_profile``).
"""

import re
import struct
import sys
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import pytest
from fuzzkit.ad2cpfile import checksum, dual_profile, record
from fuzzkit.ad2cpfile import records as walk

from cptlogs.errors import IngestError, MissingExtraError, ProfileError
from cptlogs.ingest.ad2cp import Ad2cpReader, earth_ensembles, nearest_within
from cptlogs.ingest.formats import detect
from cptlogs.ingest.profile import FlowSpec, Profile, parse_profile
from cptlogs.ingest.source import InputData

ADCP = Path(__file__).parents[2] / "data" / "adcp"
ONLINE = ADCP / "Sig1000_online.ad2cp"
AVERAGED = ADCP / "Sig100_raw_avg.ad2cp"
WHOLE = ADCP / "Sig500_last_ensemble_is_whole.ad2cp"
SKIPPED = ADCP / "Sig_SkippedPings01.ad2cp"
DUAL_ECHO = ADCP / "Sig1000_dp_echo.ad2cp"
AVERAGED_DEEP = ADCP / "Sig100_avg.ad2cp"
BURST, AVERAGE, STRING = 0x15, 0x16, 0xA0


def read(path: Path, bins: str | None = None, plan: str = "auto") -> InputData:
    return Ad2cpReader().read(path, Profile(flow=FlowSpec(bins=bins, plan=plan)), None)


def records(path: Path) -> list[tuple[int, int, bytes]]:
    """(offset, ID, data) of each checksum-valid record, walked by ``fuzzkit.ad2cpfile``."""
    return list(walk(path.read_bytes()))


def record_time_ns(data: bytes) -> int:
    """The time in a burst/average record: year-1900, month from 0, ..., hundreds of us."""
    year, month, day, hour, minute, second, hus = struct.unpack_from("<6BH", data, 8)
    t = datetime(1900 + year, month + 1, day, hour, minute, second, tzinfo=UTC)
    return int(t.timestamp()) * 10**9 + hus * 100_000


def burst_times_ns(path: Path, rid: int) -> np.ndarray:
    return np.array([record_time_ns(d) for _, r, d in records(path) if r == rid])


def note(data: InputData, text: str) -> str:
    found = [n for n in data.notes if text in n]
    assert found, f"no note with {text!r} in {data.notes}"
    return found[0]


@pytest.mark.parametrize("path", [ONLINE, AVERAGED, WHOLE, SKIPPED], ids=lambda p: p.name)
def test_detected_by_content_whatever_the_name(path, tmp_path):
    renamed = tmp_path / "log.bin"
    renamed.write_bytes(path.read_bytes()[:64])
    assert detect(renamed).name == "ad2cp"


def test_other_files_are_not_claimed(tmp_path):
    pd0 = ADCP / "RDI_test01.000"
    head = pd0.read_bytes()[:16]
    assert not Ad2cpReader().sniff(pd0, head)
    fake = bytes([0xA5, 10, 0xA0, 0x10]) + bytes(12)  # right bytes, wrong header checksum
    assert not Ad2cpReader().sniff(tmp_path / "x", fake)
    assert detect(pd0).name == "pd0"


def test_online_file_every_burst_ensemble_and_its_times():
    data = read(ONLINE)
    flow = data.streams["flow"]
    times = burst_times_ns(ONLINE, BURST)
    assert len(times) == 59 and len(flow) == 59
    np.testing.assert_array_equal(flow["time_ns"].to_numpy(), (times + 500_000) // 10**6 * 10**6)
    assert "1 stretches of instrument text between records skipped" in note(data, "text")
    assert "ends inside a record at byte 102166" in note(data, "ends inside")
    assert data.provenance[0].complete is False  # the file is a 100 kB cut of a longer one
    assert np.isfinite(flow[["east_mps", "north_mps"]].to_numpy()).all()


def test_skipped_pings_file_keeps_every_burst_ensemble():
    data = read(SKIPPED)
    times = burst_times_ns(SKIPPED, BURST)
    assert len(times) == 100 and len(data.streams["flow"]) == 100
    assert data.provenance[0].complete is True
    assert data.provenance[0].messages == 100


@pytest.mark.parametrize("path, plan, ensembles", [(AVERAGED, "averaged", 61),
                                                   (WHOLE, "burst", 150)],
                         ids=["Sig100_raw_avg", "Sig500"])
def test_files_without_a_correlated_cell_are_refused(path, plan, ensembles):
    rid = AVERAGE if plan == "averaged" else BURST
    assert len(burst_times_ns(path, rid)) == ensembles
    with pytest.raises(IngestError, match=rf"no ensemble gives a usable water velocity; "
                                          rf"{ensembles} of {ensembles} ensembles dropped"):
        read(path)


def test_beam_to_earth_rotation_by_hand():
    """Cell 1 of ensemble 0: the file's own beam-to-instrument matrix, then DOLfYN's orientation."""
    from mhkit import dolfyn

    text = records(SKIPPED)[0][2].decode("ascii", "replace")
    line = next(x for x in text.splitlines() if x.startswith("GETXFBURST"))
    m = {k: float(v) for k, v in re.findall(r"(M\d\d)=([-\d.]+)", line)}
    beam2inst = np.array([[m[f"M{r}{c}"] for c in range(1, 5)] for r in range(1, 5)])
    ds = dolfyn.read(str(_copy(SKIPPED)), userdata=False)
    beam = ds["vel"].values[:, 0, 0].astype(float)
    inst = beam2inst @ beam
    orient = ds["orientmat"].values[:, :, 0].astype(float)
    xyz = np.array([inst[0], inst[1], (inst[2] + inst[3]) / 2])  # Z1, Z2 of the beam pairs
    earth = orient.T @ xyz
    assert np.linalg.norm(earth) == pytest.approx(np.linalg.norm(xyz), rel=1e-6)
    data = read(SKIPPED, bins="1")
    row = data.streams["flow"].iloc[0]
    assert (row["east_mps"], row["north_mps"]) == pytest.approx((earth[0], earth[1]), abs=1e-5)


def _copy(path: Path) -> Path:
    import tempfile

    folder = Path(tempfile.mkdtemp(prefix="cptlogs-test-ad2cp-"))
    (folder / path.name).write_bytes(path.read_bytes())
    return folder / path.name


def test_no_index_file_left_beside_the_input(tmp_path):
    copy = tmp_path / SKIPPED.name
    copy.write_bytes(SKIPPED.read_bytes())
    read(copy)
    assert sorted(p.name for p in tmp_path.iterdir()) == [SKIPPED.name]


def test_truncated_file_keeps_every_complete_record(tmp_path):
    recs = records(SKIPPED)
    cut_at = recs[120][0] + 100  # inside the 121st record
    cut = tmp_path / "cut.ad2cp"
    cut.write_bytes(SKIPPED.read_bytes()[:cut_at])
    data = read(cut)
    assert data.provenance[0].complete is False
    assert f"ends inside a record at byte {recs[120][0]}" in note(data, "ends inside")
    bursts_before = sum(1 for _, r, _ in recs[:120] if r == BURST)
    assert len(data.streams["flow"]) in (bursts_before - 1, bursts_before)


def test_bit_flip_drops_the_record_without_a_traceback(tmp_path):
    recs = records(SKIPPED)
    offset = recs[51][0] + 200
    raw = bytearray(SKIPPED.read_bytes())
    raw[offset] ^= 0x10
    flipped = tmp_path / "flip.ad2cp"
    flipped.write_bytes(bytes(raw))
    data = read(flipped)
    assert data.provenance[0].complete is False
    assert f"bytes {recs[51][0]}-" in note(data, "damaged stretches")
    assert 98 <= len(data.streams["flow"]) <= 100


def test_damaged_records_leave_no_made_up_ensembles(tmp_path):
    """DOLfYN fills the pings missing from its ensemble sequence; none of them is kept."""
    recs = records(SKIPPED)
    raw = bytearray(SKIPPED.read_bytes())
    hit = [i for i, (_, rid, _) in enumerate(recs) if rid == BURST][20:26]
    for i in hit:
        raw[recs[i][0] + 300] ^= 0x01
    flipped = tmp_path / "flips.ad2cp"
    flipped.write_bytes(bytes(raw))
    data = read(flipped)
    intact = {(record_time_ns(d) + 500_000) // 10**6 * 10**6
              for i, (_, rid, d) in enumerate(recs) if rid == BURST and i not in hit}
    profile_times = set(data.flow_profile["time_ns"].tolist())
    assert profile_times <= intact
    assert len(profile_times) >= len(intact) - 1  # DOLfYN may leave out a short last ensemble
    assert data.provenance[0].messages == len(profile_times)
    assert "6 damaged stretches" in note(data, "damaged stretches")


def test_a_damaged_configuration_record_is_refused(tmp_path):
    raw = bytearray(SKIPPED.read_bytes())
    raw[40] ^= 0x01  # inside the text of the first record
    damaged = tmp_path / "config.ad2cp"
    damaged.write_bytes(bytes(raw))
    with pytest.raises(IngestError, match=r"does not start with an intact configuration record"):
        read(damaged)


def test_garbage_with_the_suffix_is_refused(tmp_path):
    junk = tmp_path / "junk.ad2cp"
    junk.write_bytes(np.random.default_rng(1).integers(0, 256, 5000, dtype=np.uint8).tobytes())
    assert detect(junk).name == "ad2cp"  # the suffix fallback
    with pytest.raises(IngestError, match="not a readable Nortek AD2CP file: no record"):
        read(junk)


def test_missing_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "mhkit", None)
    with pytest.raises(MissingExtraError, match=r"reading Nortek AD2CP files needs the optional "
                                                r"package 'mhkit'.*pip install 'cptlogs\[adcp\]'"):
        read(SKIPPED)


def test_bottom_track_matched_to_the_nearest_sample_within_the_gap():
    t = np.array([0, 10, 20]) * 10**8
    got = nearest_within(t, np.array([1.0, 2.0, 3.0]), np.array([4, 16, 35, -5]) * 10**8,
                         10**9)
    np.testing.assert_array_equal(got, [1.0, 3.0, np.nan, 1.0])  # 35 is 1.5 s from 20
    assert np.isnan(nearest_within(t[:0], t[:0], t, 10**9)).all()


def test_record_checksums_are_the_nortek_sum():
    """Every record of the file passes the separate checksum: the walk covers every byte."""
    raw = SKIPPED.read_bytes()
    recs = records(SKIPPED)
    assert [rid for _, rid, _ in recs].count(BURST) == 100 and len(recs) == 1 + 100 + 99
    assert sum(raw[offset + 1] + len(data) for offset, _, data in recs) == len(raw)
    offset, _, data = recs[1]
    assert checksum(data) == struct.unpack_from("<H", raw, offset + 6)[0]


def test_beam_velocities_without_a_valid_compass_are_refused(tmp_path):
    """Every burst record's configuration says its heading is not valid (bit 2 cleared)."""
    raw = bytearray(SKIPPED.read_bytes())
    for offset, rid, data in records(SKIPPED):
        if rid != BURST:
            continue
        data = bytearray(data)
        data[2] &= ~0x04
        raw[offset + 10:offset + 10 + len(data)] = data
        struct.pack_into("<H", raw, offset + 6, checksum(bytes(data)))
        struct.pack_into("<H", raw, offset + 8, checksum(bytes(raw[offset:offset + 8])))
    patched = tmp_path / "nocompass.ad2cp"
    patched.write_bytes(bytes(raw))
    with pytest.raises(IngestError, match="velocities are in beam coordinates and the file has "
                                          r"no heading \(no orientation data\)"):
        read(patched)


def test_a_zeroed_record_is_damage_not_text(tmp_path):
    recs = records(SKIPPED)
    start, end = recs[40][0], recs[41][0]  # exactly one whole record
    raw = bytearray(SKIPPED.read_bytes())
    raw[start:end] = bytes(end - start)
    zeroed = tmp_path / "zeroed.ad2cp"
    zeroed.write_bytes(bytes(raw))
    data = read(zeroed)
    assert data.provenance[0].complete is False
    assert f"bytes {start}-{end - 1}" in note(data, "damaged stretches")


def dual(tmp_path: Path, correlated_average: bool) -> Path:
    """The spliced dual-profile file (``fuzzkit.ad2cpfile.dual_profile``) in ``tmp_path``."""
    return dual_profile(DUAL_ECHO, ONLINE, tmp_path / "dual.ad2cp", correlated_average)

def test_dual_profile_auto_takes_the_higher_rate_and_keeps_both_plans(tmp_path):
    path = dual(tmp_path, correlated_average=True)
    data = read(path)
    burst, average = burst_times_ns(path, BURST), burst_times_ns(path, AVERAGE)
    assert len(burst) == 59 and len(average) == 3
    flow, cells = data.streams["flow"], data.flow_profile
    np.testing.assert_array_equal(flow["time_ns"].to_numpy(), (burst + 500_000) // 10**6 * 10**6)
    assert "burst profiles used for flow (59 ensembles, 21 cells, 16 Hz), both with correlated " \
           "cells: the higher ensemble rate (the averaged ones 1 Hz)" in note(data, "used for flow")
    assert "averaged profiles in flow_profile too, none used: 3 ensembles x 29 cells" in note(
        data, "flow_profile too")
    per_time = cells.groupby("time_ns")["cell"].count()
    assert len(cells) == 59 * 21 + 3 * 29 and sorted(set(per_time)) == [21, 29]
    averaged = cells[cells["time_ns"].isin((average + 500_000) // 10**6 * 10**6)]
    assert len(averaged) == 3 * 29 and not averaged["used"].any()
    used = cells[cells["used"]].groupby("time_ns")[["east_mps", "north_mps"]].mean()
    np.testing.assert_allclose(used.to_numpy(), flow[["east_mps", "north_mps"]].to_numpy())


def test_plan_key_takes_the_averaged_profiles(tmp_path):
    path = dual(tmp_path, correlated_average=True)
    data = read(path, plan="averaged")
    average = burst_times_ns(path, AVERAGE)
    np.testing.assert_array_equal(data.streams["flow"]["time_ns"].to_numpy(),
                                  (average + 500_000) // 10**6 * 10**6)
    assert "[flow] plan = 'averaged'" in note(data, "used for flow")
    assert "burst profiles in flow_profile too, none used: 59 ensembles x 21 cells" in note(
        data, "flow_profile too")
    assert len(data.flow_profile) == 59 * 21 + 3 * 29


def test_dual_profile_auto_takes_the_plan_with_correlated_cells(tmp_path):
    """The averaged records as recorded (in air, 9 % correlation): the burst plan feeds flow."""
    path = dual(tmp_path, correlated_average=False)
    assert "the averaged ones have no correlated cell" in note(read(path), "used for flow")
    with pytest.raises(IngestError, match=r"no ensemble gives a usable water velocity; 3 of 3 "):
        read(path, plan="averaged")


def test_dual_profile_earth_velocities_are_dolfyns(tmp_path):
    from mhkit import dolfyn

    path = dual(tmp_path, correlated_average=False)
    ensembles = earth_ensembles(path)
    copy = tmp_path / "copy" / path.name
    copy.parent.mkdir()
    copy.write_bytes(path.read_bytes())
    burst, average = dolfyn.read(str(copy), userdata=False)
    assert "vel_avg" in average and "vel" in burst
    earth = dolfyn.rotate2(burst, "earth", inplace=False)["vel"].values[:3].astype(float)
    assert ensembles.plan == "burst" and ensembles.kept.all()
    np.testing.assert_allclose(ensembles.vel, earth, rtol=0, atol=1e-6, equal_nan=True)


def test_the_dual_profile_echo_file_is_refused():
    """Sig1000_dp_echo: averaged profiles in air, a burst plan of echo-sounder data only."""
    with pytest.raises(IngestError, match=r"no ensemble gives a usable water velocity; 3 of 3 "
                                          r"ensembles dropped: no good cell \(3 with no valid"):
        read(DUAL_ECHO)


def test_plan_key_names_a_plan_the_file_lacks():
    with pytest.raises(IngestError, match=r"Sig_SkippedPings01.ad2cp: \[flow\] plan = 'averaged' "
                                          r"but the file has no averaged velocity profiles "
                                          r"\(record ID 0x16\); it has burst ones"):
        read(SKIPPED, plan="averaged")


def test_plan_key_values():
    assert parse_profile({"flow": {"plan": "burst"}}, "p.toml").flow.plan == "burst"
    with pytest.raises(ProfileError, match=r"plan = 'sideways': expected one of "
                                           r"\['auto', 'burst', 'averaged'\]"):
        parse_profile({"flow": {"plan": "sideways"}}, "p.toml")


def test_no_data_counts_are_never_good():
    """Sig100_avg: cells whose recorded velocity count is -32768, parsed here from the records.

    An averaged record's velocities are 16-bit counts from its data offset
    (data byte 1), beam-major, 4 beams x 95 cells; DOLfYN decodes the first
    115 of the 116 intact records.  Before this screen the no-data cells of two
    ensembles in air reached ``flow`` as 46 m/s.
    """
    recs = [d for _, rid, d in records(AVERAGED_DEEP) if rid == AVERAGE][:115]
    counts = np.stack([np.frombuffer(d, "<i2", count=4 * 95, offset=d[1]).reshape(4, 95)
                       for d in recs])
    empty = (counts == -32768).any(axis=1)
    assert empty.sum() == 4950 and (counts == -32768).all(axis=1).sum() == 4950
    data = read(AVERAGED_DEEP)
    good = data.flow_profile.pivot(index="time_ns", columns="cell", values="good").to_numpy()
    assert good.shape == empty.shape and not (good & empty).any()
    assert "(4950 of them holding the no-data value -32768)" in note(data, "no-data value")
    flow = data.streams["flow"]
    assert np.hypot(flow["east_mps"], flow["north_mps"]).max() < 0.5


def test_burst_plan_rotated_with_its_own_matrix(tmp_path):
    """A dual-profile file whose GETXFBURST differs from GETXFAVG (its X row negated).

    DOLfYN rotates both plans with GETXFAVG; cptlogs with the burst plan's own
    matrix, checked by hand for cell 1 of ensemble 0: beam -> XYZ with that
    matrix (Z the mean of the two vertical estimates), then DOLfYN's AHRS
    orientation matrix to earth; east and north, which ``flow`` takes.
    """
    from mhkit import dolfyn

    line = next(x for x in walk(ONLINE.read_bytes()).__next__()[2].split(b"\r\n")
                if x.startswith(b"GETXFBURST"))
    m = {k: float(v) for k, v in re.findall(r"(M\d\d)=([-\d.]+)", line.decode())}
    own = np.array([[m[f"M{r}{c}"] for c in range(1, 5)] for r in range(1, 5)])
    own[0] = -own[0]
    text = "GETXFBURST,ROWS=4,COLS=4," + ",".join(
        f"M{r + 1}{c + 1}={own[r, c]:.4f}" for r in range(4) for c in range(4))
    path = dual_profile(DUAL_ECHO, ONLINE, tmp_path / "dual.ad2cp", False, text.encode())
    copy = tmp_path / "copy" / path.name
    copy.parent.mkdir()
    copy.write_bytes(path.read_bytes())
    burst, _ = dolfyn.read(str(copy), userdata=False)
    assert not np.allclose(burst["beam2inst_orientmat"].values, own)  # DOLfYN's is GETXFAVG
    inst = own @ burst["vel"].values[:, 0, 0].astype(float)
    xyz = np.array([inst[0], inst[1], (inst[2] + inst[3]) / 2])
    earth = burst["orientmat"].values[:, :, 0].astype(float).T @ xyz
    ensembles = earth_ensembles(path)
    assert ensembles.vel[:2, 0, 0] == pytest.approx(earth[:2], abs=1e-5)
    assert "own beam-to-XYZ matrix (GETXFBURST" in note(read(path), "GETXFBURST")


def test_other_plan_at_a_time_of_the_flow_plan_is_left_out(tmp_path):
    """Averaged records stamped with a burst record's time: a time and a cell name one row."""
    path = dual(tmp_path, correlated_average=True)
    recs = records(path)
    stamp = next(d for _, rid, d in recs if rid == BURST)[8:16]
    path.write_bytes(b"".join(record(rid, d[:8] + stamp + d[16:] if rid == AVERAGE else d)
                              for _, rid, d in recs))
    data = read(path)
    assert "0 ensembles x 29 cells, 0 good; 3 ensembles at a time of the flow plan left out" \
        in note(data, "flow_profile too")
    assert len(data.flow_profile) == 59 * 21
    assert not data.flow_profile.duplicated(["time_ns", "cell"]).any()


def test_burst_matrix_restored_when_dolfyns_split_drops_it(tmp_path):
    """Four averaged ensembles: DOLfYN's split moves the 4 x 4 burst matrix to the averaged set.

    A fourth averaged record (the third one a second later) after the 56th
    burst one; the burst plan still feeds flow, rotated as by hand with the
    file's own GETXFBURST.
    """
    from mhkit import dolfyn

    path = dual(tmp_path, correlated_average=True)
    recs = records(path)
    last = [d for _, rid, d in recs if rid == AVERAGE][-1]
    fourth = record(AVERAGE, last[:13] + bytes([last[13] + 1]) + last[14:])
    bursts = [i for i, (_, rid, _) in enumerate(recs) if rid == BURST]
    path.write_bytes(b"".join(record(rid, d) + (fourth if i == bursts[55] else b"")
                              for i, (_, rid, d) in enumerate(recs)))
    copy = tmp_path / "copy" / path.name
    copy.parent.mkdir()
    copy.write_bytes(path.read_bytes())
    burst, average = dolfyn.read(str(copy), userdata=False)
    assert average.sizes["time_avg"] == 4 and "beam2inst_orientmat" not in burst
    line = next(x for x in recs[0][2].split(b"\r\n") if x.startswith(b"GETXFBURST"))
    m = {k: float(v) for k, v in re.findall(r"(M\d\d)=([-\d.]+)", line.decode())}
    own = np.array([[m[f"M{r}{c}"] for c in range(1, 5)] for r in range(1, 5)])
    inst = own @ burst["vel"].values[:, 0, 0].astype(float)
    xyz = np.array([inst[0], inst[1], (inst[2] + inst[3]) / 2])
    earth = burst["orientmat"].values[:, :, 0].astype(float).T @ xyz
    data = read(path)
    assert "(GETXFBURST; DOLfYN's dataset lacks it)" in note(data, "GETXFBURST")
    assert len(data.streams["flow"]) == 59
    assert earth_ensembles(path).vel[:2, 0, 0] == pytest.approx(earth[:2], abs=1e-5)
