"""MOOS-IvP alogs through the CLI: the simulator's export, its round trip to the vehicle's
declaration, force, and damaged input."""

import gzip
import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from cptlogs import Mission
from cptlogs.cli.main import cli
from cptlogs.errors import OutputError
from cptlogs.export.alogwrite import write_alog
from cptlogs.ingest import ingest
from tests.conftest import assert_declares_as_online

SAMPLES = Path(__file__).resolve().parents[2] / "data_samples"
FAST = "t_max_s = 20.0\nspinup_s = 10.0\n"


@pytest.fixture(scope="module")
def duck(tmp_path_factory):
    """The duck sample (simulated seed 16) as a mission, and its alog export."""
    folder = tmp_path_factory.mktemp("duck")
    mission = ingest([SAMPLES / "duck_mission.mcap"], folder / "m").mission
    return mission, write_alog(mission, folder / "duck.alog")


@pytest.mark.parametrize("name", ["duck.alog", "duck.alog.gz"])
def test_alog_export_replays_the_vehicle_declaration(tmp_path, duck, name):
    online = json.loads((SAMPLES / "duck_mission.online.json").read_text())
    path = write_alog(duck[0], tmp_path / name)
    runner = CliRunner()
    res = runner.invoke(cli, ["ingest", str(path), "--profile", "moos-nav",
                              "-o", str(tmp_path / "m")])
    assert res.exit_code == 0, res.output
    mission = Mission.open(tmp_path / "m")
    assert mission.meta.provenance[0].format == "alog"
    assert mission.meta.provenance[0].complete
    for stream in ("nav", "flow", "chem", "behavior"):
        assert len(mission.table(stream)) == len(duck[0].table(stream)), stream
    assert_declares_as_online(runner, tmp_path / "m", online)


def test_alog_export_with_origin_round_trips_lat_lon(tmp_path, duck):
    origin = duck[0].meta.origin
    res = CliRunner().invoke(cli, ["ingest", str(duck[1]), "-o", str(tmp_path / "m"),
                                   "--origin", f"{origin.lat},{origin.lon}"])
    assert res.exit_code == 0, res.output
    assert "which an alog does not record" in res.output
    nav, before = Mission.open(tmp_path / "m").nav, duck[0].nav
    assert nav["x_m"].tolist() == before["x_m"].tolist()
    assert nav["lat"].to_numpy() == pytest.approx(before["lat"].to_numpy(), abs=1e-9)


def test_sim_run_exports_an_alog_and_force_replaces_only_its_own(tmp_path):
    params = tmp_path / "p.toml"
    params.write_text(FAST)
    path = tmp_path / "m.alog"
    args = ["sim", "run", "--params", str(params), "-o", str(tmp_path / "m"),
            "--export", "alog", str(path)]
    runner = CliRunner()
    res = runner.invoke(cli, args)
    assert res.exit_code == 0, res.output
    assert path.read_text().startswith("%% LOGFILE:       m.alog\n")
    res = runner.invoke(cli, ["ingest", str(path), "-o", str(tmp_path / "back")])
    assert res.exit_code == 0, res.output
    assert len(Mission.open(tmp_path / "back").chem) == len(Mission.open(tmp_path / "m").chem)
    assert runner.invoke(cli, [*args, "--force"]).exit_code == 0
    foreign = tmp_path / "pLogger.alog"
    foreign.write_text("%% LOGSTART 1767225600\n0.0 NAV_X pNav 1\n")
    with pytest.raises(OutputError, match="is not a MOOS alog written by cptlogs"):
        write_alog(Mission.open(tmp_path / "m"), foreign, force=True)
    assert foreign.read_text().endswith("NAV_X pNav 1\n")


def test_garbage_alog_exits_2_with_one_line(tmp_path):
    for name, data in (("noise.alog", bytes(range(256)) * 4),
                       ("noise.alog.gz", gzip.compress(b"\x00" * 1000)),
                       ("empty.alog", b"")):
        path = tmp_path / name
        path.write_bytes(data)
        res = CliRunner().invoke(cli, ["ingest", str(path), "-o", str(tmp_path / "m")])
        assert res.exit_code == 2, (name, res.output)
        assert "not a MOOS alog" in res.output and res.output.count("\n") == 1


def test_cut_short_alog_is_incomplete_and_strict_refuses(tmp_path, duck):
    data = duck[1].read_bytes()
    path = tmp_path / "cut.alog"
    path.write_bytes(data[: len(data) // 2])
    res = CliRunner().invoke(cli, ["ingest", str(path), "-o", str(tmp_path / "m")])
    assert res.exit_code == 0, res.output
    assert "does not end with a newline" in res.output
    assert not Mission.open(tmp_path / "m").meta.provenance[0].complete
    res = CliRunner().invoke(cli, ["ingest", str(path), "-o", str(tmp_path / "s"), "--strict"])
    assert res.exit_code == 2 and "damaged or cut short" in res.output


def test_formats_lists_alog_and_moos_nav():
    out = CliRunner().invoke(cli, ["formats"]).output
    assert "  alog " in out and "  moos-nav " in out
