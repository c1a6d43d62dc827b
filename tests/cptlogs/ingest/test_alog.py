"""The MOOS-IvP alog reader: hand-made alogs for every quirk of real ones, damage, detection."""

import gzip

import numpy as np
import pytest

from cptlogs.dataset import Origin
from cptlogs.errors import IngestError
from cptlogs.ingest import alogscan, ingest
from cptlogs.ingest.alog import AlogReader
from cptlogs.ingest.formats import detect
from cptlogs.ingest.profile import parse_profile
from cptlogs.timefmt import series_ns

LOGSTART = 1767225600.25
START_NS = 1767225600_250_000_000
HEADER = ("%% LOGFILE:       mission.alog\n%% FILEDATE:      Thu Jan  1 00:00:00 2026\n"
          f"%% LOGSTART           {LOGSTART}\n" + "%" * 60 + "\n")


def alog(tmp_path, body: str, name: str = "mission.alog", header: str = HEADER):
    path = tmp_path / name
    path.write_bytes((header + body).encode("latin-1"))
    return path


def nav_lines(times, x0=0.0, source="uSimMarine"):
    return "".join(f"{t:.3f}  NAV_X  {source}  {x0 + t}\n{t:.3f}  NAV_Y  {source}  {-t}\n"
                   for t in times)


def read(path, profile=None):
    return ingest([path], None, profile=profile)


def offsets_s(table):
    return (series_ns(table["time"]) - START_NS) / 1e9


def test_rows_per_cycle_times_after_logstart_and_moos_frame(tmp_path):
    body = nav_lines([0.0, 0.5]) + "0.500  NAV_HEADING  uSimMarine  270\n" \
        "0.500  NAV_SPEED  uSimMarine  1.5\n0.700  FLUOR_V  iFluor  0.25\n"
    result = read(alog(tmp_path, body))
    nav = result.mission.nav
    assert offsets_s(nav).tolist() == [0.0, 0.5]
    assert series_ns(nav["time"])[0] == START_NS  # LOGSTART's decimals exactly
    assert nav["x_m"].tolist() == [0.0, 0.5] and nav["y_m"].tolist() == [0.0, -0.5]
    assert nav["heading_deg"].tolist()[1] == 270.0 and nav["speed_mps"].tolist()[1] == 1.5
    assert np.isnan(nav["heading_deg"].tolist()[0])
    assert result.mission.chem["value"].tolist() == [0.25]
    assert result.mission.meta.origin is None
    assert any("which an alog does not record" in n for n in result.notes)
    assert any("no CURRENT_E/CURRENT_N in the alog: flow not read" in n for n in result.notes)


def test_missing_field_takes_last_value_at_most_one_second_old(tmp_path):
    body = "0.000  NAV_HEADING  pNav  10\n" + nav_lines([0.0, 1.0, 1.001, 3.0])
    nav = read(alog(tmp_path, body)).mission.nav
    heading = dict(zip(offsets_s(nav).round(3), nav["heading_deg"], strict=True))
    assert heading[0.0] == 10 and heading[1.0] == 10  # exactly 1 s old: taken
    assert np.isnan(heading[1.001]) and np.isnan(heading[3.0])  # older: not taken


def test_start_up_replay_out_of_time_order_is_sorted(tmp_path):
    # pLogger writes the last values of the variables first, with their old times
    body = nav_lines([5.0, 6.0]) + nav_lines([-20.0], x0=100.0) + nav_lines([7.0])
    nav = read(alog(tmp_path, body)).mission.nav
    assert offsets_s(nav).tolist() == [-20.0, 5.0, 6.0, 7.0]
    assert nav["x_m"].tolist() == [80.0, 5.0, 6.0, 7.0]


def test_several_sources_busiest_used_and_topic_chooses(tmp_path):
    body = nav_lines([0.0, 1.0, 2.0]) + nav_lines([0.5], x0=50.0, source="pNav")
    path = alog(tmp_path, body)
    result = read(path)
    assert result.mission.nav["x_m"].tolist() == [0.0, 1.0, 2.0]
    assert any("NAV_X is published by pNav (1 lines), uSimMarine (3 lines): uSimMarine used"
               in n for n in result.notes)
    profile = parse_profile({"nav": {"topic": "pNav", "x": "NAV_X", "y": "NAV_Y"}}, "p")
    assert read(path, profile).mission.nav["x_m"].tolist() == [50.5]
    profile = parse_profile({"nav": {"topic": "pFoo", "x": "NAV_X", "y": "NAV_Y"}}, "p")
    with pytest.raises(IngestError, match=r"is in the alog as published by pFoo; map .* "
                                          r"\(it has variables \['NAV_X', 'NAV_Y'\]\)"):
        read(path, profile)


def test_values_with_spaces_escapes_and_latin1(tmp_path):
    body = nav_lines([0.0, 1.0]) + "0.000  MODE  pHelmIvP  MODE@ACTIVE:Find Plume !@ x=1,y=2  \n" \
        "1.000  MODE  pHelmIvP  caf\xe9 reacquire\n"
    behavior = read(alog(tmp_path, body)).mission.behavior
    assert behavior["mode"].tolist() == ["MODE@ACTIVE:Find Plume !@ x=1,y=2", "café reacquire"]


def test_long_lines_and_lines_across_blocks(tmp_path, monkeypatch):
    monkeypatch.setattr(alogscan, "BLOCK_BYTES", 64)
    long = "0.200  APPCAST  pHelmIvP  " + "x y " * 50_000 + "\n"
    body = nav_lines([0.0]) + long + nav_lines([1.0, 2.0])
    path = alog(tmp_path, body + "2.500  DEPLOY  pMarineViewer  " + "z" * 300 + "\n")
    result = read(path)
    assert result.mission.nav["x_m"].tolist() == [0.0, 1.0, 2.0]
    assert result.mission.meta.provenance[0].complete


def test_gzip_read_streaming_and_found_by_content(tmp_path):
    plain = alog(tmp_path, nav_lines(np.arange(0, 50, 0.1)))
    packed = tmp_path / "log.bin"
    packed.write_bytes(gzip.compress(plain.read_bytes()))
    assert detect(packed).name == "alog"
    assert detect(plain).name == "alog"
    assert len(read(packed).mission.nav) == 500


def test_suffix_alog_gz_is_the_fallback(tmp_path):
    path = tmp_path / "m.alog.gz"
    path.write_bytes(b"")
    assert detect(path).name == "alog"
    with pytest.raises(IngestError, match="not a MOOS alog"):
        read(path)


def test_cut_short_keeps_every_complete_line(tmp_path):
    text = HEADER + nav_lines([0.0, 1.0, 2.0])
    path = tmp_path / "cut.alog"
    path.write_text(text[:-3])  # "-2.0" of the last NAV_Y line cut to "-2"
    result = read(path)
    assert result.mission.nav["x_m"].tolist() == [0.0, 1.0, 2.0]
    assert result.mission.nav["y_m"].tolist() == [0.0, -1.0, -1.0]  # the cut line not read
    assert not result.mission.meta.provenance[0].complete
    assert any("does not end with a newline: its last line (line 10)" in n
               for n in result.notes)


def test_cut_short_gzip_keeps_what_decompresses(tmp_path):
    data = gzip.compress((HEADER + nav_lines(np.arange(0, 200, 0.1))).encode())
    path = tmp_path / "cut.alog.gz"
    path.write_bytes(data[: len(data) * 3 // 4])
    result = read(path)
    assert 1000 < len(result.mission.nav) < 2000
    assert not result.mission.meta.provenance[0].complete
    assert any("gzip stream ends early" in n for n in result.notes)


def test_malformed_lines_dropped_and_counted(tmp_path):
    body = nav_lines([0.0]) + "1.0.0  NAV_X  uSimMarine  3\nNAV_X  uSimMarine  3\n" \
        "1.000  NAV_X\n" + nav_lines([1.0]) + "1e300  NAV_X  uSimMarine  4\n" \
        "2.000  NAV_Y  uSimMarine  1e400\n"
    result = read(alog(tmp_path, body))
    assert result.mission.nav["x_m"].tolist() == [0.0, 1.0]  # the infinite y row dropped
    assert any("4 malformed line(s) dropped" in n and "first at line 7" in n
               for n in result.notes)
    assert not result.mission.meta.provenance[0].complete


def test_local_frame_wins_over_lat_lon_and_the_origin_is_the_datum(tmp_path):
    body = "".join(f"{t:.1f}  NAV_X  pNav  {t}\n{t:.1f}  NAV_Y  pNav  0\n"
                   f"{t:.1f}  NAV_LAT  pNav  36.0\n{t:.1f}  NAV_LONG  pNav  {-75 + t * 1e-5}\n"
                   for t in (0.0, 1.0))
    path = alog(tmp_path, body)
    result = read(path)
    assert result.mission.meta.origin is None and result.mission.nav["lat"].isna().all()
    assert any("NAV_LAT/NAV_LONG not used" in n for n in result.notes)
    mission = ingest([path], None, origin=Origin(36.0, -75.0)).mission
    assert mission.meta.origin == Origin(36.0, -75.0)
    assert mission.nav["x_m"].tolist() == [0.0, 1.0]
    assert mission.nav["lat"].tolist()[0] == 36.0
    lon = mission.nav["lon"].tolist()[1]
    assert lon == pytest.approx(-75 + 1 / 90_163, abs=1e-8)  # 1 m east at 36 N (WGS84)


def test_garbage_and_bad_mappings_are_errors(tmp_path):
    garbage = tmp_path / "noise.alog"
    garbage.write_bytes(bytes(range(256)) * 10)
    with pytest.raises(IngestError, match="not a MOOS alog"):
        read(garbage)
    bad_start = alog(tmp_path, nav_lines([0.0]), "s.alog", HEADER.replace(str(LOGSTART), "soon"))
    with pytest.raises(IngestError, match="LOGSTART 'soon' is not epoch seconds"):
        read(bad_start)
    only_x = alog(tmp_path, "0.0 NAV_X pNav 1\n", "x.alog")
    with pytest.raises(IngestError, match=r"\[nav\] needs NAV_X and NAV_Y or NAV_LAT and "
                                          r"NAV_LONG; the alog has only \['NAV_X'\]"):
        read(only_x)
    text_x = alog(tmp_path, "0.0 NAV_X pNav east\n0.0 NAV_Y pNav 2\n", "t.alog")
    with pytest.raises(IngestError, match="variable NAV_X holds no number"):
        read(text_x)
    nothing = alog(tmp_path, "0.0 DB_TIME MOOSDB 1767225600\n", "n.alog")
    with pytest.raises(IngestError, match=r"none of the variables .* \(it has variables "
                                          r"\['DB_TIME'\]"):
        read(nothing)


def test_profile_maps_chem_flow_with_units(tmp_path):
    body = nav_lines([0.0, 1.0]) + "0.000  FLUOR_RAW  iFluor  250\n" \
        "0.000  ADCP_DIR  iADCP  90\n0.000  ADCP_SPD  iADCP  0.5\n"
    profile = parse_profile({"chem": {"value": "FLUOR_RAW", "scale": 0.001},
                             "flow": {"direction": "ADCP_DIR", "speed": "ADCP_SPD"}}, "p")
    mission = read(alog(tmp_path, body), profile).mission
    assert mission.chem["value"].tolist() == [0.25]
    assert mission.flow["east_mps"].tolist() == pytest.approx([0.5])
    assert mission.flow["north_mps"].tolist() == pytest.approx([0.0], abs=1e-12)


def test_reader_is_listed():
    assert AlogReader().suffixes == (".alog", ".alog.gz")


def test_time_from_a_variable_and_publish_time_refused(tmp_path):
    body = nav_lines([0.0]) + "0.000  GPS_TIME  iGPS  1767225700.5\n" \
        "0.000  FLUOR_V  iFluor  0.3\n"
    path = alog(tmp_path, body)
    profile = parse_profile({"chem": {"value": "FLUOR_V", "time": "GPS_TIME"}}, "p")
    chem = read(path, profile).mission.chem
    assert series_ns(chem["time"]).tolist() == [1767225700_500_000_000]
    profile = parse_profile({"chem": {"value": "FLUOR_V", "time": "publish_time"}}, "p")
    with pytest.raises(IngestError, match="'publish_time' exists only in MCAP files"):
        read(path, profile)


def test_the_record_order_says_whether_the_end_can_be_read_alone(tmp_path):
    """What a watch needs to read only the end of an alog being written: the first and
    latest line times, whether the lines are in time order, the apps each variable
    comes from (one each, or the choice depends on the whole file)."""
    body = nav_lines([0.5, 1.0, 1.5]) + "2.000  FLUOR_V  iFluorometer  0.3\n"
    order = read(alog(tmp_path, body)).inputs[0].order
    assert (order.first_ns, order.last_ns) == (START_NS + 500_000_000, START_NS + 2 * 10**9)
    assert order.ordered and order.local and order.reach_ns == 10**9
    assert order.sources == (("FLUOR_V", "iFluorometer"), ("NAV_X", "uSimMarine"),
                             ("NAV_Y", "uSimMarine"))
    late = body + "1.200  FLUOR_V  iFluorometer  0.1\n"  # a line earlier than one before it
    order = read(alog(tmp_path, late, "late.alog")).inputs[0].order
    assert not order.ordered and order.last_ns == START_NS + 2 * 10**9
    twice = body + nav_lines([2.5], source="pNav")  # NAV_X and NAV_Y from a second app
    order = read(alog(tmp_path, twice, "twice.alog")).inputs[0].order
    assert order.ordered and not order.local and order.sources == (("FLUOR_V", "iFluorometer"),)


def test_the_header_is_the_percent_lines_that_open_the_file():
    body = b"0.500  NAV_X  pNav  1\n%% not a header line any more\n"
    assert alogscan.header_bytes(HEADER.encode() + body) == len(HEADER)
    assert alogscan.header_bytes(b"%% LOGSTART 1\n\n%% more\n" + body) == 14 + 1 + 8
    assert alogscan.header_bytes(b"%% LOGSTART 1") == 0  # a line not yet whole
    assert alogscan.header_bytes(body) == 0
