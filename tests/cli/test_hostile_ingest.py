"""``cptlogs ingest`` with hostile values: exit 2 and one line, nothing written.

Without these checks, a profile ``scale = nan`` or ``declination_deg = nan`` or a fluorometer
of only inf would end in an IndexError traceback, a clock offset of inf or 1e30 in
an OverflowError, 8e9 s would wrap int64 silently, and threshold -1 or
``origin_lat = true`` would be written into a dataset.
"""

import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from cptlogs.cli.main import cli

SCI = Path(__file__).resolve().parents[2] / "data_samples" / "sci_mission"


@pytest.mark.parametrize(("profile", "message"), [
    ("[chem]\nscale = nan\n", "[chem] scale = nan: expected a finite number"),
    ("[chem]\noffset = inf\n", "[chem] offset = inf: expected a finite number"),
    ("[flow]\ndeclination_deg = nan\n", "[flow] declination_deg = nan: expected an angle"),
    ("[chem]\ntime_offset_s = inf\n", "time_offset_s = inf: expected a finite number"),
    ("[chem]\ntime_offset_s = 1e30\n", "is outside 1990-2100 UTC"),
    ("[chem]\ntime_offset_s = 8e9\n", "chem: time about the year 2280"),
    ("[mission]\nthreshold = -1\n", "[mission] threshold = -1: expected a finite number above 0"),
    ("[mission]\norigin_lat = true\norigin_lon = 1.0\n", "origin_lat = True: expected"),
    ("[chem]\nfull_scale = 0.1\n", "chem threshold 0.2 (mission metadata) is above full_scale"),
])
def test_hostile_profile_values(tmp_path, profile, message):
    (tmp_path / "p.toml").write_text(profile)
    result = CliRunner().invoke(cli, ["ingest", str(SCI), "-o", str(tmp_path / "m"),
                                      "--profile", str(tmp_path / "p.toml")])
    assert result.exit_code == 2, result.output
    assert result.stderr.startswith("cptlogs: error: ") and result.stderr.count("\n") == 1
    assert message in result.stderr
    assert not (tmp_path / "m").exists()


def test_fluorometer_of_only_inf(tmp_path):
    logs = tmp_path / "sci"
    shutil.copytree(SCI, logs)
    lines = (logs / "fluorometer.csv").read_text().splitlines()
    (logs / "fluorometer.csv").write_text(
        "\n".join([lines[0], *(line.split(",")[0] + ",inf" for line in lines[1:])]) + "\n")
    result = CliRunner().invoke(cli, ["ingest", str(logs), "-o", str(tmp_path / "m")])
    assert result.exit_code == 2, result.output
    assert "chem: none of the" in result.stderr and result.stderr.count("\n") == 1


def _refused(tmp_path, *args: str) -> str:
    result = CliRunner().invoke(cli, ["ingest", *args, "-o", str(tmp_path / "m")])
    assert result.exit_code == 2, result.output
    assert result.stderr.startswith("cptlogs: error: ") and result.stderr.count("\n") == 1
    assert not (tmp_path / "m").exists()
    return result.stderr


def test_an_input_given_twice_is_refused(tmp_path):
    # before: read twice and every row dropped again as a duplicate, exit 0
    logs = tmp_path / "sci"
    shutil.copytree(SCI, logs)
    for again in (str(logs), str(tmp_path / "." / "sci"), str(logs) + "/"):
        message = _refused(tmp_path, str(logs), again)
        assert f"input {logs} is given twice" in message and "give each input once" in message


def test_two_time_offsets_for_one_input_are_refused(tmp_path):
    # before: the last one silently won
    logs = tmp_path / "sci"
    shutil.copytree(SCI, logs)
    message = _refused(tmp_path, str(logs), "--time-offset", "sci=5",
                       "--time-offset", f"{logs}=6")
    assert f"two time offsets for input {logs} ('sci' and '{logs}')" in message
    message = _refused(tmp_path, str(logs), "--time-offset", "sci=5", "--time-offset", "sci=6")
    assert "--time-offset names 'sci' twice" in message
