"""``cptlogs ingest``, ``validate`` and ``info`` through click's CliRunner."""

import pandas as pd
import pytest
from click.testing import CliRunner

from cptlogs import Mission
from cptlogs.cli.main import cli
from cptlogs.export import write_csv, write_mcap


@pytest.fixture
def runner():
    return CliRunner()


def test_ingest_info_validate(runner, mission, tmp_path):
    log = write_mcap(mission, tmp_path / "log.mcap")
    out = tmp_path / "m"
    result = runner.invoke(cli, ["ingest", str(log), "-o", str(out), "--mission-id", "dive3"])
    assert result.exit_code == 0, result.output
    assert f"wrote {out} (mission dive3)" in result.output
    assert "nav       60 rows" in result.output
    assert Mission.open(out).meta.mission_id == "dive3"
    info = runner.invoke(cli, ["info", str(out)])
    assert info.exit_code == 0
    assert "hits       " in info.output and "duration   5.9 s" in info.output
    valid = runner.invoke(cli, ["validate", str(out)])
    assert valid.exit_code == 0 and "valid cptlogs.mission/3 dataset" in valid.output


def test_mixed_inputs_merge_streams(runner, mission, tmp_path):
    nav_only = Mission.build("n", nav=mission.nav)
    chem_only = Mission.build("c", chem=mission.chem, flow=mission.flow)
    log = write_mcap(nav_only, tmp_path / "nav.mcap")
    folder = write_csv(chem_only, tmp_path / "sensors")
    result = runner.invoke(cli, ["ingest", str(log), str(folder), "-o", str(tmp_path / "m")])
    assert result.exit_code == 0, result.output
    assert Mission.open(tmp_path / "m").streams == ("nav", "flow", "chem")


@pytest.mark.parametrize(("args", "message"), [
    (["ingest", "{tmp}/absent.mcap", "-o", "{tmp}/m"], "absent.mcap does not exist"),
    (["ingest", "{log}", "-o", "{tmp}/m", "--origin", "north"],
     "origin 'north': expected LAT,LON in degrees (--origin)"),
    (["ingest", "{log}", "-o", "{tmp}/m", "--profile", "{tmp}/none.toml"], "no shipped profile"),
    (["ingest", "{log}", "-o", "{tmp}"], "holds or lies inside"),
    (["info", "{tmp}"], "not a mission dataset"),
    (["validate", "{tmp}"], "1 problem;"),
    (["ingest", "{log}", "-o", "{tmp}/m", "--time-offset", "600"],
     "--time-offset '600': expected INPUT=SECONDS"),
    (["ingest", "{log}", "-o", "{tmp}/m", "--time-offset", "log.mcap=soon"],
     "--time-offset 'log.mcap=soon': expected INPUT=SECONDS"),
    (["ingest", "{log}", "-o", "{tmp}/m", "--time-offset", "other.mcap=1"],
     "time offset for 'other.mcap' matches no input"),
    (["ingest", "{log}", "-o", "{tmp}/m", "--declination", "400"],
     "declination declination_deg = 400.0: expected an angle in [-180, 180] degrees"),
])
def test_bad_input_is_one_line_and_exit_2(runner, mission, tmp_path, args, message):
    log = write_mcap(mission, tmp_path / "log.mcap")
    argv = [a.format(tmp=tmp_path, log=log) for a in args]
    result = runner.invoke(cli, argv)
    assert result.exit_code == 2
    assert message in result.output
    assert "Traceback" not in result.output
    errors = [line for line in result.output.splitlines() if line.startswith("cptlogs: error:")]
    assert len(errors) == 1


def test_profile_option(runner, tmp_path, json_mcap):
    log = json_mcap(tmp_path / "a.mcap", [("/fluoro", 10**18 + i, {"v": 2.0}) for i in range(3)])
    (tmp_path / "p.toml").write_text('[chem]\ntopic = "/fluoro"\nvalue = "v"\nscale = 0.5\n')
    result = runner.invoke(cli, ["ingest", str(log), "-o", str(tmp_path / "m"),
                                 "--profile", str(tmp_path / "p.toml")])
    assert result.exit_code == 0, result.output
    assert Mission.open(tmp_path / "m").chem["value"].tolist() == [1.0, 1.0, 1.0]


def test_profile_default_is_the_name_info_prints(runner, mission, tmp_path):
    log = write_mcap(mission, tmp_path / "log.mcap")
    result = runner.invoke(cli, ["ingest", str(log), "-o", str(tmp_path / "m"),
                                 "--profile", "default"])
    assert result.exit_code == 0, result.output
    info = runner.invoke(cli, ["info", str(tmp_path / "m")])
    assert "ingest     profile default\n" in info.output


def test_formats_lists_readers_and_shipped_profiles(runner):
    result = runner.invoke(cli, ["formats"])
    assert result.exit_code == 0
    for name in ("mcap", "csv", "pd0", "default", "ros2-navsat", "ros2-odometry"):
        assert f"  {name} " in result.output


def test_dry_run_writes_nothing(runner, mission, tmp_path):
    log = write_mcap(mission, tmp_path / "log.mcap")
    result = runner.invoke(cli, ["ingest", str(log), "--dry-run"])
    assert result.exit_code == 0, result.output
    assert "nav       60 rows, 2023-11-14T22:13:20.000000000Z .. " in result.output
    assert "dry run: nothing written" in result.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.mcap"]


def test_several_profiles_combine_per_stream(runner, tmp_path, json_mcap):
    msgs = [("/gps/fix", 10**18 + i * 10**9, {"latitude": 36.0, "longitude": -75.0 + i * 1e-5,
                                             "header": {"stamp": {"sec": 10**9 + i,
                                                                  "nanosec": 0}}})
            for i in range(3)]
    msgs += [("/fluoro", 10**18 + i * 10**9, {"v": 0.5}) for i in range(3)]
    log = json_mcap(tmp_path / "a.mcap", msgs)
    (tmp_path / "chem.toml").write_text('[chem]\ntopic = "/fluoro"\nvalue = "v"\n')
    result = runner.invoke(cli, ["ingest", str(log), "-o", str(tmp_path / "m"), "--profile",
                                 "ros2-navsat", "--profile", str(tmp_path / "chem.toml")])
    assert result.exit_code == 0, result.output
    back = Mission.open(tmp_path / "m")
    assert back.streams == ("nav", "chem")
    assert back.nav["time"].iloc[0].value == 10**18  # header.stamp, as the shipped profile says


def test_progress_bar_on_large_inputs(runner, mission, tmp_path, monkeypatch):
    import cptlogs.cli.ingest as command

    monkeypatch.setattr(command, "PROGRESS_BYTES", 0)
    log = write_mcap(mission, tmp_path / "log.mcap")
    result = runner.invoke(cli, ["ingest", str(log), "-o", str(tmp_path / "m")])
    assert result.exit_code == 0, result.output
    assert result.output.startswith("reading")  # a terminal would show the bar itself


def test_streams_far_apart_in_time_warn(runner, mission, tmp_path):
    late = mission.chem.assign(time=mission.chem["time"] + pd.Timedelta(10, "min"))
    log = write_mcap(Mission.build("x", nav=mission.nav, chem=late), tmp_path / "log.mcap")
    result = runner.invoke(cli, ["ingest", str(log), "-o", str(tmp_path / "m")])
    assert result.exit_code == 0
    assert "streams do not overlap in time" in result.output
    assert "warning: chem starts 10 min after the first stream" in result.output


def test_disjoint_inputs_are_refused_then_aligned(runner, mission, tmp_path):
    """Nav and chem logged by two machines, the chem one on a clock an hour behind."""
    nav = write_mcap(Mission.build("n", nav=mission.nav), tmp_path / "nav.mcap")
    early = mission.chem.assign(time=mission.chem["time"] - pd.Timedelta(1, "h"))
    chem = write_mcap(Mission.build("c", chem=early, flow=mission.flow.assign(
        time=mission.flow["time"] - pd.Timedelta(1, "h"))), tmp_path / "chem.mcap")
    out = str(tmp_path / "m")
    refused = runner.invoke(cli, ["ingest", str(nav), str(chem), "-o", out])
    assert refused.exit_code == 2 and "Traceback" not in refused.output
    (line,) = refused.output.splitlines()
    assert line.startswith("cptlogs: error: the inputs do not overlap in time: ")
    assert "chem.mcap (2023-11-14T21:13:20.000000000Z .. 2023-11-14T21:13:25.900000000Z, " \
           "5.9 s) ends 1 h before" in line  # 3594.1 s, to the minute
    assert line.endswith("(--time-offset, or --allow-disjoint)")
    aligned = runner.invoke(cli, ["ingest", str(nav), str(chem), "-o", out,
                                  "--time-offset", "chem.mcap=3600"])
    assert aligned.exit_code == 0, aligned.output
    info = runner.invoke(cli, ["info", out]).output
    assert "duration   5.9 s" in info
    assert f"input      {chem} (mcap), time offset +3600 s" in info
    assert "chem: 60 rows, 2023-11-14T22:13:20.000000000Z .. 2023-11-14T22:13:25.900000000Z " \
           "(shifted +3600 s)" in info
    allowed = runner.invoke(cli, ["ingest", str(nav), str(chem), "-o", out, "--force",
                                  "--allow-disjoint"])
    assert allowed.exit_code == 0, allowed.output
    info = runner.invoke(cli, ["info", out]).output
    assert "duration   1 h" in info and "flow       6 rows, 1 Hz, 5 s from t0\n" in info
    assert "nav        60 rows, 10 Hz, 5.9 s from t0 + 1 h\n" in info
