"""Simulated missions: what is written, write -> read, and the online/offline round trip."""

import dataclasses
import json

import numpy as np
import pandas as pd
import pytest

from cptlogs.dataset import Mission, Origin
from cptlogs.errors import ExportError, OutputExistsError
from cptlogs.export import write_log
from cptlogs.geo import LocalFrame
from cptlogs.ingest import ingest
from cptlogs.replay.declare import declare
from cptlogs.sim.mission import FLOWFIELD_FILE, SNAPSHOT_FILE, to_mission, write_mission
from cptlogs.sim.params import SimParams
from cptlogs.sim.run import run

SHORT = SimParams(t_max_s=30.0, spinup_s=20.0)


@pytest.fixture(scope="module")
def declared_run():
    """The first of seeds 0..9 whose vehicle declares a source online (most do)."""
    for seed in range(10):
        result = run(SimParams(), seed)
        if result.declared:
            return result
    raise AssertionError("no seed in 0..9 declared")


def test_streams_hold_the_samples_the_replay_needs():
    r = run(SHORT, 3)
    m = to_mission(r)
    steps = len(r.t_s)
    assert len(m.chem) == steps and np.array_equal(m.chem.value.to_numpy(), r.chem_v)
    t_nav = np.rint(m.t_s("nav") / 0.01).astype(int)
    assert set(np.flatnonzero(r.hits)) <= set(t_nav)  # every hit has its nav row
    assert set(range(0, steps, 10)) <= set(t_nav)  # and 10 Hz
    t_flow = np.rint(m.t_s("flow") / 0.01).astype(int)
    assert set(range(0, steps, 100)) | {steps - 1} <= set(t_flow)
    assert set(np.rint(r.lcdps.t_eval_s / 0.01).astype(int)) <= set(t_flow)
    assert m.behavior["mode"].iloc[0] == "find"
    assert (m.behavior["mode"].to_numpy()[1:] != m.behavior["mode"].to_numpy()[:-1]).all()
    assert (m.meta.source.x_m, m.meta.source.y_m, m.meta.origin) == (20.0, 0.0, None)
    assert m.meta.chem.threshold == 0.2
    sim = m.meta.attributes["simulator"]
    assert sim["seed"] == 3 and sim["params"] == SHORT.to_json()
    assert sim["online"]["n_hits"] == r.n_hits


def test_write_then_open_gives_the_same_tables(tmp_path):
    r = run(SHORT, 1, snapshot_every_s=10.0)
    written = write_mission(r, tmp_path / "m")
    back = Mission.open(tmp_path / "m")
    for stream in ("nav", "flow", "chem", "behavior"):
        pd.testing.assert_frame_equal(back.table(stream), written.table(stream),
                                      check_dtype=False)
    snaps = pd.read_parquet(tmp_path / "m" / SNAPSHOT_FILE)
    pd.testing.assert_frame_equal(snaps, r.snapshots)
    flow = pd.read_parquet(tmp_path / "m" / FLOWFIELD_FILE)
    pd.testing.assert_frame_equal(flow, r.flow_snapshots)
    assert len(flow) == 4 * 21 * 21  # snapshots at 0, 10, 20, 30 s
    json.loads((tmp_path / "m" / "mission.json").read_text())  # strict JSON (no NaN)


def test_existing_output_needs_force(tmp_path):
    r = run(SHORT, 1)
    write_mission(r, tmp_path / "m")
    assert not (tmp_path / "m" / SNAPSHOT_FILE).exists()
    assert not (tmp_path / "m" / FLOWFIELD_FILE).exists()
    with pytest.raises(OutputExistsError, match="already exists: choose another path"):
        write_mission(r, tmp_path / "m")
    write_mission(r, tmp_path / "m", force=True)


def test_unknown_export_format(tmp_path):
    with pytest.raises(ExportError, match="unknown raw log format 'netcdf': expected one of "
                                          "alog, bag, csv-log, mcap-log, rosbag2"):
        write_log(to_mission(run(SHORT, 1)), "netcdf", tmp_path / "x")


def _same_declaration(offline, online):
    assert offline.declared and online.declared
    assert offline.t_s == pytest.approx(online.decl_t_s, abs=1e-6)
    assert (offline.x_m, offline.y_m) == pytest.approx((online.decl_x_m, online.decl_y_m),
                                                       abs=1e-9)
    assert offline.n_lcdps_seen == online.decl_n_lcdps
    assert offline.n_hits == online.n_hits
    seen = offline.lcdps.iloc[: online.decl_n_lcdps]
    assert np.allclose(seen.x_m, online.lcdps.x_m[: online.decl_n_lcdps], atol=1e-9)
    assert np.allclose(seen.t_last_s, online.lcdps.t_last_s[: online.decl_n_lcdps], atol=1e-6)


def test_offline_replay_of_the_dataset_declares_as_the_vehicle_did(declared_run, tmp_path):
    p = declared_run.params
    mission = Mission.open(write_mission(declared_run, tmp_path / "m").path)
    _same_declaration(declare(mission, *p.declarer_spec()), declared_run)


@pytest.mark.parametrize("fmt", ["mcap-log", "csv-log"])
def test_export_ingest_declare_round_trip(declared_run, tmp_path, fmt):
    p = declared_run.params
    raw = write_log(to_mission(declared_run), fmt, tmp_path / f"raw.{fmt}")
    mission = ingest([raw], None).mission
    assert (mission.meta.source.x_m, mission.meta.source.y_m) == (20.0, 0.0)
    _same_declaration(declare(mission, *p.declarer_spec()), declared_run)


def test_replay_declares_as_the_vehicle_did_with_a_navigation_error(tmp_path):
    # the LCDPs are measured positions: the nav stream carries the navigation error
    params = SimParams(nav_drift_sigma_m=2.0)
    online = next(r for r in (run(params, seed) for seed in range(10)) if r.declared)
    assert not np.array_equal(online.nav_x_m, online.x_m)
    mission = Mission.open(write_mission(online, tmp_path / "m").path)
    _same_declaration(declare(mission, *params.declarer_spec()), online)


def test_origin_adds_lat_lon(declared_run, tmp_path):
    origin = Origin(36.1833, -75.75)
    m = to_mission(declared_run, origin=origin)
    x, y = LocalFrame(origin.lat, origin.lon).to_xy(m.nav["lat"], m.nav["lon"])
    assert np.allclose(x, m.nav["x_m"], atol=1e-6) and np.allclose(y, m.nav["y_m"], atol=1e-6)
    source = m.meta.source
    assert m.meta.origin == origin and source.lon > origin.lon  # 20 m east of the origin
    assert LocalFrame(origin.lat, origin.lon).to_xy(source.lat, source.lon) == pytest.approx(
        (20.0, 0.0), abs=1e-6)
    # exported with lat/lon only, ingested and projected back: the same declaration
    mission = ingest([write_log(m, "mcap-log", tmp_path / "raw.mcap")], None).mission
    offline = declare(mission, *declared_run.params.declarer_spec())
    assert offline.declared and offline.n_lcdps_seen == declared_run.decl_n_lcdps
    assert (offline.x_m, offline.y_m) == pytest.approx(
        (declared_run.decl_x_m, declared_run.decl_y_m), abs=1e-5)


def test_a_declarer_reading_every_sample_gets_nav_and_flow_at_every_step(monkeypatch):
    result = run(SHORT, 3)
    assert len(to_mission(result).nav) < len(result.t_s)  # nav at 10 Hz and at the hits
    method, params = SHORT.declarer_spec()
    monkeypatch.setattr(SimParams, "declarer_spec",
                        lambda self: (dataclasses.replace(method, every_sample=True), params))
    mission = to_mission(result)
    assert len(mission.nav) == len(mission.flow) == len(mission.chem) == len(result.t_s)
    assert np.array_equal(mission.flow["east_mps"], result.flow_east_mps)
