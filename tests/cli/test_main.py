"""The command line's error boundary: one line, exit 2, and the flag of the error's option."""

import click
import pytest
from click.testing import CliRunner

from cptlogs.cli.main import LazyGroup, cli
from cptlogs.errors import CptlogsError, IngestError, OutputExistsError
from tests.conftest import write_json_mcap


def _group_raising(error: Exception) -> click.Group:
    @click.group(cls=LazyGroup)
    def group() -> None:
        """A group with one failing command."""

    @group.command()
    @click.option("--profile")
    @click.option("--allow-disjoint", is_flag=True)
    @click.option("--force", is_flag=True)
    def fail(**_: object) -> None:
        raise error

    return group


@pytest.mark.parametrize(("error", "line"), [
    (CptlogsError("plain"), "cptlogs: error: plain\n"),
    (IngestError("give a profile", option="profile"),
     "cptlogs: error: give a profile (--profile)\n"),
    (CptlogsError("x", option="allow_disjoint"), "cptlogs: error: x (--allow-disjoint)\n"),
    (OutputExistsError("out exists"), "cptlogs: error: out exists (--force)\n"),
    (CptlogsError("x", option=("force", "eps_m")), "cptlogs: error: x (--force)\n"),
    (CptlogsError("x", option="eps_m"), "cptlogs: error: x\n"),  # no --eps-m: no hint
])
def test_the_cli_adds_the_flag_of_the_option(error, line):
    result = CliRunner().invoke(_group_raising(error), ["fail"])
    assert result.exit_code == 2 and result.stderr == line


def test_an_option_is_the_library_concept_not_a_flag():
    assert IngestError("m", option="strict").option == "strict"
    assert IngestError("m").option is None
    assert OutputExistsError("m").option == "force"


def test_ingest_without_a_layout_says_profile_then_the_flag(tmp_path):
    log = write_json_mcap(tmp_path / "a.mcap", [("/odom", 1_700_000_000_000_000_000, {"a": 1})])
    result = CliRunner().invoke(cli, ["ingest", str(log), "-o", str(tmp_path / "m")])
    assert result.exit_code == 2
    assert result.stderr.endswith("the file has topics ['/odom']; give a profile (--profile)\n")


def test_sweep_values_name_the_parameter_then_the_flag(mission, tmp_path):
    out = tmp_path / "m"
    mission.write(out)
    result = CliRunner().invoke(cli, ["sweep", str(out), "--eps", "3:1", "-o",
                                      str(tmp_path / "s.parquet")])
    assert result.exit_code == 2
    assert result.stderr == ("cptlogs: error: eps_m values '3:1' is empty: the end is below the "
                             "start (--eps)\n")


def _stderr(*args: object) -> str:
    result = CliRunner().invoke(cli, [str(a) for a in args])
    assert result.exit_code == 2, result.output
    return result.stderr


def test_a_swept_parameter_error_hints_the_flag_as_typed(mission, tmp_path):
    out = mission.write(tmp_path / "m")
    rows = tmp_path / "s.parquet"
    cluster = ("sweep", out, "--method", "upflow_cluster", "-o", rows)
    assert _stderr(*cluster, "--param", "radius_m=1:x") == (
        "cptlogs: error: radius_m values '1:x' is not a list v1,v2,... or a range a:b:step "
        "(--param radius_m)\n")
    assert CliRunner().invoke(cli, [str(a) for a in (*cluster, "--param", "radius_m=2")]) \
        .exit_code == 0  # the flag of the hint works
    assert _stderr("sweep", out, "--n-dec", "2.5", "-o", rows) == (
        "cptlogs: error: n_dec values '2.5' must contain whole numbers only (--n-dec)\n")
    assert _stderr("sweep", out, "--param", "n_dec=2:1", "-o", rows).endswith(
        "n_dec values '2:1' is empty: the end is below the start (--param n_dec)\n")
    assert _stderr(*cluster, "--param", "radius_m=-1,-2", "--force").endswith(
        "radius_m must be a positive number of metres, got -1.0 (--param radius_m)\n")


def test_a_declarer_parameter_error_hints_its_option(mission, tmp_path):
    out = mission.write(tmp_path / "m")
    assert _stderr("declare", out, "--eps", "-1") == (
        "cptlogs: error: eps_m must be a positive number of metres, got -1.0 (--eps)\n")
    assert _stderr("declare", out, "--n-dec", "8").endswith(
        "n_dec (8) must not exceed n_m (6) (--n-dec, or --n-m)\n")
    assert _stderr("declare", out, "--param", "eps_m=-1").endswith("(--param eps_m)\n")
    assert _stderr("declare", out, "--method", "upflow_cluster", "--param", "k=1.5").endswith(
        "upflow_cluster parameter k must be a whole number, got '1.5' (--param k)\n")
    assert _stderr("sim", "run", "--method", "upflow_cluster", "--param", "k=1.5",
                   "-o", tmp_path / "sim").endswith("got '1.5' (--param k)\n")
    assert _stderr("sim", "run", "--param", "k=3", "-o", tmp_path / "sim").endswith(
        "its parameters are eps_m, n_dec, n_m, n_ini, estimate, lam_s, threshold (--param k)\n")
    toml = tmp_path / "p.toml"
    toml.write_text("[siz]\neps_m = -1.0\n")
    assert _stderr("sim", "run", "--params", toml, "-o", tmp_path / "sim").endswith(
        "[siz]: eps_m must be a positive number of metres, got -1.0 (--param eps_m)\n")
    assert not (tmp_path / "sim").exists()
