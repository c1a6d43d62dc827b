"""Mission datasets: write -> open round trip, interpolation, and every open/validate error."""

import json
import re

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from cptlogs import Mission
from cptlogs.dataset.summary import summarize
from cptlogs.dataset.validate import validate
from cptlogs.errors import CptlogsError, DatasetError, OutputExistsError
from cptlogs.timefmt import iso_utc


def test_write_open_round_trip(mission, tmp_path):
    mission.write(tmp_path / "m")
    back = Mission.open(tmp_path / "m")
    assert back.meta == mission.meta
    for stream in mission.streams:
        pd.testing.assert_frame_equal(back.table(stream), mission.table(stream))
    assert validate(tmp_path / "m") == []


def test_mission_json_has_the_documented_keys(mission, tmp_path):
    mission.write(tmp_path / "m")
    doc = json.loads((tmp_path / "m" / "mission.json").read_text())
    assert list(doc)[:10] == ["format", "mission_id", "t0_utc", "origin", "chem", "source",
                              "streams", "provenance", "ingest", "created_by"]
    assert doc["format"] == "cptlogs.mission/3"
    assert doc["ingest"] is None  # not made by ingest
    assert doc["t0_utc"] == "2023-11-14T22:13:20.000000000Z"  # 1.7e9 s after the epoch
    assert doc["streams"]["nav"] == {"rows": 60, "start_utc": "2023-11-14T22:13:20.000000000Z",
                                     "end_utc": "2023-11-14T22:13:25.900000000Z",
                                     "median_rate_hz": 10.0}
    assert doc["chem"] == {"units": "V", "full_scale": 5.0, "threshold": 0.2}


def test_parquet_schema_is_exact(mission, tmp_path):
    mission.write(tmp_path / "m")
    schema = pq.read_schema(tmp_path / "m" / "nav.parquet")
    assert schema.names == ["time", "x_m", "y_m", "lat", "lon", "depth_m", "altitude_m",
                            "heading_deg", "speed_mps"]
    assert schema.field("time").type == pa.timestamp("ns", tz="UTC")


def test_interpolation_is_linear_in_components(mission):
    x, y = mission.position_at([0.05, 1.0, 100.0])
    assert x == pytest.approx([0.25, 5.0, 29.5])  # 0.5 m per 0.1 s; held after the end
    assert y == pytest.approx([0.125, 2.5, 14.75])
    east, north = mission.flow_at([0.5, 2.5])
    assert east == pytest.approx([1.0, 1.0]) and north == pytest.approx([-0.1, -0.1])
    polar = mission.flow_polar()
    assert polar["direction_deg"].iloc[0] == pytest.approx(np.degrees(np.arctan2(1.0, -0.1)))
    assert polar["speed_mps"].iloc[0] == pytest.approx(np.hypot(1.0, 0.1))


def test_t_s_counts_from_t0(mission):
    assert mission.t_s("flow").tolist() == pytest.approx([0, 1, 2, 3, 4, 5])


def test_missing_stream_is_a_dataset_error(make_mission):
    m = Mission.build("x", chem=make_mission().chem)
    with pytest.raises(DatasetError, match="mission 'x' has no nav stream"):
        m.position_at(1.0)


def test_build_rejects_bad_tables(mission):
    with pytest.raises(DatasetError, match=r"nav table lacks required columns \['y_m'\]"):
        Mission.build("x", nav=mission.nav.drop(columns="y_m"))
    with pytest.raises(DatasetError, match=r"chem table has unknown columns \['volts'\]"):
        Mission.build("x", chem=mission.chem.assign(volts=1.0))
    with pytest.raises(DatasetError, match="no stream at all"):
        Mission.build("x")


def test_existing_dataset_needs_force(mission, tmp_path):
    mission.write(tmp_path / "m")
    with pytest.raises(OutputExistsError, match="already exists: choose another path"):
        mission.write(tmp_path / "m")
    mission.write(tmp_path / "m", force=True)


@pytest.mark.parametrize(("edit", "match"), [
    (lambda d: d.pop("chem"), "missing key 'chem'"),
    (lambda d: d.update(format="cptlogs.mission/4"), "format is 'cptlogs.mission/4'"),
    (lambda d: d.pop("ingest"), "missing key 'ingest'"),
    (lambda d: d.update(format="cptlogs.mission/1"), "'cptlogs.mission/1' has no 'ingest' key"),
    (lambda d: d.update(t0_utc="noon"), "'noon' is not an ISO 8601 time"),
    (lambda d: d["chem"].update(gain=2), r"chem: unknown keys \['gain'\]"),
    (lambda d: d.update(streams={"sonar": {}}), "streams.sonar: unknown keys"),
])
def test_open_names_the_bad_key(mission, tmp_path, edit, match):
    mission.write(tmp_path / "m")
    path = tmp_path / "m" / "mission.json"
    doc = json.loads(path.read_text())
    edit(doc)
    path.write_text(json.dumps(doc))
    with pytest.raises(DatasetError, match=match):
        Mission.open(tmp_path / "m")
    (problem,) = validate(tmp_path / "m")
    assert re.search(match, problem)


def test_open_rejects_a_table_with_other_columns(mission, tmp_path):
    mission.write(tmp_path / "m")
    pq.write_table(pa.table({"time": [1], "volts": [0.1]}), tmp_path / "m" / "chem.parquet")
    with pytest.raises(DatasetError, match=r"chem.parquet: columns \['time', 'volts'\]"):
        Mission.open(tmp_path / "m")


def test_not_a_dataset(tmp_path):
    with pytest.raises(DatasetError, match="not a mission dataset"):
        Mission.open(tmp_path)
    (tmp_path / "mission.json").write_text("{")
    with pytest.raises(DatasetError, match="cannot read JSON"):
        Mission.open(tmp_path)


def test_validate_lists_content_problems(mission, tmp_path, rewrite_meta, rewrite_table):
    mission.write(tmp_path / "m")
    rewrite_meta(tmp_path / "m", lambda doc: doc.update(t0_utc=iso_utc(mission.meta.t0_ns - 1)))

    def edit(nav: pd.DataFrame) -> pd.DataFrame:
        nav.loc[3, "heading_deg"] = 360.0
        nav.loc[4, "x_m"] += 1.0  # no longer the projection of its lat/lon
        return nav

    rewrite_table(tmp_path / "m", "nav", edit)
    problems = validate(tmp_path / "m")
    assert "t0_utc is not the earliest sample of any stream" in problems
    assert "nav: heading_deg outside [0, 360)" in problems
    assert any("differ from the projected lat/lon by up to 1.000 m" in p for p in problems)


def test_summary_counts_hits_and_gaps(mission):
    chem = mission.chem.drop(index=range(10, 20))  # a 1.1 s pause, not a gap
    chem = pd.concat([chem, pd.DataFrame({"time": [chem["time"].iloc[-1] + pd.Timedelta(6, "s")],
                                          "value": [0.1]})], ignore_index=True)
    summary = summarize(Mission.build("g", chem=chem))
    (stream,) = summary.streams
    assert (stream.gaps, stream.longest_gap_s) == (1, pytest.approx(6.0))
    expected_hits = int((chem["value"] > 0.2).sum())
    assert summary.hits == expected_hits
    assert f"hits       {expected_hits} samples > 0.2 V" in summary.to_text()
    assert "1 gap > 5 s (longest 6 s)" in summary.to_text()


def test_info_prints_rates_and_durations_as_people_write_them(mission):
    """A flow every 1.5 s is 0.666667 Hz in mission.json and 0.67 Hz on the screen."""
    flow = mission.flow.iloc[:4].assign(time=mission.flow["time"].iloc[0]
                                        + pd.to_timedelta([0.0, 1.5, 3.0, 4.5], unit="s"))
    text = summarize(Mission.build("r", flow=flow, nav=mission.nav)).to_text()
    assert "flow       4 rows, 0.67 Hz, 4.5 s from t0\n" in text
    assert "nav        60 rows, 10 Hz, 5.9 s from t0\n" in text
    assert "duration   5.9 s\n" in text


def test_written_files_follow_the_umask(mission, tmp_path):
    import os
    import stat

    old = os.umask(0o022)
    try:
        mission.write(tmp_path / "m")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "m").stat().st_mode) == 0o755
    assert stat.S_IMODE((tmp_path / "m" / "nav.parquet").stat().st_mode) == 0o644


def test_a_mission_that_would_not_validate_is_not_written(tmp_path, mission):
    mission.chem.loc[3, "value"] = float("nan")
    with pytest.raises(DatasetError, match=r"mission 'm1' would not validate: chem: .*value"):
        mission.write(tmp_path / "m")
    assert not (tmp_path / "m").exists()


def test_an_opened_mission_builds_its_tables_when_first_used(mission, tmp_path):
    mission.write(tmp_path / "m")
    back = Mission.open(tmp_path / "m")
    assert all(isinstance(back._stored(s), pa.Table) for s in back.streams)  # none built yet
    assert back.streams == mission.streams
    np.testing.assert_array_equal(back.column("nav", "x_m"), mission.nav["x_m"].to_numpy())
    assert isinstance(back._stored("nav"), pa.Table)  # a column builds no DataFrame
    nav = back.nav
    assert isinstance(nav, pd.DataFrame) and back.nav is nav  # built once, then kept
    nav.loc[0, "x_m"] = 123.0  # what is read after that comes from the DataFrame
    assert back.column("nav", "x_m")[0] == 123.0
    np.testing.assert_array_equal(back.column("chem", "time"),
                                  mission.chem["time"].astype("int64").to_numpy())


def test_column_arrays_are_those_of_pyarrow_conversion():
    # chunked, sliced and with nulls: the buffers read as pyarrow's own to_numpy gives them
    from cptlogs.dataset.schema import TIME_TYPE, column_array

    chunks = [pa.array([1.5, None, 3.0]), pa.array([None, 5.0, 6.0, 7.0, None, 9.0]).slice(1)]
    table = pa.table({
        "value": pa.chunked_array(chunks),
        "cell": pa.chunked_array([pa.array([1, 2, 3, 4], pa.int32()).slice(1),
                                  pa.array([7, 8, 9, 10, 11], pa.int32())]),
        "time": pa.chunked_array([pa.array([10**18 + i for i in range(8)], TIME_TYPE)]),
        "mode": pa.array(["a", None, "b", "c", "d", "e", "f", "g"]),
    })
    for part in (table, table.slice(2, 4), table.slice(0, 0)):
        for name in part.column_names:
            expected = part.column(name).to_numpy()
            got = column_array(part, name)
            if name == "time":
                expected = expected.astype(np.int64)
            assert got.dtype == expected.dtype and got.flags.writeable
            np.testing.assert_array_equal(got, expected)


def test_a_bad_t0_is_a_dataset_error_from_where_it_starts(mission, tmp_path):
    mission.write(tmp_path / "m")
    path = tmp_path / "m" / "mission.json"
    path.write_text(json.dumps({**json.loads(path.read_text()), "t0_utc": "noon"}))
    with pytest.raises(DatasetError, match=r"/m: mission\.json t0_utc: 'noon' is not an ISO "
                       r"8601 time between the years 1677 and 2262$") as caught:
        Mission.open(tmp_path / "m")
    meta_error = caught.value.__cause__  # MissionMeta.from_json's, given the path here
    assert isinstance(meta_error, DatasetError)
    assert not isinstance(meta_error.__cause__, CptlogsError)  # raised once, not re-wrapped
