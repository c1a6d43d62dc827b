"""Format 2: mission.json's ``ingest`` record (round trip, strict parsing, content checks),
format 1 datasets still read, and units in the Parquet field metadata."""

import json

import pyarrow.parquet as pq
import pytest

from cptlogs import Mission
from cptlogs.dataset import ChemInfo
from cptlogs.dataset.meta import IngestRecord, InputRecord, InputStream
from cptlogs.dataset.summary import summarize
from cptlogs.dataset.validate import validate
from cptlogs.errors import DatasetError

RECORD = IngestRecord(
    profile_name="default",
    profile={"nav": {"lat": "lat", "time_offset_s": 0.0}, "flow": {"declination_deg": -21.4},
             "chem": {"value": "value"}, "behavior": {"mode": "mode"}, "mission": {}},
    inputs=(InputRecord(
        path="logs/a.mcap", format="mcap", time_offset_s=-3600.0,
        streams={"nav": InputStream(rows=60, start_utc="2023-11-14T22:13:20.000000000Z",
                                    end_utc="2023-11-14T22:13:25.900000000Z",
                                    time_offset_s=-3600.0)},
        notes=("logs/a.mcap: 3 of 63 messages lost",)),),
    notes=("streams overlap for 5.9 s",),
)


@pytest.fixture
def ingested(mission):
    return mission.with_meta(ingest=RECORD)


def test_the_ingest_record_round_trips(ingested, tmp_path):
    ingested.write(tmp_path / "m")
    back = Mission.open(tmp_path / "m")
    assert back.meta.ingest == RECORD and back.meta == ingested.meta
    assert validate(tmp_path / "m") == []
    doc = json.loads((tmp_path / "m" / "mission.json").read_text())
    assert doc["ingest"]["inputs"][0]["notes"] == ["logs/a.mcap: 3 of 63 messages lost"]
    assert doc["ingest"]["inputs"][0]["streams"]["nav"]["time_offset_s"] == -3600.0


def test_info_shows_the_inputs_offsets_and_notes(ingested):
    text = summarize(ingested).to_text()
    assert "input      logs/a.mcap (mcap), time offset -3600 s" in text
    assert ("nav: 60 rows, 2023-11-14T22:13:20.000000000Z .. 2023-11-14T22:13:25.900000000Z "
            "(shifted -3600 s)") in text
    assert "note: 3 of 63 messages lost" in text  # the input's own path is not repeated
    assert "ingest     profile default: [flow] declination_deg = -21.4" in text
    assert "merge      streams overlap for 5.9 s" in text


@pytest.mark.parametrize(("edit", "match"), [
    (lambda i: i.pop("profile"), r"ingest: unknown keys \[\], missing keys \['profile'\]"),
    (lambda i: i.update(extra=1), r"ingest: unknown keys \['extra'\]"),
    (lambda i: i["profile"].pop("chem"), r"ingest.profile: tables .* expected"),
    (lambda i: i["profile"]["nav"].update(lat=None), r"ingest.profile.nav.lat: must be a text"),
    (lambda i: i["inputs"][0].update(time_offset_s="1"),
     r"ingest.inputs\[0\].time_offset_s: must be a number"),
    (lambda i: i["inputs"][0]["streams"].update(sonar={}),
     r"ingest.inputs\[0\].streams: unknown streams \['sonar'\]"),
    (lambda i: i["inputs"][0]["streams"]["nav"].pop("rows"),
     r"ingest.inputs\[0\].streams.nav: unknown keys \[\], missing keys \['rows'\]"),
    (lambda i: i["inputs"][0].update(notes=[1]), r"inputs\[0\].notes: must be a list of texts"),
    (lambda i: i.update(notes="x"), r"ingest.notes: must be a list of texts"),
])
def test_a_bad_ingest_record_names_its_key(ingested, tmp_path, rewrite_meta, edit, match):
    ingested.write(tmp_path / "m")
    rewrite_meta(tmp_path / "m", lambda doc: edit(doc["ingest"]))
    with pytest.raises(DatasetError, match=match):
        Mission.open(tmp_path / "m")


@pytest.mark.parametrize(("edit", "problem"), [
    (lambda s: s.update(rows=0), "ingest.inputs[0] (logs/a.mcap) nav: rows must be at least 1"),
    (lambda s: s.update(end_utc="2023-11-14T22:13:19.000000000Z"),
     "nav: end_utc 2023-11-14T22:13:19.000000000Z is before start_utc"),
    (lambda s: s.update(start_utc="1970-01-01T00:00:00Z"), "nav: span 1970-01-01T00:00:00Z"),
    (lambda s: s.update(start_utc="soon"), "'soon' is not an ISO 8601 time"),
    (lambda s: s.update(time_offset_s=float("inf")), "nav: time_offset_s inf is not finite"),
])
def test_validate_checks_each_input_stream(ingested, tmp_path, rewrite_meta, edit, problem):
    ingested.write(tmp_path / "m")
    rewrite_meta(tmp_path / "m", lambda doc: edit(doc["ingest"]["inputs"][0]["streams"]["nav"]))
    problems = validate(tmp_path / "m")
    assert any(problem in p for p in problems), problems
    with pytest.raises(DatasetError, match="is not a valid dataset"):
        Mission.open(tmp_path / "m")


def test_an_input_stream_the_mission_lacks_is_a_problem(mission, tmp_path):
    flow = {**RECORD.inputs[0].streams, "flow_profile": RECORD.inputs[0].streams["nav"]}
    record = IngestRecord(RECORD.profile_name, RECORD.profile,
                          (InputRecord("a", "pd0", 0.0, flow, ()),), ())
    with pytest.raises(DatasetError, match=r"gave flow_profile, which the mission does not"):
        mission.with_meta(ingest=record).write(tmp_path / "m")


def drop_flow_reference(folder):
    """The flow table as formats 1 and 2 wrote it: no ``reference`` column."""
    table = pq.read_table(folder / "flow.parquet")
    pq.write_table(table.drop_columns(["reference"]), folder / "flow.parquet")


def test_format_1_datasets_still_read(mission, tmp_path, rewrite_meta):
    mission.write(tmp_path / "m")
    drop_flow_reference(tmp_path / "m")

    def to_format_1(doc):
        doc["format"] = "cptlogs.mission/1"
        del doc["ingest"]

    rewrite_meta(tmp_path / "m", to_format_1)
    back = Mission.open(tmp_path / "m")
    assert back.meta.ingest is None and back.meta.streams == mission.meta.streams
    assert validate(tmp_path / "m") == []
    back.write(tmp_path / "m", force=True)  # a format 1 directory is cptlogs' own to replace
    assert json.loads((tmp_path / "m" / "mission.json").read_text())["format"] == \
        "cptlogs.mission/3"
    assert back.flow["reference"].isna().all()


def test_format_2_flow_reads_without_reference_but_not_format_3(mission, tmp_path,
                                                                rewrite_meta):
    mission.write(tmp_path / "m")
    drop_flow_reference(tmp_path / "m")
    with pytest.raises(DatasetError, match=r"flow.parquet: columns .* do not match the format"):
        Mission.open(tmp_path / "m")
    rewrite_meta(tmp_path / "m", lambda doc: doc.update(format="cptlogs.mission/2"))
    back = Mission.open(tmp_path / "m")
    assert list(back.flow.columns) == ["time", "east_mps", "north_mps", "reference"]
    assert back.flow["reference"].isna().all() and validate(tmp_path / "m") == []


def test_parquet_fields_carry_units_and_cf_names(mission, tmp_path):
    mission.with_meta(chem=ChemInfo(units="ppb", full_scale=100.0, threshold=2.0)).write(
        tmp_path / "m")
    nav = pq.read_schema(tmp_path / "m" / "nav.parquet")
    assert nav.field("lat").metadata == {b"unit": b"degrees_north", b"standard_name": b"latitude",
                                         b"description": b"degrees WGS84"}
    heading = nav.field("heading_deg").metadata
    assert heading[b"unit"] == b"degree" and heading[b"standard_name"] == b"platform_orientation"
    assert heading[b"angle_convention"] == b"degrees clockwise from true north, [0, 360)"
    assert b"standard_name" not in nav.field("speed_mps").metadata  # through water or ground
    flow = pq.read_schema(tmp_path / "m" / "flow.parquet")
    assert flow.field("east_mps").metadata[b"standard_name"] == b"eastward_sea_water_velocity"
    assert flow.field("north_mps").metadata[b"unit"] == b"m s-1"
    chem = pq.read_schema(tmp_path / "m" / "chem.parquet")
    assert chem.field("value").metadata[b"unit"] == b"ppb"  # the mission's own chem.units
    table = pq.read_table(tmp_path / "m" / "flow.parquet")  # what pandas/polars users get
    assert table.schema.field("east_mps").metadata[b"unit"] == b"m s-1"
