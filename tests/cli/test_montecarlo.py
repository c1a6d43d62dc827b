"""``cptlogs sim montecarlo``: campaign, resume, Table II output and errors, with CliRunner."""

import json
import os
import signal
import subprocess
import sys
from dataclasses import replace

import pandas as pd
import pytest
from click.testing import CliRunner

from cptlogs import Mission
from cptlogs.cli.main import cli
from cptlogs.sim.montecarlo import LocalExecutor, run_campaign
from cptlogs.sim.params import load_params
from tests.conftest import CLI_MAIN, ctrl_c_default, reaped, wait_while_running

PARAMS_TOML = """\
t_max_s = 150.0
spinup_s = 40.0
start_x_m = 45.0
start_y_m = -10.0
"""


@pytest.fixture
def params_file(tmp_path):
    path = tmp_path / "short.toml"
    path.write_text(PARAMS_TOML)
    return path


def invoke(*args: str):
    return CliRunner().invoke(cli, ["sim", "montecarlo", *args])


def test_campaign_prints_table_ii_and_resumes(tmp_path, params_file):
    out = tmp_path / "mc"
    result = invoke("--runs", "4", "--seed0", "2", "--params", str(params_file),
                    "--workers", "2", "-o", str(out))
    assert result.exit_code == 0, result.output
    assert "| Success rate |" in result.output
    assert "968 of 1000 (96.80 %)" in result.output
    # the fidelity table: one line per row, the paper's interval and the row's target
    assert "| fidelity | this campaign | 95 % CI | paper |" in result.output
    assert "| 96.80 | 95.51-97.80 |" in result.output
    assert "| LCDPs of an observe run (one 150 s observe run, seed 2) |" in result.output
    assert "| ≤ 15 |" in result.output
    assert "4 runs (4 simulated now)" in result.output
    table = pd.read_parquet(out / "runs.parquet")
    assert table["seed"].tolist() == [2, 3, 4, 5]
    expected = run_campaign(tmp_path / "lib", load_params(params_file), runs=4, seed0=2,
                            executor=LocalExecutor(1))
    pd.testing.assert_frame_equal(table, expected.table)
    assert json.loads((out / "summary.json").read_text())["campaign"]["n_runs"] == 4
    again = invoke("--runs", "4", "--seed0", "2", "--params", str(params_file), "-o", str(out))
    assert again.exit_code == 0, again.output
    assert "4 runs (0 simulated now)" in again.output


def test_local_dask_cluster(tmp_path, params_file):
    out = tmp_path / "mc"
    result = invoke("--runs", "2", "--params", str(params_file), "--t-max", "30", "--dask",
                    "--workers", "2", "-o", str(out))
    assert result.exit_code == 0, result.output
    table = pd.read_parquet(out / "runs.parquet")
    assert table["seed"].tolist() == [0, 1]
    assert (table["total_time_s"] <= 30.0).all()


def test_observe_keeps_every_mission(tmp_path, params_file):
    out = tmp_path / "mc"
    result = invoke("--runs", "2", "--params", str(params_file), "--t-max", "20", "--observe",
                    "--workers", "1", "-o", str(out))
    assert result.exit_code == 0, result.output
    for seed in (0, 1):
        mission = Mission.open(out / "missions" / f"seed-{seed:06d}")
        assert mission.meta.attributes["simulator"]["observe"] is True
    table = pd.read_parquet(out / "runs.parquet")
    assert not table["returned"].any()
    assert json.loads((out / "campaign.json").read_text())["keep_missions"] is True


def test_other_parameters_exit_2_unless_force(tmp_path, params_file):
    out = tmp_path / "mc"
    args = ("--runs", "1", "--params", str(params_file), "-o", str(out))
    assert invoke(*args, "--t-max", "20").exit_code == 0
    result = invoke(*args, "--t-max", "25")
    assert result.exit_code == 2
    assert "holds a campaign with other parameters" in result.output
    assert "Traceback" not in result.output
    forced = invoke(*args, "--t-max", "25", "--force")
    assert forced.exit_code == 0, forced.output
    assert pd.read_parquet(out / "runs.parquet")["total_time_s"].max() <= 25.0


@pytest.mark.parametrize("args, message", [
    (("--scheduler", "tcp://127.0.0.1:1", "--dask"), "either --scheduler ADDRESS or --dask"),
    (("--runs", "0"), "Invalid value for '--runs'"),
    (("--workers", "0"), "Invalid value for '--workers'"),
    (("--t-max", "-1"), "t_max_s must be > 0"),
])
def test_bad_options_exit_2(tmp_path, args, message):
    result = invoke(*args, "-o", str(tmp_path / "mc"))
    assert result.exit_code == 2
    assert message in result.output


def test_bad_params_file_exit_2(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("no_such_key = 1\n")
    result = invoke("--params", str(bad), "-o", str(tmp_path / "mc"))
    assert result.exit_code == 2
    assert "unknown key(s) ['no_such_key']" in result.output
    assert not (tmp_path / "mc").exists()


def finished_runs(out) -> set[int]:
    """Seeds whose mission a worker has written: each is written when its run has finished."""
    return {int(p.name.removeprefix("seed-")) for p in out.glob("missions/seed-*")}


def test_ctrl_c_keeps_finished_runs_and_the_same_command_resumes(tmp_path, params_file):
    out = tmp_path / "mc"
    args = ["sim", "montecarlo", "--runs", "12", "--params", str(params_file), "--workers", "2",
            "--t-max", "100", "--keep-missions", "-o", str(out)]
    # a session of its own: SIGINT to its process group is a terminal's Ctrl-C
    proc = subprocess.Popen([sys.executable, "-c", CLI_MAIN, *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True,
                            preexec_fn=ctrl_c_default)
    with reaped(proc):
        wait_while_running(proc, lambda: len(finished_runs(out)) >= 2)
        finished_at_signal = finished_runs(out)
        os.killpg(proc.pid, signal.SIGINT)
        _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert "rerun the same command to resume" in stderr
    kept = set(pd.read_parquet(out / "parts")["seed"])
    assert 2 <= len(kept) < 12 and not (out / "runs.parquet").exists()
    # every run that had finished is kept, and so is every run that was in progress
    assert kept >= finished_at_signal
    assert kept == finished_runs(out)
    resumed = CliRunner().invoke(cli, args)
    assert resumed.exit_code == 0, resumed.output
    assert f"12 runs ({12 - len(kept)} simulated now)" in resumed.output
    whole = run_campaign(tmp_path / "whole", replace(load_params(params_file), t_max_s=100.0),
                         runs=12, executor=LocalExecutor(2))
    pd.testing.assert_frame_equal(pd.read_parquet(out / "runs.parquet"), whole.table)


def one_error_line(result) -> str:
    assert result.exit_code == 2, result.output
    (line,) = result.stderr.splitlines()
    assert line.startswith("cptlogs: error: ")
    return line


@pytest.mark.parametrize("args, message", [
    (("montecarlo", "--seed0", str(2**70), "--runs", "1"),
     f"the last seed {2**70} (seed0 {2**70} + runs - 1) exceeds the largest seed 2**63"),
    (("montecarlo", "--runs", "1000001"), "runs = 1000001 is more than the 1000000 runs"),
    (("montecarlo", "--t-max", "1e9"), "is 1e+11 steps, more than the limit of 2000000 steps"),
    (("montecarlo", "--workers", "1000000"), "workers = 1000000 is more than 4 processes per"),
    (("run", "--seed", str(2**70)), f"seed {2**70} is too large: seeds must be at most"),
    (("run", "--t-max", "1e9"), "is 1e+11 steps, more than the limit of 2000000 steps"),
])
def test_what_cannot_fit_exits_2_with_one_line(tmp_path, args, message):
    message = message.replace("2**63", str(2**63 - 1))
    result = CliRunner().invoke(cli, ["sim", *args, "-o", str(tmp_path / "out")])
    assert message in one_error_line(result)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("text, message", [
    ("dt_s = 1e-9\n", "dt_s = 1e-09 s is 1.12e+12 steps, more than the limit of 2000000"),
    ("release_rate_hz = 1e7\n", "keeps about 1.41e+09 filaments alive (each lives about 141 s), "
                                "more than the limit of 50000"),
])
def test_params_that_cannot_fit_exit_2_with_one_line(tmp_path, text, message):
    (tmp_path / "p.toml").write_text(text)
    for command in ("run", "montecarlo"):
        result = CliRunner().invoke(cli, ["sim", command, "--params", str(tmp_path / "p.toml"),
                                          "-o", str(tmp_path / "out")])
        assert message in one_error_line(result)


def test_force_never_deletes_a_directory_that_is_not_a_campaign(tmp_path):
    out = tmp_path / "thesis"
    out.mkdir()
    (out / "thesis.tex").write_text("years of work")
    (out / "summary.md").write_text("my summary")
    result = invoke("--runs", "1", "--t-max", "5", "-o", str(out), "--force")
    assert "holds no Monte Carlo campaign (campaign.json): choose another (or an empty) " \
           "results directory; force replaces only a Monte Carlo campaign" in \
           one_error_line(result)
    assert sorted(p.name for p in out.iterdir()) == ["summary.md", "thesis.tex"]
    assert (out / "summary.md").read_text() == "my summary"


def test_a_results_directory_of_the_previous_format_is_a_one_line_error(tmp_path, params_file):
    out = tmp_path / "old"
    out.mkdir()
    manifest = {"format": "cptlogs-montecarlo/1", "params_hash": "0" * 16, "observe": False,
                "keep_missions": False, "params": {}}
    (out / "campaign.json").write_text(json.dumps(manifest))
    result = invoke("--runs", "1", "--params", str(params_file), "-o", str(out))
    assert result.exit_code == 2
    assert "format cptlogs-montecarlo/1 (this version writes cptlogs-montecarlo/2" in \
        result.output
    assert "rerun with force" in result.output and "Traceback" not in result.output
    assert len(result.output.strip().splitlines()) == 1


def test_campaign_flies_the_declarer_asked(tmp_path, params_file):
    out = tmp_path / "mc"
    result = invoke("--runs", "1", "--params", str(params_file), "--workers", "1",
                    "--method", "upflow_cluster", "--param", "k=2", "--keep-missions",
                    "-o", str(out))
    assert result.exit_code == 0, result.output
    params = json.loads((out / "campaign.json").read_text())["params"]
    assert (params["declarer"], params["declarer_params"]) == ("upflow_cluster", {"k": 2})
    mission = Mission.open(out / "missions" / "seed-000000")
    assert mission.meta.attributes["simulator"]["declarer"]["method"] == "upflow_cluster"
    other = invoke("--runs", "1", "--params", str(params_file), "--workers", "1",
                   "-o", str(out))  # the default declarer is another campaign
    assert other.exit_code == 2 and "holds a campaign with other parameters" in other.stderr
    bad = invoke("--runs", "1", "--declarer", "nope", "-o", str(tmp_path / "bad"))
    assert bad.exit_code == 2 and "unknown declaration method 'nope'" in bad.stderr
    assert "cptlogs: warning: --declarer is deprecated: use --method\n" in bad.stderr
