"""The Foxglove MCAP export, read back with the ``mcap`` library alone and checked against
Foxglove's published schemas, RFC 7946 and the dataset; and ingested again."""

import dataclasses
import itertools
import json
import math
from pathlib import Path

import jsonschema
import numpy as np
import pandas as pd
import pytest
from mcap.reader import make_reader

from cptlogs import Mission
from cptlogs.dataset import Origin
from cptlogs.errors import CptlogsError, ExportError, OutputError, OutputExistsError
from cptlogs.export import write_csv, write_mcap
from cptlogs.export.foxglove import write_foxglove
from cptlogs.ingest import ingest
from cptlogs.replay.declare import declare
from cptlogs.replay.siz import SizParams
from cptlogs.timefmt import NS_PER_S, iso_utc, series_ns
from tests.conftest import small_mission

ROOT = Path(__file__).resolve().parents[3]
SAMPLES = ROOT / "data_samples"
WINRIVER = ROOT / "tests" / "data" / "adcp" / "winriver01.PD0"  # see its README.md
WINRIVER_START_NS = 1_491_394_184_640_000_000  # its first ensemble, UTC
MAP_TOPICS = {"/map/track": "foxglove.LocationFix", "/map/lcdps": "foxglove.GeoJSON",
              "/map/siz_box": "foxglove.GeoJSON", "/map/declared_source": "foxglove.GeoJSON",
              "/map/true_source": "foxglove.GeoJSON"}
PLOT_TOPICS = {"/nav": "cptlogs.Nav", "/adcp": "cptlogs.Flow", "/fluorometer": "cptlogs.Chem",
               "/behavior": "cptlogs.Behavior", "/siz": "cptlogs.SizEvaluation"}
# foxglove.LocationFix as Foxglove's "Message schemas" reference defines it (transcribed
# by hand for the test, independent of cptlogs.export.foxschema): the required fields and types.
PUBLISHED_LOCATION_FIX = {
    "type": "object",
    "required": ["timestamp", "frame_id", "latitude", "longitude", "altitude",
                 "position_covariance", "position_covariance_type"],
    "properties": {
        "timestamp": {"type": "object", "required": ["sec", "nsec"],
                      "properties": {"sec": {"type": "integer", "minimum": 0},
                                     "nsec": {"type": "integer", "minimum": 0,
                                              "maximum": 999_999_999}}},
        "frame_id": {"type": "string"},
        "latitude": {"type": "number", "minimum": -90, "maximum": 90},
        "longitude": {"type": "number", "minimum": -180, "maximum": 180},
        "altitude": {"type": "number"},
        "position_covariance": {"type": "array", "items": {"type": "number"},
                                "minItems": 9, "maxItems": 9},
        "position_covariance_type": {"enum": [0, 1, 2, 3]},
        "heading": {"type": "number"},
    },
}


def _strict_json(data: bytes | str) -> object:
    """JSON as RFC 8259 has it: NaN and Infinity are refused."""
    def refuse(name: str) -> None:
        raise ValueError(f"{name} is not JSON")
    return json.loads(data, parse_constant=refuse)


def _pd0_mission(folder: Path) -> Path:
    """Vehicle nav (MCAP) and fluorometer (CSV) over winriver01.PD0's current, merged."""
    t = np.arange(0.0, 330.0, 0.1)
    times = pd.Series(pd.to_datetime(WINRIVER_START_NS + (t * 1e9).astype(np.int64), utc=True))
    y = 3.0 * np.cos(t / 5.0)
    nav = pd.DataFrame({"time": times, "x_m": 40.0 - 0.1 * t + 3.0 * np.sin(t / 5.0),
                        "y_m": y, "depth_m": 2.0 + 0.01 * t})
    hits = (np.abs(y) < 1.0) & ((t % 37.0) < 25.0)
    chem = pd.DataFrame({"time": times, "value": np.where(hits, 1.0, 0.05)})
    logs = [write_mcap(Mission.build("pd0-merged", nav=nav), folder / "vehicle.mcap"), WINRIVER,
            write_csv(Mission.build("chem", chem=chem), folder / "fluoro")]
    ingest(logs, folder / "m", origin=Origin(44.92, -66.99))
    return folder / "m"


@pytest.fixture(scope="module", params=["duck", "sci", "pd0"])
def export(request, tmp_path_factory):
    """``(mission, path of its export, messages by topic, schemas and encodings by topic)``."""
    folder = tmp_path_factory.mktemp(request.param)
    if request.param == "pd0":
        mission_dir = _pd0_mission(folder)
    else:
        sample = {"duck": "duck_mission.mcap", "sci": "sci_mission"}[request.param]
        ingest([SAMPLES / sample], folder / "m")
        mission_dir = folder / "m"
    mission = Mission.open(mission_dir)
    path = write_foxglove(mission, folder / "fox.mcap")
    return mission, path, *_read(path)


def _read(path: Path) -> tuple[dict, dict]:
    messages: dict[str, list] = {}
    channels: dict[str, tuple] = {}
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(log_time_order=True):
            channels[channel.topic] = (schema.name, schema.encoding, channel.message_encoding,
                                       schema.data)
            assert message.publish_time == message.log_time
            messages.setdefault(channel.topic, []).append(
                (message.log_time, _strict_json(message.data)))
    return messages, channels


def _geo(messages: dict, topic: str) -> list[tuple[int, dict]]:
    return [(t, _strict_json(m["geojson"])) for t, m in messages.get(topic, [])]


def test_schema_names_and_encodings_are_foxglove_s(export):
    mission, _, _, channels = export
    expected = {**PLOT_TOPICS, **(MAP_TOPICS if mission.meta.origin else {})}
    if mission.table_or_none("behavior") is None:
        expected.pop("/behavior")
    if mission.meta.source is None:
        expected.pop("/map/true_source")
    assert {topic: c[0] for topic, c in channels.items()} == expected
    for name, schema_encoding, message_encoding, data in channels.values():
        assert (schema_encoding, message_encoding) == ("jsonschema", "json")
        schema = json.loads(data)
        jsonschema.Draft202012Validator.check_schema(schema)
        assert schema["title"] == name


def test_messages_validate_against_their_channel_schema(export):
    _, _, messages, channels = export
    for topic, rows in messages.items():
        validator = jsonschema.Draft202012Validator(json.loads(channels[topic][3]))
        for _, message in [*rows[::97], rows[-1]]:  # a sample: jsonschema is slow
            validator.validate(message)


def test_location_fixes_follow_the_published_schema_and_equal_the_nav(export):
    mission, _, messages, _ = export
    if mission.meta.origin is None:
        assert not any(topic.startswith("/map/") for topic in messages)
        return
    nav = mission.nav
    fixes = messages["/map/track"]
    validator = jsonschema.Draft202012Validator(PUBLISHED_LOCATION_FIX)
    for _, fix in fixes:
        validator.validate(fix)
    times = [t for t, _ in fixes]
    assert times == series_ns(nav["time"]).tolist()
    assert [f["timestamp"]["sec"] * NS_PER_S + f["timestamp"]["nsec"] for _, f in fixes] == times
    assert [f["latitude"] for _, f in fixes] == nav["lat"].tolist()
    assert [f["longitude"] for _, f in fixes] == nav["lon"].tolist()
    depth = nav["depth_m"].fillna(0.0).to_numpy()
    assert [f["altitude"] for _, f in fixes] == (-depth).tolist()
    assert {f["frame_id"] for _, f in fixes} == {"vehicle"}


def test_plot_topics_hold_the_streams_values_at_their_times(export):
    mission, _, messages, _ = export
    chem = messages["/fluorometer"]
    assert [t for t, _ in chem] == series_ns(mission.chem["time"]).tolist()
    assert [m["value"] for _, m in chem] == mission.chem["value"].tolist()
    assert {m["threshold"] for _, m in chem} == {mission.meta.chem.threshold}
    flow = messages["/adcp"]
    assert [t for t, _ in flow] == series_ns(mission.flow["time"]).tolist()
    east, north = mission.flow["east_mps"].to_numpy(), mission.flow["north_mps"].to_numpy()
    assert [m["east"] for _, m in flow] == east.tolist()
    assert [m["speed"] for _, m in flow] == pytest.approx(np.hypot(east, north))
    # toward: water flowing east has direction 90, north 0 (compass)
    assert [m["direction"] for _, m in flow] == pytest.approx(
        np.degrees(np.arctan2(east, north)) % 360.0)
    nav = messages["/nav"]
    assert [m["x"] for _, m in nav] == mission.nav["x_m"].tolist()
    assert [m["y"] for _, m in nav] == mission.nav["y_m"].tolist()


def test_geojson_is_rfc_7946_in_lon_lat_order_at_the_declaration(export):
    mission, _, messages, _ = export
    if mission.meta.origin is None:
        return
    result = declare(mission)
    for topic in ("/map/lcdps", "/map/siz_box", "/map/declared_source", "/map/true_source"):
        for _, doc in _geo(messages, topic):
            _check_rfc7946(doc)
    lcdps = _geo(messages, "/map/lcdps")
    assert len(lcdps) == result.n_lcdps > 3
    lam_ns = round(result.lam_s * NS_PER_S)
    chem_ns = series_ns(mission.chem["time"])
    for k, (t, doc) in enumerate(lcdps):
        props = doc["features"][0]["properties"]
        assert props["name"] == f"LCDP {k + 1}"
        t_last = t - lam_ns  # the message is at the LCDP's evaluation, lam after it
        assert t_last in chem_ns and props["time_utc"] == iso_utc(t_last)
        assert mission.chem["value"].to_numpy()[np.searchsorted(chem_ns, t_last)] > 0.2
    (_, box), = _geo(messages, "/map/siz_box")
    props = box["features"][0]["properties"]
    if not result.declared:  # the smallest box evaluated, and no declared source
        assert props["r_m"] == result.lcdps["r_m"].min() and not props["declared"]
        assert "/map/declared_source" not in messages
    else:
        (t_dec, declared), = _geo(messages, "/map/declared_source")
        assert iso_utc(t_dec) == result.time_utc and props["lcdp"] == result.n_lcdps_seen
        lon, lat = declared["features"][0]["geometry"]["coordinates"]
        assert (lat, lon) == pytest.approx((result.lat, result.lon), abs=1e-9)
        ring = box["features"][0]["geometry"]["coordinates"][0]
        assert _inside(lon, lat, ring)  # the declared source is the mean of LCDPs in the box
    if mission.meta.source is None:
        assert "/map/true_source" not in messages
        return
    (t_src, source), = _geo(messages, "/map/true_source")
    assert t_src == mission.meta.t0_ns
    lon, lat = source["features"][0]["geometry"]["coordinates"]
    assert (lat, lon) == (mission.meta.source.lat, mission.meta.source.lon)


def _check_rfc7946(doc: dict) -> None:
    """A FeatureCollection of Features whose positions are [lon, lat] (RFC 7946 3.1.1),
    polygon rings closed and counter-clockwise (3.1.6), and no ``crs`` member (4)."""
    assert doc["type"] == "FeatureCollection" and "crs" not in doc
    for feature in doc["features"]:
        assert feature["type"] == "Feature" and isinstance(feature["properties"], dict)
        geometry = feature["geometry"]
        if geometry["type"] == "Point":
            positions = [geometry["coordinates"]]
        else:
            assert geometry["type"] == "Polygon"
            (ring,) = geometry["coordinates"]
            assert len(ring) >= 4 and ring[0] == ring[-1]
            assert _signed_area(ring) > 0
            positions = ring
        for lon, lat in positions:
            assert -180 <= lon <= 180 and -90 <= lat <= 90


def _signed_area(ring: list) -> float:
    return sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in itertools.pairwise(ring))


def _inside(x: float, y: float, ring: list) -> bool:
    """Whether (x, y) lies inside the convex counter-clockwise ``ring``."""
    return all((x1 - x0) * (y - y0) - (y1 - y0) * (x - x0) >= 0
               for (x0, y0), (x1, y1) in itertools.pairwise(ring))


def test_ingest_of_the_export_gives_back_the_same_streams(export, tmp_path):
    mission, path, _, _ = export
    ingest([path], tmp_path / "back")
    back = Mission.open(tmp_path / "back")
    assert back.streams == mission.streams
    for stream in mission.streams:
        pd.testing.assert_frame_equal(back.table(stream), mission.table(stream),
                                      check_exact=True)
    assert (back.meta.mission_id, back.meta.origin, back.meta.source, back.meta.chem) == (
        mission.meta.mission_id, mission.meta.origin, mission.meta.source, mission.meta.chem)


def test_a_mission_without_origin_gets_plot_topics_and_a_warning(tmp_path, caplog):
    local = small_mission(origin=None)
    write_foxglove(local, tmp_path / "l.mcap")
    assert "has no origin" in caplog.text and "no map layers" in caplog.text
    messages, _ = _read(tmp_path / "l.mcap")
    assert sorted(messages) == ["/adcp", "/behavior", "/fluorometer", "/nav"]


def test_the_declaration_given_is_the_one_exported(mission, tmp_path):
    result = declare(mission, SizParams(eps_m=1000.0, n_dec=1, n_m=1, n_ini=1, lam_s=0.0,
                                        threshold=0.5))
    messages, _ = _read(write_foxglove(mission, tmp_path / "d.mcap", declaration=result))
    hits = mission.chem.loc[mission.chem["value"] > 0.5, "time"]
    assert len(messages["/map/lcdps"]) == result.n_lcdps == len(hits)  # lam 0: every hit
    assert {m["eps_m"] for _, m in messages["/siz"]} == {1000.0}
    (t, _), = messages["/map/declared_source"]
    assert t == hits.iloc[0].value  # n_ini 1 and a huge eps: declared at the first LCDP


def test_a_declaration_of_another_mission_is_refused_and_nothing_written(mission, tmp_path):
    other = declare(mission.with_meta(mission_id="other"))
    with pytest.raises(ExportError, match="declaration given is of mission 'other'"):
        write_foxglove(mission, tmp_path / "x.mcap", declaration=other)
    shorter = Mission.build("m1", nav=mission.nav, flow=mission.flow,
                            chem=mission.chem.iloc[:45], origin=mission.meta.origin)
    every_hit = declare(mission, SizParams(lam_s=0.0))
    with pytest.raises(ExportError, match=r"48 LCDPs are not those of mission 'm1' \(33 LCDPs"):
        write_foxglove(shorter, tmp_path / "x.mcap", declaration=every_hit)
    no_chem = dataclasses.replace(mission, chem=mission.chem.iloc[:0])
    with pytest.raises(ExportError, match=r"48 LCDPs are not those of mission 'm1' \(0 LCDPs"):
        write_foxglove(no_chem, tmp_path / "x.mcap", declaration=every_hit)
    assert list(tmp_path.iterdir()) == []


def test_force_replaces_only_a_cptlogs_export(mission, tmp_path):
    path = write_foxglove(mission, tmp_path / "f.mcap")
    with pytest.raises(OutputExistsError, match="replace it with force"):
        write_foxglove(mission, path)
    write_foxglove(mission, path, force=True)
    foreign = tmp_path / "foreign.mcap"
    foreign.write_bytes(b"\x89MCAP0\r\n not ours")
    with pytest.raises(OutputError, match="not an MCAP log written by cptlogs"):
        write_foxglove(mission, foreign, force=True)
    assert foreign.read_bytes() == b"\x89MCAP0\r\n not ours"


def test_hostile_values_give_valid_json_and_skip_unplaceable_fixes(mission, tmp_path):
    nav = mission.nav.copy()
    nav.loc[3, ["lat", "lon"]] = np.nan  # placed from x/y and the origin
    nav.loc[5, ["lat", "lon", "x_m"]] = np.nan  # nowhere: no fix
    nav.loc[7, "depth_m"] = np.inf
    nav.loc[8, "heading_deg"] = np.nan
    chem = mission.chem.copy()
    chem.loc[2, "value"] = np.inf
    hostile = dataclasses.replace(mission, nav=nav, chem=chem, flow=None,  # no replay
                                  behavior=mission.behavior.iloc[:0])  # an empty stream
    messages, _ = _read(write_foxglove(hostile, tmp_path / "h.mcap"))  # strict JSON
    assert sorted(messages) == ["/fluorometer", "/map/track", "/map/true_source", "/nav"]
    fixes = dict(messages["/map/track"])
    times = series_ns(nav["time"])
    assert len(fixes) == len(nav) - 1 and times[5] not in fixes
    assert fixes[times[3]]["latitude"] == pytest.approx(mission.nav["lat"][3], abs=1e-12)
    assert fixes[times[7]]["altitude"] == 0.0 and "heading" not in fixes[times[8]]
    assert math.radians(63.43) == pytest.approx(fixes[times[9]]["heading"])
    assert dict(messages["/fluorometer"])[chem["time"][2].value] == {"threshold": 0.2}
    no_flow = dataclasses.replace(mission, flow=mission.flow.iloc[:0])
    with pytest.raises(CptlogsError, match="empty stream"):  # the replay cannot run
        write_foxglove(no_flow, tmp_path / "e.mcap")
    assert not (tmp_path / "e.mcap").exists()
