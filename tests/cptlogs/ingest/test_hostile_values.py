"""Hostile values at ingest: each is an error naming the key or column and value.

Unchecked, these would write a dataset that ``validate`` rejects (threshold -1, full
scale 0, latitude 1000, ``origin_lat = true`` read as 1.0, a TOML table as
mission id, an 8e9 s clock offset wrapping int64, Unix milliseconds read as
seconds), or stop with a traceback (a stream with no usable row, a clock
offset of inf/nan/1e30/1e10, non-UTF-8 CSV bytes).
"""

import re

import numpy as np
import pytest

from cptlogs.dataset.meta import ChemInfo
from cptlogs.errors import IngestError, ProfileError
from cptlogs.ingest import ingest, load_profile, pipeline
from cptlogs.ingest.profile import Profile

T_S = 1_700_000_000
"""2023-11-14T22:13:20Z, in Unix seconds."""
T_NS = T_S * 10**9


def csv_folder(path, times=None, values=("0.1",), nav="36.0,-75.0", mission_toml=None):
    """A CSV folder with 10 rows of nav (lat/lon), flow and chem, one row a second.

    The chem values repeat ``values``.
    """
    path.mkdir()
    times = times if times is not None else [str(T_S + i) for i in range(10)]
    (path / "nav.csv").write_text("time,lat,lon\n" + "".join(f"{t},{nav}\n" for t in times))
    (path / "adcp.csv").write_text("time,east,north\n" + "".join(f"{t},1.0,0.0\n" for t in times))
    (path / "fluorometer.csv").write_text("time,value\n" + "".join(
        f"{t},{values[i % len(values)]}\n" for i, t in enumerate(times)))
    if mission_toml is not None:
        (path / "mission.toml").write_text(mission_toml)
    return path


def with_profile(tmp_path, text):
    (tmp_path / "p.toml").write_text(text)
    return load_profile(tmp_path / "p.toml")


@pytest.mark.parametrize(("text", "match"), [
    ("[mission]\nthreshold = -1\n", r"\[mission\] threshold = -1: expected a finite number "
                                    r"above 0"),
    ("[chem]\nthreshold = -1\n", r"\[chem\] threshold = -1: expected a finite number above 0"),
    ("[chem]\nfull_scale = 0\n", r"\[chem\] full_scale = 0: expected a finite number above 0"),
    ("[mission]\nfull_scale = inf\n", r"full_scale = inf: expected a finite number"),
    ("[mission]\norigin_lat = 1000\norigin_lon = 3.0\n",
     r"origin_lat = 1000: expected a latitude in \[-90, 90\] degrees"),
    ("[mission]\norigin_lat = true\norigin_lon = 3.0\n", r"origin_lat = True: expected a latitude"),
    ("[mission]\nsource_lon = 200\nsource_lat = 1.0\n", r"source_lon = 200: expected a longitude"),
    ("[mission]\nsource_x = '5'\nsource_y = 1.0\n", r"source_x = '5': expected a finite number"),
    ("[mission]\nthreshold = 1e999999\n", r"threshold = 1e999999|threshold = inf"),
    ("[mission.mission_id]\nname = 'x'\n", r"\[mission\] mission_id must be text, "
                                           r"got \{'name': 'x'\}"),
    ("[mission]\nunits = 5\n", r"\[mission\] units must be text, got 5"),
    ("[chem]\nscale = nan\n", r"\[chem\] scale = nan: expected a finite number"),
    ("[chem]\noffset = inf\n", r"\[chem\] offset = inf: expected a finite number"),
    ("[chem]\nscale = true\n", r"\[chem\] scale = True: expected a finite number"),
    ("[flow]\ndeclination_deg = nan\n", r"declination_deg = nan: expected an angle"),
    ("[nav]\ndeclination_deg = 400\n", r"declination_deg = 400: expected an angle in "
                                       r"\[-180, 180\]"),
    ("[chem]\ntime_offset_s = inf\n", r"time_offset_s = inf: expected a finite number of seconds"),
    ("[chem]\ntime_offset_s = nan\n", r"time_offset_s = nan: expected a finite number of seconds"),
])
def test_profile_values_are_checked_where_read(tmp_path, text, match):
    with pytest.raises(ProfileError, match=match):
        with_profile(tmp_path, text)


def test_profile_keeps_good_values_typed(tmp_path):
    profile = with_profile(tmp_path, "[mission]\nthreshold = 1\nmission_id = 'd7'\n"
                                     "[chem]\nfull_scale = 10\n")
    assert profile.mission == {"threshold": 1.0, "mission_id": "d7"}
    assert type(profile.mission["threshold"]) is float and profile.chem.full_scale == 10.0


@pytest.mark.parametrize(("text", "match"), [
    ("threshold = -1\n", r"mission.toml threshold = -1: expected a finite number above 0"),
    ("full_scale = 0\n", r"mission.toml full_scale = 0: expected a finite number above 0"),
    ("origin_lat = true\norigin_lon = 3.0\n", r"mission.toml origin_lat = True: expected"),
    ("origin_lat = 1000.0\norigin_lon = 3.0\n", r"mission.toml origin_lat = 1000.0: expected"),
    ("[mission_id]\nname = 'x'\n", r"mission.toml mission_id must be text"),
    ("threshold = '0.2'\n", r"mission.toml threshold = '0.2': expected a finite number"),
])
def test_mission_toml_values_are_checked(tmp_path, text, match):
    logs = csv_folder(tmp_path / "logs", mission_toml=text)
    with pytest.raises(IngestError, match=match):
        ingest([logs], tmp_path / "m")
    assert not (tmp_path / "m").exists()


def _mcap(tmp_path, json_mcap, metadata):
    msgs = [(topic, T_NS + i * 10**8, body) for i in range(10) for topic, body in
            (("/nav", {"lat": 36.0, "lon": -75.0}), ("/fluorometer", {"value": 0.1}),
             ("/adcp", {"east": 1.0, "north": 0.0}))]
    return json_mcap(tmp_path / "a.mcap", msgs, metadata=metadata)


@pytest.mark.parametrize(("metadata", "match"), [
    ({"threshold": "-1"}, r"a.mcap metadata threshold = '-1': expected a finite number above 0"),
    ({"full_scale": "0"}, r"metadata full_scale = '0': expected a finite number above 0"),
    ({"full_scale": "nan"}, r"metadata full_scale = 'nan': expected a finite number"),
    ({"origin_lat": "1000", "origin_lon": "3"}, r"metadata origin_lat = '1000': expected a "
                                                r"latitude"),
    ({"origin_lat": "true", "origin_lon": "3"}, r"metadata origin_lat = 'true': expected"),
    ({"full_scale": "0.1"}, r"chem threshold 0.2 \(default\) is above full_scale 0.1 "
                            r"\(mission metadata\)"),
])
def test_mcap_metadata_values_are_checked(tmp_path, json_mcap, metadata, match):
    log = _mcap(tmp_path, json_mcap, metadata)
    with pytest.raises(IngestError, match=match):
        ingest([log], tmp_path / "m")
    assert not (tmp_path / "m").exists()


def test_mcap_metadata_numbers_are_read_from_text(tmp_path, json_mcap):
    log = _mcap(tmp_path, json_mcap, {"threshold": "0.5", "full_scale": "2", "extra": "kept out"})
    chem = ingest([log], tmp_path / "m").mission.meta.chem
    assert (chem.threshold, chem.full_scale) == (0.5, 2.0)


@pytest.mark.parametrize(("text", "match"), [
    ("[chem]\nfull_scale = 0.1\n", r"chem threshold 0.2 \(default\) is above full_scale 0.1 "
                                   r"\(\[chem\]\)"),
    ("[mission]\nthreshold = 6\n", r"chem threshold 6 \(mission metadata\) is above full_scale "
                                   r"5 \(default\)"),
])
def test_threshold_above_full_scale(tmp_path, text, match):
    logs = csv_folder(tmp_path / "logs")
    with pytest.raises(IngestError, match=match):
        ingest([logs], tmp_path / "m", profile=with_profile(tmp_path, text))


def test_nav_latitude_1000_names_column_value_and_time(tmp_path):
    logs = csv_folder(tmp_path / "logs", nav="1000.0,-75.0")
    with pytest.raises(IngestError, match=r"nav: lat = 1000.0 at 2023-11-14T22:13:20.000000000Z "
                                          r"is outside \[-90, 90\] degrees \(10 rows\)"):
        ingest([logs], tmp_path / "m")


@pytest.mark.parametrize("values", [("inf",), ("-inf",), ("nan", "inf", "-inf")])
def test_fluorometer_of_only_non_finite_values(tmp_path, values):
    logs = csv_folder(tmp_path / "logs", values=values)
    with pytest.raises(IngestError, match=r"chem: none of the 10 rows read has a finite value; "
                                          r"check the field mapping and the profile's \[chem\]"):
        ingest([logs], tmp_path / "m")


@pytest.mark.parametrize(("offset", "year"), [("1e30", "about the year 3.169e\\+22"),
                                              ("1e10", "about the year 2341"),
                                              ("8e9", "about the year 2277"),
                                              ("-1e9", "1992-"), ("2e9", "2087-")])
def test_clock_offsets_beyond_the_plausible_range(tmp_path, offset, year):
    logs = csv_folder(tmp_path / "logs")
    profile = with_profile(tmp_path, f"[chem]\ntime_offset_s = {offset}\n")
    if year[0].isdigit():  # still plausible: the offset is applied exactly
        mission = ingest([logs], tmp_path / "m", profile=profile).mission
        shifted = mission.chem["time"].iloc[0].value
        assert shifted == T_NS + round(float(offset)) * 10**9
        assert str(mission.chem["time"].iloc[0]).startswith(year)
        return
    shown = re.escape(f"{float(offset):g}")
    with pytest.raises(IngestError, match=rf"chem: time {year}.* \(from the default time, "
                                          rf"time_offset_s = {shown}\) is "
                                          r"outside 1990-2100 UTC; check the profile's \[chem\] "
                                          r"time_units and time_offset_s"):
        ingest([logs], tmp_path / "m", profile=profile)
    assert not (tmp_path / "m").exists()


def test_unix_milliseconds_read_as_seconds(tmp_path):
    logs = csv_folder(tmp_path / "logs", times=[str(T_S * 1000 + 100 * i) for i in range(10)])
    with pytest.raises(IngestError, match=r"nav.csv time: 1700000000000 s in field 'time' at "
                                          r"message 0 is beyond the years 1677-2262 .* "
                                          r"time_units \(now 's'\) \('ms' would make it "
                                          r"2023-11-14T22:13:20"):
        ingest([logs], tmp_path / "m")
    profile = with_profile(tmp_path, "".join(f"[{s}]\ntime_units = 'ms'\n"
                                             for s in ("nav", "flow", "chem")))
    mission = ingest([logs], tmp_path / "m", profile=profile).mission
    assert mission.meta.t0_ns == T_NS


def test_float_milliseconds_and_seconds_read_as_milliseconds(tmp_path):
    logs = csv_folder(tmp_path / "logs", times=[f"{T_S * 1000 + 0.5 * i}" for i in range(10)])
    with pytest.raises(IngestError, match=r"1700000000000.0 s in field 'time' .*'ms' would"):
        ingest([logs], tmp_path / "m")
    seconds = csv_folder(tmp_path / "s")
    profile = with_profile(tmp_path, "[nav]\ntime_units = 'ms'\n")
    with pytest.raises(IngestError, match=r"nav: time 1970-01-20T16:13:20.000000000Z \(from the "
                                          r"default time, time_offset_s = 0\) is outside "
                                          r"1990-2100 UTC; check the profile's \[nav\] time_units"):
        ingest([seconds], tmp_path / "m", profile=profile)


def test_iso_time_before_1990(tmp_path):
    logs = csv_folder(tmp_path / "logs",
                      times=[f"1853-01-01T00:00:0{i}Z" for i in range(10)])
    with pytest.raises(IngestError, match=r"nav: time 1853-01-01T00:00:00.000000000Z"):
        ingest([logs], tmp_path / "m")


@pytest.mark.parametrize("stamp", ["3000-01-01T00:00:0{i}Z", "1500-01-01 00:00:0{i}"])
def test_iso_time_beyond_nanosecond_times(tmp_path, stamp):
    """Arrow parses these as second timestamps; in nanoseconds they would wrap int64."""
    logs = csv_folder(tmp_path / "logs", times=[stamp.format(i=i) for i in range(10)])
    shown = stamp.replace("T", " ").replace("Z", "+00:00").format(i=0)
    expected = rf"nav.csv time: time {re.escape(shown)} in field 'time' at message 0 is beyond"
    with pytest.raises(IngestError, match=expected + r" the years 1677-2262"):
        ingest([logs], tmp_path / "m")


def test_mcap_stamps_in_seconds_beyond_int64(tmp_path, json_mcap):
    msgs = [("/fluorometer", T_NS + i, {"stamp": {"sec": T_S * 10**6, "nanosec": 0},
                                        "value": 0.1}) for i in range(3)]
    profile = with_profile(tmp_path, "[chem]\ntime = 'stamp'\n")
    with pytest.raises(IngestError, match=r"1700000000000000.0 s in field 'stamp' at message 0 "
                                          r"is beyond"):
        ingest([json_mcap(tmp_path / "a.mcap", msgs)], tmp_path / "m", profile=profile)


def test_non_utf8_csv_value(tmp_path):
    logs = csv_folder(tmp_path / "logs")
    (logs / "behavior.csv").write_bytes(b"time,mode\n1700000000,find\n1700000001,tr\xffck\n")
    with pytest.raises(IngestError, match=r"behavior.csv: column 'mode' is not UTF-8 text in "
                                          r"data row 2; save the file as UTF-8"):
        ingest([logs], tmp_path / "m")


def test_non_utf8_csv_number_column(tmp_path):
    logs = csv_folder(tmp_path / "logs")
    (logs / "fluorometer.csv").write_bytes(b"time,value\n1700000000,0.1\n1700000001,\xff\xfe\n")
    with pytest.raises(IngestError, match=r"fluorometer.csv: column 'value' is not UTF-8"):
        ingest([logs], tmp_path / "m")


def test_non_utf8_csv_header(tmp_path):
    logs = csv_folder(tmp_path / "logs")
    (logs / "fluorometer.csv").write_bytes(b"time,val\xffue\n1700000000,0.1\n")
    with pytest.raises(IngestError, match=r"fluorometer.csv: the header is not UTF-8 text"):
        ingest([logs], tmp_path / "m")


def test_assemble_refuses_a_mission_that_would_not_validate(tmp_path, monkeypatch):
    logs = csv_folder(tmp_path / "logs")
    monkeypatch.setattr(pipeline, "_chem_info", lambda meta, profile: ChemInfo(threshold=-1.0))
    with pytest.raises(IngestError, match=r"the mission built from the inputs would not "
                                          r"validate: chem: threshold -1.0 must be in"):
        ingest([logs], tmp_path / "m")
    assert not (tmp_path / "m").exists()


def test_nav_far_from_the_origin_is_refused_not_written(tmp_path):
    (tmp_path / "logs").mkdir()
    (tmp_path / "logs" / "nav.csv").write_text(
        "time,x,y\n" + "".join(f"{T_S + i},{1e300 * (i + 1)},0.0\n" for i in range(3)))
    with pytest.raises(IngestError, match=r"would not validate: nav: "):
        ingest([tmp_path / "logs"], tmp_path / "m", origin=pipeline.Origin(36.0, -75.0))
    assert not (tmp_path / "m").exists()


def test_what_ingest_writes_validates(tmp_path):
    """The positive control: good values pass every check and keep their values."""
    logs = csv_folder(tmp_path / "logs", mission_toml="threshold = 0.05\nfull_scale = 1\n"
                                                      "mission_id = 'dive-1'\n")
    result = ingest([logs], tmp_path / "m")
    assert result.mission.meta.mission_id == "dive-1"
    assert result.mission.meta.chem == ChemInfo(units="V", full_scale=1.0, threshold=0.05)
    assert np.all(result.mission.chem["value"] == 0.1)


def test_time_of_1e308_seconds(tmp_path):
    logs = csv_folder(tmp_path / "logs", times=["1e308"] + [str(T_S + i) for i in range(1, 10)])
    with pytest.raises(IngestError, match=r"nav.csv time: 1e\+308 s in field 'time' at message 0 "
                                          r"is beyond the years 1677-2262"):
        ingest([logs], tmp_path / "m")


def test_integers_beyond_2_53_in_a_number_column(tmp_path):
    logs = csv_folder(tmp_path / "logs", values=("-9223372036854775808", "1"))
    chem = ingest([logs], tmp_path / "m").mission.chem
    assert chem["value"].iloc[0] == -9.223372036854775808e18 and chem["value"].iloc[1] == 1.0


def test_a_profile_built_in_python_is_checked_too(tmp_path):
    logs = csv_folder(tmp_path / "logs")
    profile = Profile(mission={"origin_lat": True, "origin_lon": 1.0})
    with pytest.raises(ProfileError, match=r"profile default \[mission\] origin_lat = True"):
        ingest([logs], tmp_path / "m", profile=profile)
