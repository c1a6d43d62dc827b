"""Monte Carlo campaigns: per-run records, executors (local processes, Dask), resume, files.

The campaigns are short (150 s missions from (45, -10) m, 40 s spin-up) so that 14
runs take seconds; the 1000-run campaign with the paper's parameters is in
``docs/montecarlo.md``.
"""

import hashlib
import json
import math
import sys
from dataclasses import replace

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from cptlogs import Mission
from cptlogs.errors import MissingExtraError
from cptlogs.evaluation.summary import read_fidelity, read_json, to_markdown
from cptlogs.evaluation.table2 import RUN_COLUMNS, summarize
from cptlogs.files.outputs import MARKDOWN_STAMP
from cptlogs.replay.declare import declare
from cptlogs.replay.siz import SizParams
from cptlogs.sim.errors import SimError
from cptlogs.sim.montecarlo import (
    DaskExecutor,
    LocalExecutor,
    _batches,
    open_campaign,
    params_hash,
    run_campaign,
    run_record,
)
from cptlogs.sim.params import SimParams
from cptlogs.sim.run import run

PARAMS = replace(SimParams(), t_max_s=150.0, spinup_s=40.0, start_x_m=45.0, start_y_m=-10.0)
RUNS = 14
"""Runs of the reference campaign: two parts (``RUNS_PER_PART`` runs, then the rest)."""


@pytest.fixture(scope="module")
def local(tmp_path_factory):
    """The reference campaign: ``RUNS`` runs on 2 local processes, batches of 3 seeds."""
    path = tmp_path_factory.mktemp("mc") / "local"
    return run_campaign(path, PARAMS, runs=RUNS, executor=LocalExecutor(2), batch_size=3)


def test_table_has_every_seed_in_order(local):
    table = local.table
    assert table["seed"].tolist() == list(range(RUNS))
    assert local.seeds_simulated == tuple(range(RUNS))
    assert set(table["params_hash"]) == {params_hash(PARAMS)}
    assert (table["total_time_s"] <= PARAMS.t_max_s + 1e-9).all()


def test_records_are_consistent(local):
    t = local.table
    declared = t["decl_t_s"].notna()
    assert (declared == (t["outcome"] != "overtime")).all()
    error = np.hypot(t["decl_x_m"] - PARAMS.source_x_m, t["decl_y_m"] - PARAMS.source_y_m)
    np.testing.assert_allclose(t["error_m"], error)
    assert ((t["outcome"] == "valid") == (error <= 10.0)).all()
    known = t["ident_time_s"].notna()
    assert (t.loc[known, "ident_time_s"] >= 0).all()
    assert (t.loc[known, "ident_time_s"] <= t.loc[known, "decl_t_s"]).all()
    assert not (t["returned"] & ~declared).any()


@pytest.mark.parametrize("seed", [0, 5, 13])
def test_record_matches_a_direct_run(local, seed):
    row = local.table.set_index("seed").loc[seed]
    r = run(PARAMS, seed)
    assert row["n_hits"] == np.count_nonzero(r.chem_v > PARAMS.threshold_v)
    assert row["n_lcdps"] == len(r.lcdps)
    assert row["total_time_s"] == pytest.approx(r.t_s[-1])
    assert row["returned"] == (r.end == "returned")
    if not r.declared:
        assert row["outcome"] == "overtime" and math.isnan(row["ident_time_s"])
        return
    assert (row["decl_x_m"], row["decl_y_m"], row["decl_t_s"]) == \
        (r.decl_x_m, r.decl_y_m, r.decl_t_s)
    inside = np.flatnonzero(np.hypot(r.x_m - 20.0, r.y_m) <= 10.0)
    if len(inside) and r.t_s[inside[0]] <= r.decl_t_s:
        assert row["ident_time_s"] == pytest.approx(r.decl_t_s - r.t_s[inside[0]])
    else:
        assert math.isnan(row["ident_time_s"])


def test_outputs_round_trip(local):
    path = local.campaign.path
    pd.testing.assert_frame_equal(pd.read_parquet(path / "runs.parquet"), local.table)
    assert read_json(path / "summary.json") == summarize(local.table) == local.summary
    assert (path / "summary.md").read_text(encoding="utf-8") == \
        to_markdown(local.summary, local.fidelity) + f"\n{MARKDOWN_STAMP}\n"
    assert [r.to_json() for r in read_fidelity(path / "summary.json")] == \
        [r.to_json() for r in local.fidelity]
    observe = {r.name: r for r in local.fidelity}["LCDPs of an observe run"]
    assert observe.value == len(run(PARAMS, 0, observe=True).lcdps)
    assert "seed 0" in observe.note
    manifest = json.loads((path / "campaign.json").read_text())
    assert manifest["params_hash"] == params_hash(PARAMS)
    assert manifest["params"]["t_max_s"] == 150.0
    parts = sorted((path / "parts").iterdir())
    seeds = [pq.read_table(p).column("seed").to_pylist() for p in parts]
    assert len(parts) == 2 and not list(path.glob("missions"))
    assert sorted(s for part in seeds for s in part) == list(range(RUNS))
    for part, part_seeds in zip(parts, seeds, strict=True):
        assert part_seeds == sorted(part_seeds)  # >= RUNS_PER_PART runs, then the rest
        assert part.name == f"seeds-{part_seeds[0]:06d}-{part_seeds[-1]:06d}.parquet"


def test_dask_local_cluster_gives_the_same_table(local, tmp_path):
    result = run_campaign(tmp_path / "dask", PARAMS, runs=RUNS,
                          executor=DaskExecutor(workers=2), batch_size=4)
    pd.testing.assert_frame_equal(result.table, local.table)
    assert result.summary == local.summary


class Interrupt(Exception):
    """Raised by the progress callback to stop a campaign part-way."""


def test_interrupted_campaign_resumes_with_only_the_missing_seeds(local, tmp_path):
    done = []

    def progress(n: int) -> None:
        done.append(n)
        if sum(done) >= 6:
            raise Interrupt

    path = tmp_path / "resume"
    with pytest.raises(Interrupt):
        run_campaign(path, PARAMS, runs=RUNS, executor=LocalExecutor(2), batch_size=2,
                     progress=progress)
    campaign = open_campaign(path, PARAMS, runs=RUNS)
    kept = campaign.done_seeds()
    assert len(kept) == 6 and not (path / "runs.parquet").exists()
    assert not [p for p in (path / "parts").iterdir() if not p.name.startswith("seeds-")]
    result = campaign.run(LocalExecutor(2), batch_size=5)
    assert set(result.seeds_simulated) == set(range(RUNS)) - kept
    pd.testing.assert_frame_equal(result.table, local.table)
    again = campaign.run(LocalExecutor(1))
    assert again.seeds_simulated == ()
    pd.testing.assert_frame_equal(again.table, local.table)


def test_more_seeds_extend_fewer_seeds_reuse(local, tmp_path):
    path = tmp_path / "grow"
    first = run_campaign(path, PARAMS, runs=3, seed0=11, executor=LocalExecutor(1))
    assert first.table["seed"].tolist() == [11, 12, 13]
    counts = []
    grown = run_campaign(path, PARAMS, runs=5, seed0=9, executor=LocalExecutor(1),
                         progress=counts.append)
    assert grown.seeds_simulated == (9, 10) and sum(counts) == 2
    pd.testing.assert_frame_equal(grown.table, local.table.iloc[9:].reset_index(drop=True))
    fewer = run_campaign(path, PARAMS, runs=2, seed0=12)
    assert fewer.seeds_simulated == () and fewer.table["seed"].tolist() == [12, 13]


def test_other_parameters_need_force(local, tmp_path):
    path = tmp_path / "mc"
    run_campaign(path, PARAMS, runs=1, executor=LocalExecutor(1))
    other = replace(PARAMS, t_max_s=100.0)
    with pytest.raises(SimError, match=r"holds a campaign with other parameters .*with force"):
        open_campaign(path, other, runs=1)
    with pytest.raises(SimError, match="observe = False"):
        open_campaign(path, PARAMS, runs=1, observe=True)
    with pytest.raises(SimError, match="keep_missions = False"):
        open_campaign(path, PARAMS, runs=1, keep_missions=True)
    (path / "notes.txt").write_text("mine")
    campaign = open_campaign(path, other, runs=1, force=True)
    assert campaign.missing_seeds() == [0] and not (path / "runs.parquet").exists()
    assert (path / "notes.txt").read_text() == "mine"
    assert json.loads((path / "campaign.json").read_text())["params"]["t_max_s"] == 100.0


def test_directory_errors(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(SimError, match="is a file"):
        open_campaign(tmp_path / "file", PARAMS)
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "data.csv").write_text("x")
    with pytest.raises(SimError, match=r"holds no Monte Carlo campaign \(campaign.json\)"):
        open_campaign(tmp_path / "other", PARAMS)
    (tmp_path / "other" / "campaign.json").write_text("{oops")
    with pytest.raises(SimError, match=r"unreadable campaign\.json"):
        open_campaign(tmp_path / "other", PARAMS)
    (tmp_path / "other" / "campaign.json").write_text('{"format": "x"}')
    with pytest.raises(SimError, match="not a cptlogs-montecarlo/2 campaign"):
        open_campaign(tmp_path / "other", PARAMS)
    for kwargs, match in (({"runs": 0}, "runs must be an integer >= 1"),
                          ({"seed0": -1}, "seed0 must be an integer >= 0"),
                          ({"runs": 2.5}, "runs must be an integer")):
        with pytest.raises(SimError, match=match):
            open_campaign(tmp_path / "new", PARAMS, **kwargs)


def test_a_campaign_of_the_previous_format_is_refused(tmp_path):
    # format 1 had no flow-speed, heading-rate or water-speed columns in its parts
    path = tmp_path / "old"
    open_campaign(path, PARAMS, runs=1)
    doc = json.loads((path / "campaign.json").read_text())
    (path / "campaign.json").write_text(json.dumps({**doc, "format": "cptlogs-montecarlo/1"}))
    with pytest.raises(SimError, match=r"format cptlogs-montecarlo/1 \(this version writes "
                       r"cptlogs-montecarlo/2.*rerun with force"):
        open_campaign(path, PARAMS, runs=1)
    assert open_campaign(path, PARAMS, runs=1, force=True).missing_seeds() == [0]


def test_parts_of_other_parameters_are_reported(tmp_path):
    campaign = open_campaign(tmp_path / "mc", PARAMS, runs=2)
    bad = tmp_path / "mc" / "parts" / "seeds-000000-000000.parquet"
    other = run_campaign(tmp_path / "other", replace(PARAMS, t_max_s=5.0), runs=1,
                         executor=LocalExecutor(1))
    (other.campaign.path / "parts" / "seeds-000000-000000.parquet").replace(bad)
    with pytest.raises(SimError, match="holds runs of other parameters"):
        campaign.missing_seeds()


def test_observe_keeps_missions_and_replays_like_online(local, tmp_path):
    seeds = [int(s) for s in local.table.query("outcome != 'overtime'")["seed"][:1]]
    assert seeds, "no run of the reference campaign declared"
    result = run_campaign(tmp_path / "obs", PARAMS, runs=1, seed0=seeds[0], observe=True,
                          executor=LocalExecutor(1))
    row = result.table.iloc[0]
    online = local.table.set_index("seed").loc[seeds[0]]
    assert not row["returned"] and row["total_time_s"] == pytest.approx(PARAMS.t_max_s)
    for name in ("outcome", "decl_x_m", "decl_y_m", "decl_t_s", "ident_time_s"):
        assert row[name] == online[name] or (pd.isna(row[name]) and pd.isna(online[name]))
    mission = Mission.open(tmp_path / "obs" / "missions" / f"seed-{seeds[0]:06d}")
    # any SIZ_M parameters replayed on the observed mission give the online declaration
    tight = SizParams(eps_m=2.0)
    replayed = declare(mission, replace(tight, lam_s=PARAMS.lam_s))
    flown = run(replace(PARAMS, siz=tight), seeds[0])
    assert replayed.declared == flown.declared
    if flown.declared:
        assert (replayed.x_m, replayed.y_m) == pytest.approx((flown.decl_x_m, flown.decl_y_m))
        assert replayed.t_s == pytest.approx(flown.decl_t_s)


def test_keep_missions_writes_each_run(tmp_path):
    result = run_campaign(tmp_path / "mc", replace(PARAMS, t_max_s=20.0), runs=2, seed0=4,
                          keep_missions=True, executor=LocalExecutor(2), batch_size=1)
    names = sorted(p.name for p in (tmp_path / "mc" / "missions").iterdir())
    assert names == ["seed-000004", "seed-000005"]
    mission = Mission.open(tmp_path / "mc" / "missions" / names[1])
    assert mission.meta.attributes["simulator"]["seed"] == 5
    assert len(mission.table("chem")) == round(20.0 / PARAMS.dt_s) + 1
    assert result.table["n_hits"].tolist()[1] == int((mission.table("chem")["value"]
                                                      > PARAMS.threshold_v).sum())


def test_params_hash_is_the_canonical_json_digest():
    text = json.dumps(PARAMS.to_json(), sort_keys=True, separators=(",", ":"))
    assert params_hash(PARAMS) == hashlib.sha256(text.encode()).hexdigest()[:16]
    assert params_hash(replace(PARAMS)) == params_hash(PARAMS)
    assert params_hash(replace(PARAMS, siz=SizParams(n_ini=4))) != params_hash(PARAMS)


def test_batches_are_runs_of_consecutive_seeds():
    assert _batches([0, 1, 2, 5, 6, 9], 2) == [(0, 1), (2,), (5, 6), (9,)]
    assert _batches([3], 10) == [(3,)]
    assert _batches([], 4) == []


def test_executor_errors(monkeypatch):
    with pytest.raises(SimError, match="workers must be a positive integer, got 0"):
        LocalExecutor(0)
    with pytest.raises(SimError, match="workers must be a positive integer"):
        DaskExecutor(workers=-2)
    with pytest.raises(SimError, match=r"cannot connect to the Dask scheduler at tcp://127"):
        next(DaskExecutor("tcp://127.0.0.1:1", connect_timeout_s=1.0).imap_unordered(
            print, [()]))
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(MissingExtraError, match=r"pip install 'cptlogs\[dask\]'"):
        next(DaskExecutor().imap_unordered(print, [()]))


def test_run_record_measures_the_nav_and_flow_streams():
    result = run(replace(PARAMS, t_max_s=60.0), 4)
    row = run_record(result, "h")
    # 10 Hz nav fixes are every 10th step of 10 ms; 1 Hz ADCP samples every 100th
    heading, t = result.heading_deg[::10], result.t_s[::10]
    turn = (np.diff(heading) + 180.0) % 360.0 - 180.0
    rates = np.abs(turn) / 0.1
    assert row["n_heading_intervals"] == len(rates) == 600
    assert row["max_heading_rate_dps"] == pytest.approx(rates.max())
    assert row["n_heading_over_10_dps"] == int((rates > 10.0 + 1e-6).sum())
    speed = np.hypot(result.flow_east_mps, result.flow_north_mps)[::100]
    t = result.t_s[::100]
    window = speed[(t >= 26.69) & (t <= 234.30)]
    assert len(window) == 34  # t = 27 .. 60 s
    assert row["flow_p05_mps"] == pytest.approx(np.percentile(window, 5))
    assert row["flow_p95_mps"] == pytest.approx(np.percentile(window, 95))
    assert row["max_water_speed_mps"] == pytest.approx(result.speed_mps.max())
    assert set(row) == set(RUN_COLUMNS)
