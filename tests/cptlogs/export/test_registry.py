"""The one table of writers (cptlogs.export.registry): every entry exists, is offered by
the command of its kind, and its output reads back (ingest for a raw log, an independent
reader for a dataset export); the deprecated names still work, each with one note."""

import logging
import xml.etree.ElementTree as ET

import geojson
import numpy as np
import pandas as pd
import pytest
import xarray as xr
from click.testing import CliRunner
from mcap.reader import make_reader

from cptlogs.cli.export import export_cmd
from cptlogs.cli.main import cli
from cptlogs.cli.sim import run_cmd
from cptlogs.errors import ExportError
from cptlogs.export import FORMATS, RAW_LOGS, WRITERS, export, write_log
from cptlogs.export.registry import EXPORT, OLD_NAMES, RAW_LOG, lookup
from cptlogs.files.outputs import DirOutput, FileOutput
from cptlogs.ingest import ingest
from tests.conftest import small_mission

MISSION = small_mission(120)


def _choices(command, flag: str) -> list[str]:
    option = next(p for p in command.params if flag in p.opts)
    choice = option.type.types[0] if hasattr(option.type, "types") else option.type
    return list(choice.choices)


def test_every_entry_is_offered_by_the_command_of_its_kind():
    offered = {EXPORT: _choices(export_cmd, "--to"), RAW_LOG: _choices(run_cmd, "--export")}
    for name, writer in WRITERS.items():
        assert name in offered[writer.kind], name
        other = RAW_LOG if writer.kind == EXPORT else EXPORT
        assert name not in offered[other], name
    assert sorted(offered[EXPORT] + offered[RAW_LOG]) == sorted(WRITERS)
    assert set(FORMATS) | set(RAW_LOGS) == set(WRITERS) and not set(FORMATS) & set(RAW_LOGS)


@pytest.mark.parametrize("name", sorted(WRITERS))
def test_every_entry_names_a_writer_an_output_kind_and_a_real_extra(name):
    # the names are imported only when used: a misspelt one would fail only then
    writer = WRITERS[name]
    assert writer.name == name and callable(writer.function())
    assert isinstance(writer.output_kind(), FileOutput | DirOutput)
    assert writer.extra in (None, "export", "ros")


def _ingested(path, tmp_path, profiles=()):
    return ingest([path], tmp_path / "back", profile=list(profiles) or None).mission


def _same_streams(back, streams=("nav", "flow", "chem")):
    for stream in streams:
        assert len(back.table(stream)) == len(MISSION.table(stream)), stream
    assert np.array_equal(back.chem["value"].to_numpy(), MISSION.chem["value"].to_numpy())
    assert np.allclose(back.flow["east_mps"], MISSION.flow["east_mps"], atol=1e-12)


def _netcdf(path, tmp_path):
    with xr.open_dataset(path) as ds:
        chem = next(v for v in ds.data_vars if ds[v].size == len(MISSION.chem)
                    and np.allclose(ds[v].values, MISSION.chem["value"]))
        assert ds.attrs["featureType"] == "trajectory", chem


def _geojson(path, tmp_path):
    doc = geojson.loads(path.read_text())
    assert doc.is_valid
    track = next(f for f in doc["features"] if f["properties"]["kind"] == "track")
    assert len(track["geometry"]["coordinates"]) == len(MISSION.nav)
    assert track["geometry"]["coordinates"][0] == pytest.approx(
        [MISSION.nav["lon"][0], MISSION.nav["lat"][0]], abs=1e-9)


def _kml(path, tmp_path):
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    line = ET.parse(path).getroot().find(".//k:LineString/k:coordinates", ns)
    assert len(line.text.split()) == len(MISSION.nav)


def _foxglove(path, tmp_path):
    with open(path, "rb") as f:
        topics = {c.topic for c in make_reader(f).get_summary().channels.values()}
    assert {"/map/track", "/nav", "/adcp", "/fluorometer"} <= topics
    _same_streams(_ingested(path, tmp_path))


def _csv(path, tmp_path):
    chem = pd.read_csv(path / "chem.csv")
    assert chem["value"].tolist() == MISSION.chem["value"].tolist()
    assert len(pd.read_csv(path / "nav.csv")) == len(MISSION.nav)


def _raw(name):
    def check(path, tmp_path):
        back = _ingested(path, tmp_path, WRITERS[name].profiles)
        _same_streams(back, ("nav", "flow", "chem"))
        assert np.allclose(back.nav["x_m"], MISSION.nav["x_m"], atol=1e-6)
    return check


READ_BACK = {"netcdf": _netcdf, "geojson": _geojson, "kml": _kml, "foxglove": _foxglove,
             "csv": _csv, **{name: _raw(name) for name in RAW_LOGS}}
"""An independent read-back of each writer's output (a new entry needs one here)."""


def test_every_writer_has_a_read_back():
    assert set(READ_BACK) == set(WRITERS)


@pytest.mark.parametrize("name", sorted(WRITERS))
def test_every_output_reads_back(name, tmp_path):
    path = tmp_path / f"out-{name}"
    if WRITERS[name].kind == EXPORT:
        written = export(MISSION, name, path)
    else:
        written = write_log(MISSION, name, path)
    assert written == path and path.exists()
    assert WRITERS[name].output_kind().problem(path) is None  # stamped: force may replace it
    READ_BACK[name](path, tmp_path)


def test_a_name_of_the_other_kind_is_refused():
    with pytest.raises(ExportError, match="unknown dataset export format 'bag': expected one "
                                          "of csv, foxglove, geojson, kml, netcdf"):
        lookup("bag", EXPORT)
    with pytest.raises(ExportError, match="unknown raw log format 'netcdf': expected one of "
                                          "alog, bag, csv-log, mcap-log, rosbag2"):
        write_log(MISSION, "netcdf", "x")


@pytest.mark.parametrize(("kind", "old"), [(k, o) for k in OLD_NAMES for o in OLD_NAMES[k]])
def test_an_old_name_is_the_new_writer_with_one_warning(kind, old, caplog):
    with caplog.at_level(logging.WARNING, logger="cptlogs"):
        assert lookup(old, kind) is WRITERS[OLD_NAMES[kind][old]]
    [record] = caplog.records
    assert f"{old!r} is deprecated: use {OLD_NAMES[kind][old]!r}" in record.getMessage()


def test_the_old_names_on_the_command_line_note_the_new_once(tmp_path):
    mission = MISSION.write(tmp_path / "m")
    res = CliRunner().invoke(cli, ["export", str(mission), "--to", "mcap",
                                   "-o", str(tmp_path / "f.mcap")])
    assert res.exit_code == 0, res.output
    assert res.stderr == ("cptlogs: warning: dataset export 'mcap' is deprecated: use "
                          f"'foxglove' ({WRITERS['foxglove'].summary})\n")
    with open(tmp_path / "f.mcap", "rb") as f:
        assert "/map/track" in {c.topic for c in make_reader(f).get_summary().channels.values()}
