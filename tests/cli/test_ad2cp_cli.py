"""``cptlogs ingest FILE.ad2cp``, then ``validate`` and ``info``, through click's CliRunner."""

import re
from pathlib import Path

import pytest
from click.testing import CliRunner
from fuzzkit.ad2cpfile import dual_profile

from cptlogs import Mission
from cptlogs.cli.main import cli

ADCP = Path(__file__).parents[1] / "data" / "adcp"


@pytest.fixture
def runner():
    return CliRunner()


def test_ingest_validate_info(runner, tmp_path):
    out = tmp_path / "m"
    result = runner.invoke(cli, ["ingest", str(ADCP / "Sig1000_online.ad2cp"), "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert "flow      59 rows" in result.output
    assert "profile   59 times x 21 cells" in result.output
    assert "1 stretches of instrument text between records skipped" in result.output
    valid = runner.invoke(cli, ["validate", str(out)])
    assert valid.exit_code == 0 and "valid cptlogs.mission/3 dataset" in valid.output
    info = runner.invoke(cli, ["info", str(out)])
    assert "profile    59 times x 21 cells, 0.60-10.60 m" in info.output
    mission = Mission.open(out)
    assert mission.meta.provenance[0].format == "ad2cp"
    assert mission.meta.provenance[0].complete is False  # cut inside its last record


def test_garbage_is_one_line_and_exit_2(runner, tmp_path):
    junk = tmp_path / "junk.ad2cp"
    junk.write_bytes(b"\xa5" * 3000)
    result = runner.invoke(cli, ["ingest", str(junk), "-o", str(tmp_path / "m")])
    assert result.exit_code == 2
    assert result.output.strip().count("\n") == 0
    assert "not a readable Nortek AD2CP file" in result.output
    assert not (tmp_path / "m").exists()


def test_a_file_without_a_usable_cell_is_one_line_and_exit_2(runner, tmp_path):
    result = runner.invoke(cli, ["ingest", str(ADCP / "Sig500_last_ensemble_is_whole.ad2cp"),
                                 "-o", str(tmp_path / "m")])
    assert result.exit_code == 2, result.output
    assert "no ensemble gives a usable water velocity" in result.output.splitlines()[-1]


def test_formats_lists_ad2cp_with_its_extra(runner):
    result = runner.invoke(cli, ["formats"])
    line = next(x for x in result.output.splitlines() if x.strip().startswith("ad2cp"))
    assert "cptlogs[adcp]" in line


def test_the_info_help_example_shows_the_profile_line_alone(runner, tmp_path, monkeypatch):
    """``info --help``'s ingest then ``info | grep`` example, run from the repository root
    as a clone's user would (the output in tmp_path): the pattern keeps one line, the
    profile summary of the file's 100 ensembles of 70 cells."""
    examples = [line.strip() for line in runner.invoke(cli, ["info", "--help"]).output
                .splitlines() if line.strip().startswith("cptlogs ")]
    ingest, info = examples[-2:]
    out = tmp_path / "sig500"
    monkeypatch.chdir(Path(__file__).parents[2])
    args = ingest.split()[1:]
    assert args[-2:] == ["-o", "out/sig500"]
    assert runner.invoke(cli, [*args[:-1], str(out)]).exit_code == 0
    command, pattern = info.split(" | grep ")
    assert command == "cptlogs info out/sig500" and pattern == "'^profile'"
    text = runner.invoke(cli, ["info", str(out)]).stdout
    kept = [line for line in text.splitlines() if re.search(pattern.strip("'"), line)]
    assert len(kept) == 1 and kept[0].startswith("profile    100 times x 70 cells, ")
    assert sum("profile" in line for line in text.splitlines()) > 1  # a plain grep's lines
def test_dual_profile_with_the_plan_key_validates(runner, tmp_path):
    """The spliced dual-profile file, its averaged plan chosen in a profile: both plans kept."""
    path = dual_profile(ADCP / "Sig1000_dp_echo.ad2cp", ADCP / "Sig1000_online.ad2cp",
                        tmp_path / "dual.ad2cp", correlated_average=True)
    profile = tmp_path / "avg.toml"
    profile.write_text('[flow]\nplan = "averaged"\n')
    out = tmp_path / "m"
    result = runner.invoke(cli, ["ingest", str(path), "--profile", str(profile), "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert "flow      3 rows" in result.output
    assert "averaged profiles used for flow (3 ensembles, 29 cells, 1 Hz): [flow] plan = " \
           "'averaged'" in result.output
    assert runner.invoke(cli, ["validate", str(out)]).exit_code == 0
    cells = Mission.open(out).flow_profile
    per_time = cells.groupby("time")["cell"].transform("count")
    assert len(cells) == 59 * 21 + 3 * 29 and set(per_time) == {21, 29}
    assert cells.loc[per_time == 29, "used"].any() and not cells.loc[per_time == 21, "used"].any()
    mission = Mission.open(out)
    assert mission.meta.ingest.profile["flow"]["plan"] == "averaged"


def test_a_plan_the_file_lacks_is_one_line_and_exit_2(runner, tmp_path):
    profile = tmp_path / "burst.toml"
    profile.write_text('[flow]\nplan = "burst"\n')
    result = runner.invoke(cli, ["ingest", str(ADCP / "Sig100_avg.ad2cp"), "--profile",
                                 str(profile), "-o", str(tmp_path / "m")])
    assert result.exit_code == 2, result.output
    assert result.output.strip().splitlines()[-1].endswith(
        "[flow] plan = 'burst' but the file has no burst velocity profiles (record ID 0x15); "
        "it has averaged ones")
    assert not (tmp_path / "m").exists()
