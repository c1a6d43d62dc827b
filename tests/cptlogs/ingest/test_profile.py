"""Profiles: every key of docs/ingest.md's profile reference, checked on hand-computed values."""

import math

import numpy as np
import pytest

from cptlogs import Mission
from cptlogs.errors import IngestError, ProfileError
from cptlogs.ingest import ingest, load_profile
from cptlogs.timefmt import series_ns

LOG0 = 1_600_000_000 * 10**9  # log_time of the first message
STAMP_LAG_NS = 250_000_000  # header.stamp is 0.25 s *before* log_time

PROFILE = """
[mission]
mission_id = "dock-7"
origin_lat = 33.0
origin_lon = -117.3
source_lat = 33.0001
source_lon = -117.3
threshold = 0.3
full_scale = 4.0

[nav]
topic = "/vehicle/state"
time = "header.stamp"
lat = "pos.lat_deg"
lon = "pos.lon_deg"
depth = "dep"
altitude = "alt"
heading = "yaw"
heading_units = "rad"
heading_ref = "math"
speed = "spd"

[flow]
topic = "/current"
time = "t"
direction = "dir"
speed = "mag"
direction_units = "deg"
direction_ref = "compass"
direction_sense = "from"
time_offset_s = 2.0

[chem]
topic = "/fluoro"
time = "ts_ms"
time_units = "ms"
value = "counts"
scale = 0.001
offset = 0.05
units = "V"

[behavior]
topic = "/mode"
time = "publish_time"
mode = "name"
"""


def _messages():
    msgs = []
    for i in range(4):
        t = LOG0 + i * 10**9
        stamp = t - STAMP_LAG_NS
        msgs.append(("/vehicle/state", t, {
            "header": {"stamp": {"sec": stamp // 10**9, "nanosec": stamp % 10**9}},
            "pos": {"lat_deg": 33.0 + i * 1e-5, "lon_deg": -117.3},
            "yaw": [0.0, math.pi / 2, math.pi, -math.pi / 2][i],
            "dep": 3.5, "alt": 1.25, "spd": 1.5}))
        msgs.append(("/current", t, {"t": f"2020-09-13T12:26:4{i}.5Z", "dir": 270.0, "mag": 0.5}))
        msgs.append(("/fluoro", t, {"ts_ms": 1_600_000_000_000 + i * 100, "counts": 1000 * i}))
        msgs.append(("/mode", t, {"name": "find" if i < 2 else "track_in"}))
        msgs.append(("/unmapped/topic", t, {"junk": i}))
    return msgs


@pytest.fixture
def mapped(tmp_path, json_mcap):
    log = json_mcap(tmp_path / "vehicle.mcap", _messages(), publish_ns=5_000_000)
    (tmp_path / "p.toml").write_text(PROFILE)
    ingest([log], tmp_path / "m", profile=load_profile(tmp_path / "p.toml"))
    return Mission.open(tmp_path / "m")


def test_nested_fields_and_header_stamp_times(mapped):
    nav = mapped.nav
    assert series_ns(nav["time"]) - LOG0 == pytest.approx(
        np.arange(4) * 10**9 - STAMP_LAG_NS)
    assert nav["lat"].to_numpy() == pytest.approx(33.0 + np.arange(4) * 1e-5)
    assert nav["depth_m"].tolist() == [3.5] * 4
    assert nav["altitude_m"].tolist() == [1.25] * 4
    assert nav["speed_mps"].tolist() == [1.5] * 4
    # 1e-5 degrees of latitude at 33 N is 1.1092 m (meridian arc)
    assert nav["y_m"].to_numpy() == pytest.approx(np.arange(4) * 1.1092, abs=2e-3)


def test_radian_math_heading_becomes_compass_degrees(mapped):
    # yaw 0 = east, pi/2 = north, pi = west, -pi/2 = south (ENU)
    assert mapped.nav["heading_deg"].to_numpy() == pytest.approx([90, 0, 270, 180])


def test_from_direction_becomes_toward_components_and_offset_applies(mapped):
    flow = mapped.flow
    assert flow["east_mps"].to_numpy() == pytest.approx([0.5] * 4)  # from west = toward east
    assert flow["north_mps"].to_numpy() == pytest.approx([0.0] * 4, abs=1e-12)
    iso0 = 1_600_000_000 * 10**9 + 500_000_000  # 2020-09-13T12:26:40.5Z
    assert series_ns(flow["time"]) - iso0 == pytest.approx(np.arange(4) * 10**9 + 2 * 10**9)


def test_raw_counts_are_scaled_and_millisecond_times_read(mapped):
    assert mapped.chem["value"].to_numpy() == pytest.approx([0.05, 1.05, 2.05, 3.05])
    assert series_ns(mapped.chem["time"]) - LOG0 == pytest.approx(np.arange(4) * 10**8)


def test_publish_time_and_mission_table(mapped):
    assert series_ns(mapped.behavior["time"]) - LOG0 == pytest.approx(
        np.arange(4) * 10**9 + 5_000_000)
    meta = mapped.meta
    assert meta.mission_id == "dock-7"
    assert (meta.chem.threshold, meta.chem.full_scale) == (0.3, 4.0)
    assert meta.source.x_m == pytest.approx(0.0, abs=1e-6)
    assert meta.source.y_m == pytest.approx(11.092, abs=0.01)
    assert meta.provenance[0].ignored == ("/unmapped/topic",)


def test_unknown_profile_key_is_an_error(tmp_path):
    (tmp_path / "p.toml").write_text('[nav]\ntopic = "/n"\nlatitude = "lat"\n')
    with pytest.raises(ProfileError, match=r"\[nav\]: unknown key\(s\) \['latitude'\]"):
        load_profile(tmp_path / "p.toml")


@pytest.mark.parametrize(("text", "match"), [
    ("[navigation]\n", r"unknown table\(s\) \['navigation'\]"),
    ('[mission]\norigin = "x"\n', r"\[mission\]: unknown key\(s\) \['origin'\]"),
    ('[nav]\nheading_ref = "north"\n', r"heading_ref = 'north': expected one of"),
    ('[chem]\nscale = "big"\n', "scale = 'big': expected a finite number"),
    ("[nav\n", "not valid TOML"),
])
def test_malformed_profiles(tmp_path, text, match):
    (tmp_path / "p.toml").write_text(text)
    with pytest.raises(ProfileError, match=match):
        load_profile(tmp_path / "p.toml")


def test_missing_profile_file(tmp_path):
    with pytest.raises(ProfileError, match="cannot read profile"):
        load_profile(tmp_path / "absent.toml")


def test_profile_streams_not_named_keep_the_default_layout(tmp_path, json_mcap):
    msgs = [("/nav", LOG0 + i, {"x": float(i), "y": 0.0}) for i in range(3)]
    msgs += [("/fluorometer", LOG0 + i, {"value": 100.0}) for i in range(3)]
    (tmp_path / "p.toml").write_text("[chem]\nscale = 0.002\n")
    ingest([json_mcap(tmp_path / "a.mcap", msgs)], tmp_path / "m",
           profile=load_profile(tmp_path / "p.toml"))
    back = Mission.open(tmp_path / "m")
    assert back.chem["value"].tolist() == pytest.approx([0.2] * 3)
    assert back.nav["x_m"].tolist() == [0.0, 1.0, 2.0]


def test_csv_file_named_by_profile(tmp_path):
    (tmp_path / "fluoro.csv").write_text("stamp,raw\n1600000000.0,512\n1600000000.5,1024\n")
    (tmp_path / "p.toml").write_text('[chem]\nfile = "fluoro.csv"\ntime = "stamp"\n'
                                     'value = "raw"\nscale = 0.0048828125\n')
    ingest([tmp_path / "fluoro.csv"], tmp_path / "m", profile=load_profile(tmp_path / "p.toml"))
    back = Mission.open(tmp_path / "m")
    assert back.chem["value"].tolist() == [2.5, 5.0]
    assert series_ns(back.chem["time"]).tolist() == [LOG0, LOG0 + 500_000_000]


def test_profile_file_that_matches_no_input(tmp_path, json_mcap):
    log = json_mcap(tmp_path / "a.mcap", [("/nav", LOG0, {"x": 0.0, "y": 0.0})])
    (tmp_path / "p.toml").write_text('[chem]\nfile = "fluoro.csv"\n')
    with pytest.raises(IngestError, match=r"\[chem\] file = '.*/fluoro.csv' matches no input"):
        ingest([log], tmp_path / "m", profile=load_profile(tmp_path / "p.toml"))


def test_declination_turns_magnetic_headings_and_currents_to_true_north(tmp_path, json_mcap):
    msgs = [("/nav", LOG0, {"x": 0.0, "y": 0.0, "heading": 350.0}),
            ("/adcp", LOG0, {"east": 0.0, "north": 1.0})]  # toward magnetic north
    (tmp_path / "p.toml").write_text("[nav]\ndeclination_deg = 15.0\n"
                                     "[flow]\ndeclination_deg = -90.0\n")
    ingest([json_mcap(tmp_path / "a.mcap", msgs)], tmp_path / "m",
           profile=load_profile(tmp_path / "p.toml"))
    back = Mission.open(tmp_path / "m")
    assert back.nav["heading_deg"].tolist() == pytest.approx([5.0])  # 350 + 15, wrapped
    # 90 degrees west declination: magnetic north is true west
    assert back.flow["east_mps"].tolist() == pytest.approx([-1.0])
    assert back.flow["north_mps"].tolist() == pytest.approx([0.0], abs=1e-12)
