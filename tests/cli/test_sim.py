"""``cptlogs sim run`` through click's CliRunner."""

import json
import re

import pandas as pd
import pytest
from click.testing import CliRunner

from cptlogs import sim
from cptlogs.cli.main import cli
from cptlogs.dataset import Mission
from cptlogs.jit.cache import announce_compiling
from tests.conftest import assert_declares_as_online

FAST = "t_max_s = 20.0\nspinup_s = 10.0\n"


def _params(tmp_path, text=FAST):
    path = tmp_path / "p.toml"
    path.write_text(text)
    return str(path)


def test_run_writes_a_mission_with_its_parameters(tmp_path):
    out = tmp_path / "m"
    res = CliRunner().invoke(cli, ["sim", "run", "--seed", "3", "--params", _params(tmp_path),
                                   "--t-max", "15", "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert res.stdout.startswith("seed 3: 15.00 s simulated")
    mission = Mission.open(out)
    simulator = json.loads((out / "mission.json").read_text())["attributes"]["simulator"]
    assert simulator["seed"] == 3 and simulator["params"]["t_max_s"] == 15.0
    assert simulator["params"]["spinup_s"] == 10.0
    assert mission.t_s("chem")[-1] == 15.0


def test_exports_and_snapshots(tmp_path):
    out = tmp_path / "m"
    res = CliRunner().invoke(cli, ["sim", "run", "--params", _params(tmp_path), "-o", str(out),
                                   "--export", "mcap-log", str(tmp_path / "m.mcap"),
                                   "--export", "csv-log", str(tmp_path / "csv"),
                                   "--snapshots", "5"])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "m.mcap").stat().st_size > 0
    assert (tmp_path / "csv" / "fluorometer.csv").is_file()
    assert (out / "filaments.parquet").is_file()
    flow = pd.read_parquet(out / "flowfield.parquet")
    assert sorted(flow.t_s.unique()) == [0.0, 5.0, 10.0, 15.0, 20.0] and len(flow) == 5 * 441
    ingested = tmp_path / "ing"
    res = CliRunner().invoke(cli, ["ingest", str(tmp_path / "m.mcap"), "-o", str(ingested)])
    assert res.exit_code == 0, res.output
    assert len(Mission.open(ingested).chem) == len(Mission.open(out).chem)


def test_existing_output_is_kept_without_force(tmp_path):
    out = tmp_path / "m"
    args = ["sim", "run", "--params", _params(tmp_path), "-o", str(out)]
    assert CliRunner().invoke(cli, args).exit_code == 0
    res = CliRunner().invoke(cli, args)
    assert res.exit_code == 2
    assert "replace it with force (--force)" in res.output
    assert CliRunner().invoke(cli, [*args, "--force"]).exit_code == 0


def test_existing_export_target_is_checked_before_simulating(tmp_path):
    (tmp_path / "m.mcap").write_bytes(b"old")
    res = CliRunner().invoke(cli, ["sim", "run", "--params", _params(tmp_path),
                                   "-o", str(tmp_path / "m"),
                                   "--export", "mcap-log", str(tmp_path / "m.mcap")])
    assert res.exit_code == 2 and "m.mcap already exists" in res.output
    assert not (tmp_path / "m").exists()
    assert (tmp_path / "m.mcap").read_bytes() == b"old"


def test_bad_parameter_file_is_one_line_and_exit_2(tmp_path):
    res = CliRunner().invoke(cli, ["sim", "run", "--params",
                                   _params(tmp_path, "turbo = true\n"), "-o",
                                   str(tmp_path / "m")])
    assert res.exit_code == 2
    assert "unknown key(s) ['turbo']" in res.output
    assert "Traceback" not in res.output and len(res.output.strip().splitlines()) == 1


def test_bad_t_max(tmp_path):
    res = CliRunner().invoke(cli, ["sim", "run", "--t-max", "-5", "-o", str(tmp_path / "m")])
    assert res.exit_code == 2 and "t_max_s must be > 0" in res.output


@pytest.mark.parametrize("spelling", [
    ["--origin", "36.1833,-75.75", "--mission-id", "duck-sim"],
    ["--origin", "36.1833", "-75.75", "--id", "duck-sim"],  # deprecated, still accepted
])
def test_origin_and_mission_id(tmp_path, spelling):
    out = tmp_path / "m"
    res = CliRunner().invoke(cli, ["sim", "run", "--params", _params(tmp_path), "-o", str(out),
                                   *spelling])
    assert res.exit_code == 0, res.output
    old = "--id" in spelling
    assert ("--origin LAT LON is deprecated: use --origin 36.1833,-75.75" in res.stderr) == old
    assert ("--id is deprecated: use --mission-id" in res.stderr) == old
    mission = Mission.open(out)
    assert mission.meta.mission_id == "duck-sim"
    assert (mission.meta.origin.lat, mission.meta.origin.lon) == (36.1833, -75.75)
    assert mission.nav["lat"].notna().all()


def test_bad_origin_is_refused_before_simulating(tmp_path):
    res = CliRunner().invoke(cli, ["sim", "run", "--params", _params(tmp_path), "-o",
                                   str(tmp_path / "m"), "--origin", "95,0"])
    assert res.exit_code == 2 and "origin latitude 95.0 is not in [-90, 90]" in res.output
    assert not (tmp_path / "m").exists()


def test_a_first_compilation_is_announced_on_stderr(tmp_path, monkeypatch):
    monkeypatch.setattr(sim, "KERNELS_STALE", True)
    announce_compiling.cache_clear()
    res = CliRunner().invoke(cli, ["sim", "run", "--params", _params(tmp_path),
                                   "-o", str(tmp_path / "m")])
    assert res.exit_code == 0, res.output
    assert res.stderr.count("compiling simulator kernels, first run only") == 1
    assert "compiling" not in res.stdout
    again = CliRunner().invoke(cli, ["sim", "run", "--params", _params(tmp_path),
                                     "-o", str(tmp_path / "m2")])
    assert again.exit_code == 0 and "compiling" not in again.stderr  # once per process


def test_cached_kernels_are_not_announced(tmp_path, monkeypatch):
    monkeypatch.setattr(sim, "KERNELS_STALE", False)
    announce_compiling.cache_clear()
    res = CliRunner().invoke(cli, ["sim", "run", "--params", _params(tmp_path),
                                   "-o", str(tmp_path / "m")])
    assert res.exit_code == 0, res.output
    assert "compiling" not in res.stderr


def _online(out):
    return json.loads((out / "mission.json").read_text())["attributes"]["simulator"]


def test_declare_replays_the_declarer_the_vehicle_flew(tmp_path):
    # seed 1: with lam 6.5 s the vehicle counts 7 LCDPs; the paper's default lam 5 s counts 8
    out = tmp_path / "m"
    params = _params(tmp_path, "t_max_s = 400.0\nlam_s = 6.5\n")
    res = CliRunner().invoke(cli, ["sim", "run", "--seed", "1", "--params", params, "-o",
                                   str(out)])
    assert res.exit_code == 0, res.output
    simulator = _online(out)
    assert simulator["declarer"] == {"method": "siz_m", "params": {
        "eps_m": 4.0, "n_dec": 3, "n_m": 6, "n_ini": 3, "estimate": "mean", "lam_s": 6.5,
        "threshold": 0.2}}
    assert_declares_as_online(CliRunner(), out, simulator["online"])
    doc = json.loads(CliRunner().invoke(cli, ["declare", str(out), "--json"]).stdout)
    assert doc["n_lcdps"] == simulator["online"]["n_lcdps"] == 7
    other = json.loads(CliRunner().invoke(cli, ["declare", str(out), "--json", "--lam", "5"])
                       .stdout)
    assert other["params"]["lam_s"] == 5.0 and other["n_lcdps"] == 8


def test_the_summary_says_what_r_is(tmp_path):
    """R of the declaration is named as the SIZ box diagonal beside the eps_m it is below,
    and is the R of the declaring evaluation that the offline replay gives."""
    out = tmp_path / "m"
    params = _params(tmp_path, "t_max_s = 400.0\n[siz]\neps_m = 5.0\n")
    res = CliRunner().invoke(cli, ["sim", "run", "--seed", "1", "--params", params, "-o",
                                   str(out)])
    assert res.exit_code == 0, res.output
    doc = json.loads(CliRunner().invoke(cli, ["declare", str(out), "--json", "--all"]).stdout)
    declaring = next(e for e in doc["evaluations"] if e["declared"])
    assert f"SIZ box diagonal R {declaring['r_m']:.2f} m <= eps_m 5 m)" in res.stdout
    assert declaring["r_m"] <= 5.0 and ", R " not in res.stdout


def test_the_vehicle_flies_another_declarer(tmp_path):
    out = tmp_path / "m"
    res = CliRunner().invoke(cli, ["sim", "run", "--seed", "2", "--t-max", "300",
                                   "--method", "upflow_cluster", "--param", "radius_m=3",
                                   "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert "declared by upflow_cluster" in res.stdout
    simulator = _online(out)
    assert simulator["declarer"] == {"method": "upflow_cluster", "params": {
        "k": 3, "radius_m": 3.0, "lam_s": 5.0, "threshold": 0.2}}
    assert simulator["params"]["declarer"] == "upflow_cluster"
    assert simulator["params"]["declarer_params"] == {"radius_m": 3.0}
    assert_declares_as_online(CliRunner(), out, simulator["online"])
    doc = json.loads(CliRunner().invoke(cli, ["declare", str(out), "--json"]).stdout)
    assert doc["method"] == "upflow_cluster" and doc["params"]["radius_m"] == 3.0


@pytest.mark.parametrize(("args", "message"), [
    (["--method", "nope"], r"unknown declaration method 'nope'.* \(--method\)"),
    (["--param", "k=3"], r"method siz_m: unknown parameter\(s\) k.* \(--param k\)"),
    (["--method", "upflow_cluster", "--param", "k=0"],
     r"k must be a positive integer, got 0 \(--param k\)"),
])
def test_bad_declarer_is_one_line(tmp_path, args, message):
    res = CliRunner().invoke(cli, ["sim", "run", "--params", _params(tmp_path), *args,
                                   "-o", str(tmp_path / "m")])
    assert res.exit_code == 2
    assert re.fullmatch(rf"cptlogs: error: .*{message}\n", res.stderr), res.stderr
    assert not (tmp_path / "m").exists()

