"""``cptlogs declare`` and ``cptlogs sweep`` through click's CliRunner.

The mission: LCDPs at (30,0) (20,1) (21,-1) (19.5,0.5) (40,0) m, known at 9, 16,
25, 38 and 50 s, in an east flow; with the defaults SIZ_M declares at 38 s the mean
of (20,1) (21,-1) (19.5,0.5) (box 1.5 x 2 m, R = 2.5 m); the source is at (20, 0) m.
"""

import json
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from cptlogs.cli.main import cli
from cptlogs.dataset import Mission, Origin, Source

T0 = pd.Timestamp("2026-01-01T00:00:00Z")
HITS = [2, 3, 4, 10, 11, 20, 30, 33, 45]
NAV = np.array([(0, 50, 0), (4, 30, 0), (11, 20, 1), (20, 21, -1), (33, 19.5, 0.5),
                (45, 40, 0), (60, 60, 0)], dtype=float)
MEAN = ((20 + 21 + 19.5) / 3, (1 - 1 + 0.5) / 3)


def at(seconds) -> pd.Series:
    return pd.Series(T0 + pd.to_timedelta(np.asarray(seconds, dtype=float), unit="s"))


def write_mission(path, hits=HITS, flow=True, source=True):
    t = np.arange(0.0, 61.0)
    streams = {
        "chem": pd.DataFrame({"time": at(t), "value": np.where(np.isin(t, hits), 1.0, 0.0)}),
        "nav": pd.DataFrame({"time": at(NAV[:, 0]), "x_m": NAV[:, 1], "y_m": NAV[:, 2]}),
    }
    if flow:
        streams["flow"] = pd.DataFrame({"time": at([0, 60]), "east_mps": [1.0, 1.0],
                                        "north_mps": [0.0, 0.0]})
    truth = Source(lat=None, lon=None, x_m=20.0, y_m=0.0) if source else None
    Mission.build("cli-m", origin=Origin(36.18, -75.75), source=truth, **streams).write(path)
    return str(path)


@pytest.fixture
def mission(tmp_path):
    return write_mission(tmp_path / "m")


def run(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


def test_declare_json(mission):
    result = run("declare", mission, "--json")
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert list(doc) == ["declared", "t_s", "time_utc", "x_m", "y_m", "lat", "lon",
                         "n_lcdps_seen", "n_lcdps", "n_evaluations_seen", "n_evaluations",
                         "n_hits", "error_m", "method", "params", "mission"]
    assert doc["method"] == "siz_m"
    assert doc["declared"] is True and doc["t_s"] == 38.0
    assert doc["time_utc"] == "2026-01-01T00:00:38.000000000Z"
    assert (doc["x_m"], doc["y_m"]) == pytest.approx(MEAN)
    assert (doc["n_lcdps_seen"], doc["n_lcdps"], doc["n_hits"]) == (4, 5, 9)
    assert doc["error_m"] == pytest.approx(math.hypot(MEAN[0] - 20, MEAN[1]))
    assert 36.18 < doc["lat"] < 36.1803 and -75.75 < doc["lon"] < -75.7497
    assert doc["params"] == {"eps_m": 4.0, "n_dec": 3, "n_m": 6, "n_ini": 3,
                             "estimate": "mean", "lam_s": 5.0, "threshold": 0.2}
    assert doc["mission"] == "cli-m" and "evaluations" not in doc


def test_declare_options_reach_the_algorithm(mission):
    doc = json.loads(run("declare", mission, "--json", "--estimate", "upflow", "--eps", 2.5,
                         "--lam", 6, "--threshold", 0.5, "--n-m", 5, "--n-ini", 2,
                         "--n-dec", 3).stdout)
    assert (doc["x_m"], doc["y_m"], doc["t_s"]) == (19.5, 0.5, 39.0)
    assert doc["params"] == {"eps_m": 2.5, "n_dec": 3, "n_m": 5, "n_ini": 2,
                             "estimate": "upflow", "lam_s": 6.0, "threshold": 0.5}


def test_declare_all_and_no_declaration(mission):
    doc = json.loads(run("declare", mission, "--json", "--all", "--eps", 1).stdout)
    assert doc["declared"] is False and doc["t_s"] is None and doc["time_utc"] is None
    assert doc["x_m"] is None and doc["lat"] is None and doc["error_m"] is None
    assert doc["n_lcdps_seen"] == 5
    assert [e["t_eval"] for e in doc["evaluations"]] == [9, 16, 25, 38, 50]
    assert doc["evaluations"][3]["r_m"] == 2.5 and doc["evaluations"][0]["r_m"] is None


def test_declare_human_summary(mission):
    result = run("declare", mission)
    assert result.exit_code == 0
    assert "declared at t 38.000 s (2026-01-01T00:00:38.000000000Z) after 4 LCDPs" in result.stdout
    assert run("declare", mission, "--all").stdout.count("t_eval") == 5


def test_declare_output_parquet_atomic_and_no_overwrite(mission, tmp_path):
    out = tmp_path / "eval.parquet"
    assert run("declare", mission, "-o", out).exit_code == 0
    table = pd.read_parquet(out)
    assert list(table["t_last_s"]) == [4, 11, 20, 33, 45] and table["declared"].sum() == 2
    again = run("declare", mission, "-o", out, "--eps", 1)
    assert again.exit_code == 2 and "replace it with force (--force)" in again.stderr
    assert pd.read_parquet(out)["declared"].sum() == 2
    assert run("declare", mission, "-o", out, "--eps", 1, "--force").exit_code == 0
    assert pd.read_parquet(out)["declared"].sum() == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["eval.parquet", "m"]


def test_declare_missing_flow_exits_2(tmp_path):
    path = write_mission(tmp_path / "noflow", flow=False)
    result = run("declare", path)
    assert result.exit_code == 2
    assert result.stderr.strip() == ("cptlogs: error: mission 'cli-m' has no flow stream: "
                                     "a replay needs chem, nav and flow (see docs/dataset.md)")


def test_declare_no_hit_is_exit_0_with_a_message(tmp_path):
    result = run("declare", write_mission(tmp_path / "nohit", hits=[]), "--json")
    assert result.exit_code == 0
    assert json.loads(result.stdout)["declared"] is False
    assert "no chem value above the threshold 0.2" in result.stderr


@pytest.mark.parametrize(("args", "message"), [
    (("--n-dec", 7), "n_dec (7) must not exceed n_m (6)"),
    (("--eps", -1), "eps_m must be a positive number of metres, got -1.0"),
    (("--lam", -2), "lam must be a finite number of seconds >= 0, got -2.0"),
    (("--lam", 1e10), "lam = 1e+10 s is longer than the limit of 1e+06 s"),
    (("--n-m", 10**30), f"n_m = {10**30} is more than the limit of 1000000 LCDPs"),
])
def test_declare_bad_parameters_exit_2(mission, args, message):
    result = run("declare", mission, *args)
    assert result.exit_code == 2 and message in result.stderr


def test_declare_not_a_mission_exits_2(tmp_path):
    result = run("declare", tmp_path / "nothing")
    assert result.exit_code == 2 and "not a mission dataset" in result.stderr


def test_sweep_writes_rows_equal_to_declare(mission, tmp_path):
    out = tmp_path / "sweep.parquet"
    result = run("sweep", mission, mission, "--eps", "1:3:0.5", "--n-dec", "2,3",
                 "--lam", "5,6", "--estimate", "mean,upflow", "-o", out)
    assert result.exit_code == 0, result.output
    rows = pd.read_parquet(out)
    assert len(rows) == 2 * 5 * 2 * 2 * 2
    assert "40 combinations x 2 missions: 80 rows written" in result.stdout
    row = rows[(rows.eps_m == 2.5) & (rows.n_dec == 3) & (rows.lam_s == 6.0)
               & (rows.estimate == "upflow")].iloc[0]
    doc = json.loads(run("declare", mission, "--json", "--eps", 2.5, "--lam", 6,
                         "--estimate", "upflow").stdout)
    assert (row.t_s, row.x_m, row.y_m, row.error_m, row.n_lcdps_seen) == (
        doc["t_s"], doc["x_m"], doc["y_m"], doc["error_m"], doc["n_lcdps_seen"])
    assert "success_rate" in result.stdout


def test_sweep_says_how_many_combinations_it_skipped(mission, tmp_path):
    # 3 n_dec x 3 n_m = 9 asked; n_ini 3 (the default) > n_m 2 skips all three of n_m 2,
    # n_m 3 keeps n_dec 2, 3 and n_m 4 all three: 5 replayed, 4 skipped
    result = run("sweep", mission, "--n-dec", "2,3,4", "--n-m", "2:4", "-o",
                 tmp_path / "s.parquet")
    assert result.exit_code == 0, result.output
    assert result.stdout.startswith("5 combinations (4 with n_dec or n_ini > n_m skipped) x "
                                    "1 mission: 5 rows written")


def test_sweep_refuses_existing_output_and_bad_ranges(mission, tmp_path):
    out = tmp_path / "sweep.parquet"
    out.write_bytes(b"keep")
    result = run("sweep", mission, "-o", out)
    assert result.exit_code == 2 and "already exists" in result.stderr
    assert out.read_bytes() == b"keep"
    bad = run("sweep", mission, "--n-m", "3:1", "-o", tmp_path / "x.parquet")
    assert bad.exit_code == 2
    assert "n_m values '3:1' is empty: the end is below the start (--n-m)" in bad.stderr
    assert not (tmp_path / "x.parquet").exists()
    assert run("sweep", "-o", tmp_path / "y.parquet").exit_code == 2


def test_ingest_a_csv_folder_then_declare(tmp_path):
    logs = tmp_path / "logs"
    logs.mkdir()
    t = np.arange(0.0, 61.0)
    stamp = 1_767_225_600.0  # 2026-01-01T00:00:00Z in Unix seconds
    pd.DataFrame({"time": stamp + t, "value": np.where(np.isin(t, HITS), 1.0, 0.0)}).to_csv(
        logs / "fluorometer.csv", index=False)
    pd.DataFrame({"time": stamp + NAV[:, 0], "x": NAV[:, 1], "y": NAV[:, 2]}).to_csv(
        logs / "nav.csv", index=False)
    pd.DataFrame({"time": [stamp, stamp + 60], "east": [1.0, 1.0], "north": [0.0, 0.0]}
                 ).to_csv(logs / "adcp.csv", index=False)
    (logs / "mission.toml").write_text(
        'mission_id = "csv-m"\norigin_lat = 36.18\norigin_lon = -75.75\n'
        "threshold = 0.2\nsource_x = 20.0\nsource_y = 0.0\n", encoding="utf-8")
    ingest = run("ingest", logs, "-o", tmp_path / "mission")
    assert ingest.exit_code == 0, ingest.output
    doc = json.loads(run("declare", tmp_path / "mission", "--json").stdout)
    assert (doc["mission"], doc["declared"], doc["t_s"]) == ("csv-m", True, 38.0)
    assert doc["time_utc"] == "2026-01-01T00:00:38.000000000Z"
    assert (doc["x_m"], doc["y_m"]) == pytest.approx(MEAN)
    assert doc["error_m"] == pytest.approx(math.hypot(MEAN[0] - 20, MEAN[1]))


SAMPLES = Path(__file__).resolve().parents[2] / "data_samples"


@pytest.mark.parametrize(("sample", "has_origin"), [("duck_mission.mcap", True),
                                                   ("sci_mission", False)])
def test_ingest_a_data_sample_and_declare(tmp_path, sample, has_origin):
    # The samples' source is at (20, 0) m; the paper counts a declaration within 10 m
    # of it as valid.
    ingest = run("ingest", SAMPLES / sample, "-o", tmp_path / "mission")
    assert ingest.exit_code == 0, ingest.output
    result = run("declare", tmp_path / "mission", "--json", "--all")
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert doc["declared"] and doc["error_m"] < 10.0
    assert doc["error_m"] == pytest.approx(math.hypot(doc["x_m"] - 20.0, doc["y_m"]), abs=1e-6)
    assert 3 <= doc["n_lcdps_seen"] <= doc["n_lcdps"] < doc["n_hits"]
    first = next(e for e in doc["evaluations"] if e["declared"])
    assert first["t_eval"] == doc["t_s"] and first["r_m"] <= 4.0
    assert all(e["r_m"] is None or e["r_m"] > 4.0 for e in doc["evaluations"]
               if e["t_eval"] < doc["t_s"])
    assert (doc["lat"] is not None) == has_origin


def test_sweep_grid_too_large_exits_2_before_building_it(mission, tmp_path, monkeypatch):
    import cptlogs.replay.sweep as sweep_module

    def refuse(*args):
        raise AssertionError("the grid was built")

    monkeypatch.setattr(sweep_module.SweepGrid, "combinations", refuse)
    monkeypatch.setattr(sweep_module, "_range", refuse)
    result = run("sweep", mission, "--eps", "1:100:0.001", "--n-m", "3:1002",
                 "-o", tmp_path / "s.parquet")
    assert result.exit_code == 2
    assert result.stderr.splitlines() == [
        "cptlogs: error: sweep: the grid has 99001000 combinations (eps_m 99001 x n_m 1000), "
        "more than the limit of 1000000: sweep fewer values (--eps, or --n-m)"]
    assert not (tmp_path / "s.parquet").exists()


def test_declare_another_method_with_params(mission):
    result = run("declare", mission, "--method", "upflow_cluster", "--param", "radius_m=3",
                 "--lam", "5", "--json", "--all")
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert doc["method"] == "upflow_cluster"
    assert doc["params"] == {"k": 3, "radius_m": 3.0, "lam_s": 5.0, "threshold": 0.2}
    assert (doc["t_s"], doc["x_m"], doc["y_m"]) == (38.0, 19.5, 0.5)
    assert [e["cluster_size"] for e in doc["evaluations"]] == [0, 0, 0, 3, 3]
    human = run("declare", mission, "--method", "upflow_cluster")
    assert "method upflow_cluster (k 3, radius_m 4, lam_s 5, threshold 0.2)" in human.stdout


@pytest.mark.parametrize(("args", "message"), [
    (["--method", "nope"], "unknown declaration method 'nope'; known methods: siz_m, "),
    (["--param", "k=3"], r"method siz_m: unknown parameter\(s\) k; its parameters are "),
    (["--param", "eps_m=wide"], "siz_m parameter eps_m must be a number, got 'wide'"),
    (["--param", "eps_m"], "--param 'eps_m': expected NAME=VALUE"),
    (["--param", "eps_m=3", "--param", "eps_m=4"], "--param eps_m is given twice"),
    (["--param", "eps_m=3", "--eps", "4"], "--eps and --param eps_m both set eps_m"),
    (["--method", "upflow_cluster", "--eps", "3"],
     r"--eps is not an option of method upflow_cluster; its parameters \(k, radius_m, "),
    (["--method", "upflow_cluster", "--param", "k=0"], "k must be a positive integer"),
])
def test_declare_bad_method_options_are_one_line(mission, args, message):
    result = run("declare", mission, *args)
    assert result.exit_code == 2
    assert re.fullmatch(rf"cptlogs: error: {message}.*\n", result.stderr), result.stderr


def test_sweep_another_method(mission, tmp_path):
    out = tmp_path / "cluster.parquet"
    result = run("sweep", mission, "--method", "upflow_cluster", "--param", "k=2:4",
                 "--param", "radius_m=1,4", "-o", out)
    assert result.exit_code == 0, result.output
    rows = pd.read_parquet(out)
    assert list(rows.columns[:6]) == ["mission", "method", "k", "radius_m", "lam_s",
                                      "threshold"]
    assert set(rows["method"]) == {"upflow_cluster"} and len(rows) == 6
    best = rows[(rows["k"] == 3) & (rows["radius_m"] == 4.0)].iloc[0]
    assert (best.declared, best.t_s, best.x_m, best.n_lcdps_seen) == (True, 38.0, 19.5, 4)
    bad = run("sweep", mission, "--method", "upflow_cluster", "--n-dec", "2", "-o", out,
              "--force")
    assert bad.exit_code == 2 and "--n-dec is not an option of method upflow_cluster" in \
        bad.stderr


def test_sweep_summary_prints_each_quantity_in_the_reports_precision(tmp_path):
    known, unknown = (write_mission(tmp_path / n, source=s) for n, s in (("k", True),
                                                                         ("u", False)))
    out = tmp_path / "s.parquet"
    result = run("sweep", known, "--eps", "0.01,2.5", "--estimate", "both", "-o", out)
    assert result.exit_code == 0, result.output
    header, *lines = result.stdout.splitlines()[1:]
    assert header.split() == ["method", "eps_m", "n_dec", "n_m", "n_ini", "estimate", "lam_s",
                              "missions", "declarations", "success_rate", "mean_error_m",
                              "mean_t_s"]
    rows = pd.read_parquet(out)
    table = [line.split() for line in lines]
    assert len(table) == 4 and "NaN" not in result.stdout and "nan" not in result.stdout
    for cells in table:
        eps, estimate = float(cells[1]), cells[5]
        mine = rows[(rows.eps_m == eps) & (rows.estimate == estimate)]
        assert cells[1] in ("0.01", "2.50") and cells[6] == "5.00"  # metres, seconds: 2 dp
        assert cells[9] == f"{mine.error_m.le(10).mean():.3f}"  # a rate: 3 decimals
        if mine.declared.any():
            assert cells[10] == f"{mine.error_m.mean():.2f}"
            assert cells[11] == f"{mine.t_s.mean():.2f}"
        else:
            assert cells[10:] == ["n/a", "n/a"]
    assert {c[10] for c in table} & {"n/a"}  # eps 0.01 m declares nothing
    result = run("sweep", unknown, "--eps", "2.5", "-o", tmp_path / "u.parquet")
    assert result.exit_code == 0, result.output
    assert result.stdout.splitlines()[-1].split()[9] == "n/a"  # no truth: no success rate
