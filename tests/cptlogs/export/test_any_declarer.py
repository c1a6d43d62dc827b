"""Every format exports a declaration of any method: one evaluated at every sample
(``likelihood``) its declared source and no LCDP layers, which such a method does not
have; an LCDP method other than SIZ_M (``upflow_cluster``) its LCDPs without SIZ boxes."""

import json

import netCDF4
import pytest
from mcap.reader import make_reader

from cptlogs.export import FORMATS, export
from cptlogs.replay.declare import declare


@pytest.fixture(scope="module")
def by_method(missions):
    """The duck sample's declarations by the methods other than SIZ_M."""
    return {method: declare(missions["duck"], method)
            for method in ("likelihood", "upflow_cluster")}


@pytest.fixture
def likely(missions, by_method):
    result = by_method["likelihood"]
    assert not result.method.per_lcdp
    return missions["duck"], result


@pytest.fixture
def clustered(missions, by_method):
    result = by_method["upflow_cluster"]
    assert result.method.per_lcdp and result.n_lcdps > 0 and "r_m" not in result.lcdps
    return missions["duck"], result


@pytest.mark.parametrize("method", ["likelihood", "upflow_cluster"])
@pytest.mark.parametrize("to", sorted(FORMATS))
def test_every_format_takes_every_declaration(missions, by_method, tmp_path, to, method):
    # before, upflow_cluster: GeoJSON and KML raised AttributeError, Foxglove KeyError
    # (SIZ_M's r_m was assumed of every LCDP method)
    out = export(missions["duck"], to, tmp_path / f"out.{to}", declaration=by_method[method])
    assert out.exists()


def test_geojson_has_the_declared_source_and_no_lcdps(likely, tmp_path):
    duck, result = likely
    doc = json.loads(export(duck, "geojson", tmp_path / "d.geojson", result).read_text())
    kinds = [f["properties"]["kind"] for f in doc["features"]]
    assert "lcdp" not in kinds and "siz_box" not in kinds
    if result.declared:
        (point,) = [f for f in doc["features"] if f["properties"]["kind"] == "declared_source"]
        assert point["properties"]["x_m"] == pytest.approx(result.x_m)
        assert point["properties"]["method"] == "likelihood"


def test_netcdf_names_the_method_and_has_no_lcdp_dimension(likely, tmp_path):
    duck, result = likely
    with netCDF4.Dataset(export(duck, "netcdf", tmp_path / "d.nc", result)) as nc:
        group = nc.groups["lcdps"]
        assert "lcdp" not in group.dimensions
        declaration = group.variables["declaration"]
        assert declaration.method == "likelihood"
        assert int(declaration[...]) == int(result.declared)


def test_mcap_has_no_lcdp_topics(likely, tmp_path):
    duck, result = likely
    with open(export(duck, "foxglove", tmp_path / "d.mcap", result), "rb") as f:
        topics = {c.topic for c in make_reader(f).get_summary().channels.values()}
    assert "/map/track" in topics and "/map/lcdps" not in topics and "/siz" not in topics


def test_upflow_cluster_lcdps_without_siz_boxes(clustered, tmp_path):
    duck, result = clustered
    doc = json.loads(export(duck, "geojson", tmp_path / "d.geojson", result).read_text())
    lcdps = [f for f in doc["features"] if f["properties"]["kind"] == "lcdp"]
    assert len(lcdps) == result.n_lcdps and all("r_m" not in f["properties"] for f in lcdps)
    assert "siz_box" not in [f["properties"]["kind"] for f in doc["features"]]
    with open(export(duck, "foxglove", tmp_path / "d.mcap", result), "rb") as f:
        reader = make_reader(f)
        topics = {c.topic for c in reader.get_summary().channels.values()}
        points = [json.loads(m.data) for _, c, m in reader.iter_messages()
                  if c.topic == "/map/lcdps"]
    assert "/map/lcdps" in topics and "/siz" not in topics and "/map/siz_box" not in topics
    assert len(points) == result.n_lcdps
