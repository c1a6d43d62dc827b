"""``cptlogs export`` through click's CliRunner: every format, the declare options, --force,
and one-line refusals with exit status 2."""

import json
from pathlib import Path

import pytest
import xarray as xr
from click.testing import CliRunner

from cptlogs.cli.main import cli
from cptlogs.errors import ExportError
from cptlogs.export import FORMATS, export, write_csv, write_mcap
from cptlogs.ingest import ingest
from tests.conftest import small_mission

SCI = Path(__file__).resolve().parents[2] / "data_samples" / "sci_mission"


def run(*args: str):
    return CliRunner().invoke(cli, ["export", *map(str, args)])


@pytest.fixture
def mission_dir(tmp_path) -> Path:
    return small_mission(120).write(tmp_path / "m")


@pytest.mark.parametrize("to", sorted(FORMATS))
def test_every_format(mission_dir, tmp_path, to):
    out = tmp_path / f"out.{to}"
    result = run(mission_dir, "--to", to, "-o", out)
    assert result.exit_code == 0, result.output
    assert result.output == f"wrote {out}\n" and out.exists()
    again = run(mission_dir, "--to", to, "-o", out)
    assert again.exit_code == 2 and "already exists" in again.output and "(--force)" in again.output
    assert run(mission_dir, "--to", to, "-o", out, "--force").exit_code == 0


def test_the_declare_options_choose_the_declaration(mission_dir, tmp_path):
    out = tmp_path / "m.geojson"
    assert run(mission_dir, "--to", "geojson", "-o", out, "--lam", "0.5").exit_code == 0
    lcdps = [f for f in json.loads(out.read_text())["features"]
             if f["properties"]["kind"] == "lcdp"]
    assert run(mission_dir, "--to", "geojson", "-o", out, "--force", "--eps", "7",
               "--lam", "0.0").exit_code == 0
    doc = json.loads(out.read_text())
    fewer = [f for f in doc["features"] if f["properties"]["kind"] == "lcdp"]
    assert len(lcdps) != len(fewer)
    nc = tmp_path / "m.nc"
    assert run(mission_dir, "--to", "netcdf", "-o", nc, "--eps", "7").exit_code == 0
    with xr.open_dataset(nc, group="lcdps") as ds:
        assert ds["declaration"].attrs["param_eps_m"] == 7.0


def test_a_mission_without_origin_is_refused_on_one_line(tmp_path):
    runner = CliRunner()
    assert runner.invoke(cli, ["ingest", str(SCI), "-o", str(tmp_path / "sci")]).exit_code == 0
    for to in ("geojson", "kml"):
        result = run(tmp_path / "sci", "--to", to, "-o", tmp_path / f"sci.{to}")
        assert result.exit_code == 2
        assert result.output.count("\n") == 1 and "Traceback" not in result.output
        assert "cptlogs: error: mission 'sci-sample' has no origin" in result.output
        assert not (tmp_path / f"sci.{to}").exists()


def test_refusals(mission_dir, tmp_path):
    inside = run(mission_dir, "--to", "kml", "-o", mission_dir / "m.kml")
    assert inside.exit_code == 2 and "lies inside" in inside.output
    unknown = run(mission_dir, "--to", "shapefile", "-o", tmp_path / "x")
    assert unknown.exit_code == 2 and "'shapefile' is not one of" in unknown.output
    missing = run(tmp_path / "nothing", "--to", "csv", "-o", tmp_path / "x")
    assert missing.exit_code == 2 and "not a mission dataset" in missing.output
    assert not (tmp_path / "x").exists()


def test_the_python_api_names_the_formats(tmp_path):
    with pytest.raises(ExportError, match=r"unknown dataset export format 'mcap2': expected one of "
                                          r"csv, foxglove, geojson, kml"):
        export(small_mission(), "mcap2", tmp_path / "x")
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize(("to", "writer"), [("foxglove", write_mcap), ("csv", write_csv)])
def test_force_never_replaces_the_log_the_mission_came_from(tmp_path, to, writer):
    # before: the log (cptlogs' own MCAP or CSV, so stamped: the samples, a simulated
    # mission's logs) was replaced by the export, the mission's raw data lost
    log = writer(small_mission(), tmp_path / f"log.{to}")
    ingest([log], tmp_path / "m")
    files = sorted(log.rglob("*")) if log.is_dir() else [log]
    before = [f.read_bytes() for f in files]
    result = run(tmp_path / "m", "--to", to, "-o", log, "--force")
    assert result.exit_code == 2 and result.stderr.count("\n") == 1, result.output
    assert "that mission 'm1' was ingested from (the same SHA-256): cptlogs never " \
           "replaces a mission's input" in result.stderr
    assert [f.read_bytes() for f in files] == before
    assert run(tmp_path / "m", "--to", to, "-o", tmp_path / "x", "--force").exit_code == 0
    assert run(tmp_path / "m", "--to", to, "-o", tmp_path / "x", "--force").exit_code == 0
