"""The default MCAP and CSV layouts: export -> ingest gives the same mission back."""

import hashlib

import numpy as np
import pandas as pd
import pytest

from cptlogs import Mission
from cptlogs.errors import IngestError, OutputExistsError
from cptlogs.export import write_csv, write_mcap
from cptlogs.files.outputs import MANIFEST
from cptlogs.ingest import ingest

WRITERS = {"mcap": lambda m, p: write_mcap(m, p / "log.mcap"),
           "csv": lambda m, p: write_csv(m, p / "logcsv")}


def _same_tables(a: Mission, b: Mission) -> None:
    assert a.streams == b.streams
    for stream in a.streams:
        pd.testing.assert_frame_equal(a.table(stream), b.table(stream), check_exact=False,
                                      rtol=0, atol=1e-6)


@pytest.mark.parametrize("fmt", sorted(WRITERS))
def test_default_layout_round_trip(fmt, mission, tmp_path):
    log = WRITERS[fmt](mission, tmp_path)
    result = ingest([log], tmp_path / "m", mission_id="m1")
    back = Mission.open(tmp_path / "m")
    _same_tables(mission, back)
    assert back.meta.origin == mission.meta.origin
    assert back.meta.source.x_m == 20.0 and back.meta.source.y_m == 0.0
    assert back.meta.chem == mission.meta.chem
    assert back.meta.t0_ns == mission.meta.t0_ns
    assert [r.rows for r in result.streams] == [60, 6, 60, 2]
    assert back.meta.provenance[0].format == fmt


@pytest.mark.parametrize("fmt", sorted(WRITERS))
def test_same_input_twice_gives_byte_identical_parquet(fmt, mission, tmp_path):
    log = WRITERS[fmt](mission, tmp_path)
    digests = []
    for out in ("a", "b"):
        ingest([log], tmp_path / out)
        digests.append({f.name: hashlib.sha256(f.read_bytes()).hexdigest()
                        for f in sorted((tmp_path / out).iterdir())})
    assert digests[0] == digests[1]
    assert set(digests[0]) == {"mission.json", "nav.parquet", "flow.parquet", "chem.parquet",
                               "behavior.parquet", MANIFEST}


def test_local_only_nav_has_null_lat_lon_and_no_origin(make_mission, tmp_path):
    local = make_mission(origin=None)
    ingest([write_mcap(local, tmp_path / "l.mcap")], tmp_path / "m")
    back = Mission.open(tmp_path / "m")
    assert back.meta.origin is None
    assert back.nav["lat"].isna().all()
    assert back.nav["x_m"].to_numpy() == pytest.approx(local.nav["x_m"].to_numpy())


def test_origin_option_projects_local_nav_when_the_log_has_none(make_mission, tmp_path):
    local = make_mission(origin=None)
    log = write_mcap(local, tmp_path / "l.mcap")
    from cptlogs.dataset import Origin

    ingest([log], tmp_path / "m", origin=Origin(10.0, 20.0))
    back = Mission.open(tmp_path / "m")
    assert back.meta.origin == Origin(10.0, 20.0)
    # 0.25 m/sample north at 10 N is 0.25 / 110_600 degrees of latitude per sample
    assert back.nav["lat"].iloc[-1] - 10.0 == pytest.approx(59 * 0.25 / 110_604, rel=1e-3)


def test_first_fix_is_the_origin_when_nothing_else_gives_one(json_mcap, tmp_path):
    msgs = [("/nav", 10**18 + i * 10**9, {"lat": 36.0 + i * 1e-4, "lon": -75.0})
            for i in range(3)]
    ingest([json_mcap(tmp_path / "a.mcap", msgs)], tmp_path / "m")
    back = Mission.open(tmp_path / "m")
    assert (back.meta.origin.lat, back.meta.origin.lon) == (36.0, -75.0)
    assert back.nav["x_m"].to_numpy() == pytest.approx([0, 0, 0], abs=1e-6)
    assert np.diff(back.nav["y_m"]) == pytest.approx([11.1, 11.1], abs=0.05)  # 1e-4 deg lat


def test_split_logs_are_merged_by_time(mission, tmp_path):
    half = len(mission.chem) // 2
    parts = []
    for i, rows in enumerate((slice(half, None), slice(0, half))):
        part = Mission.build("p", chem=mission.chem.iloc[rows], nav=mission.nav.iloc[rows])
        parts.append(write_mcap(part, tmp_path / f"p{i}.mcap"))
    result = ingest(parts, tmp_path / "m")
    back = Mission.open(tmp_path / "m")
    assert back.chem["value"].to_numpy() == pytest.approx(mission.chem["value"].to_numpy())
    assert [r.out_of_order for r in result.streams] == [1, 1]


def test_existing_output_needs_force(mission, tmp_path):
    log = write_mcap(mission, tmp_path / "l.mcap")
    ingest([log], tmp_path / "m")
    before = (tmp_path / "m" / "mission.json").read_bytes()
    with pytest.raises(OutputExistsError, match="already exists: choose another path"):
        ingest([log], tmp_path / "m", mission_id="other")
    assert (tmp_path / "m" / "mission.json").read_bytes() == before
    ingest([log], tmp_path / "m", mission_id="other", force=True)
    assert Mission.open(tmp_path / "m").meta.mission_id == "other"


def test_interrupted_write_leaves_no_half_dataset(mission, tmp_path, monkeypatch):
    import pyarrow.parquet as pq

    log = write_mcap(mission, tmp_path / "l.mcap")
    calls = []
    real = pq.write_table

    def failing(table, where, **kw):
        calls.append(where)
        if len(calls) == 2:
            raise KeyboardInterrupt
        real(table, where, **kw)

    monkeypatch.setattr(pq, "write_table", failing)
    with pytest.raises(KeyboardInterrupt):
        ingest([log], tmp_path / "m")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["l.mcap"]


def _log_with_references(json_mcap, path, references):
    t0 = 1_700_000_000_000_000_000
    messages = [("/nav", t0 + i * 10**9, {"x": float(i), "y": 0.0}) for i in range(10)]
    messages += [("/fluorometer", t0 + i * 10**9, {"value": 0.1}) for i in range(10)]
    messages += [("/adcp", t0 + i * 10**9, {"east": 0.1, "north": 0.2, **ref})
                 for i, ref in enumerate(references)]
    return json_mcap(path, messages)


def test_velocity_reference_field_gives_flow_reference(json_mcap, tmp_path):
    refs = [{"velocity_reference": "gps"}, {"velocity_reference": "bottom-track"}, {},
            {"velocity_reference": "none"}]
    ingest([_log_with_references(json_mcap, tmp_path / "r.mcap", refs)], tmp_path / "m")
    flow = Mission.open(tmp_path / "m").flow
    assert [None if pd.isna(v) else v for v in flow["reference"]] == [
        "gps", "bottom-track", None, "none"]
    for fmt, write in WRITERS.items():  # the default layouts carry it, unknown ones too
        ingest([write(Mission.open(tmp_path / "m"), tmp_path)], tmp_path / fmt)
        pd.testing.assert_frame_equal(Mission.open(tmp_path / fmt).flow, flow)


def test_a_velocity_reference_outside_the_references_is_one_line(json_mcap, tmp_path):
    refs = [{"velocity_reference": "gps"}, {"velocity_reference": "dead-reckoning"}]
    log = _log_with_references(json_mcap, tmp_path / "r.mcap", refs)
    with pytest.raises(IngestError, match=r"velocity_reference values \['dead-reckoning'\] "
                                          r"are not one of \['bottom-track', 'gps', 'none'\]"):
        ingest([log], tmp_path / "m")
    assert not (tmp_path / "m").exists()
