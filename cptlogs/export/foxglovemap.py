"""The Map panel's layers of the Foxglove export: the track and the replay's shapes.

The track is one ``foxglove.LocationFix`` per nav row with a position; the
LCDPs, the SIZ box, the declared and the true source are ``foxglove.GeoJSON``
messages (RFC 7946: ``[lon, lat]``), one feature each, at the time the
vehicle knew it.  Foxglove's Map panel draws every GeoJSON message of a topic
whatever the playback time and highlights those of the current time; a click
on a shape seeks to it.  Every function needs the mission's local frame: a
mission without an origin has no map layers (``cptlogs.export.foxglove``).
"""

import json
import math
from collections.abc import Iterator
from typing import Any

import numpy as np

from cptlogs.dataset import Mission
from cptlogs.export.replayed import has_siz_boxes
from cptlogs.geo import LocalFrame
from cptlogs.replay.declare import Declaration, shown_box, siz_box_corners
from cptlogs.timefmt import NS_PER_S, iso_utc, series_ns

FRAME_ID = "vehicle"
"""The ``frame_id`` of every fix: the positions are the vehicle's."""
UNKNOWN_COVARIANCE = 0
"""``position_covariance_type`` UNKNOWN: the dataset has no position accuracy."""
COLORS = {"lcdp": "#d62728", "box": "#ff7f0e", "declared": "#9467bd", "source": "#2ca02c"}
"""Leaflet ``style.color`` of each layer (the Map panel reads ``properties.style``)."""

Message = tuple[int, bytes]
"""A message: its time (ns since the epoch) and JSON payload."""


def track(nav: Any, frame: LocalFrame) -> Iterator[Message]:
    """One LocationFix per row of the nav table ``nav`` with a finite position (lat/lon,
    else x/y projected).

    ``altitude`` is minus the depth (m above the surface; 0 without a depth);
    ``heading`` (radians clockwise from north) is left out where unknown.
    """
    lat, lon = positions(nav, frame)
    depth = nav["depth_m"].to_numpy(float)
    heading = np.radians(nav["heading_deg"].to_numpy(float))
    rows = zip(series_ns(nav["time"]).tolist(), lat.tolist(), lon.tolist(), depth.tolist(),
               heading.tolist(), strict=True)
    for t, la, lo, d, h in rows:
        if not (math.isfinite(la) and math.isfinite(lo)):
            continue
        sec, nsec = divmod(t, NS_PER_S)
        fix = {"timestamp": {"sec": sec, "nsec": nsec}, "frame_id": FRAME_ID,
               "latitude": la, "longitude": lo, "altitude": -d if math.isfinite(d) else 0.0,
               "position_covariance": [0.0] * 9,
               "position_covariance_type": UNKNOWN_COVARIANCE}
        if math.isfinite(h):
            fix["heading"] = h
        yield t, _json(fix)


def positions(nav: Any, frame: LocalFrame) -> tuple[np.ndarray, np.ndarray]:
    """Latitude and longitude of each nav row: as stored, else projected from x/y."""
    lat, lon = nav["lat"].to_numpy(float), nav["lon"].to_numpy(float)
    missing = ~(np.isfinite(lat) & np.isfinite(lon))
    if missing.any():
        plat, plon = frame.to_latlon(nav["x_m"].to_numpy(float), nav["y_m"].to_numpy(float))
        lat, lon = np.where(missing, plat, lat), np.where(missing, plon, lon)
    return lat, lon


def lcdp_points(result: Declaration, frame: LocalFrame, lcdp_ns: np.ndarray,
                lam_ns: int) -> Iterator[Message]:
    """Each LCDP as a numbered point, at its evaluation time (``t_last + lam``), with
    SIZ_M's box diagonal ``r_m`` for a ``siz_m`` declaration."""
    table = result.lcdps
    lat, lon = frame.to_latlon(table["x_m"].to_numpy(float), table["y_m"].to_numpy(float))
    r_m = table["r_m"].tolist() if has_siz_boxes(result) else None
    for k, (row, t_last) in enumerate(zip(table.itertuples(), lcdp_ns.tolist(), strict=True)):
        props = {"name": f"LCDP {k + 1}", "lcdp": k + 1, "time_utc": iso_utc(t_last),
                 "value": row.value, "flow_toward_deg": row.f_dir_deg,
                 "flow_speed_mps": row.f_mag_mps,
                 **({} if r_m is None else {"r_m": r_m[k]}), "declared": bool(row.declared)}
        yield t_last + lam_ns, _geojson(_point(lon[k], lat[k]), props, "lcdp")


def siz_box(result: Declaration, frame: LocalFrame, lcdp_ns: np.ndarray,
            lam_ns: int) -> Iterator[Message]:
    """The SIZ box the report's map draws (the declaring one, else the smallest), as a
    polygon at its evaluation time; nothing when no evaluation had a box."""
    k = shown_box(result)
    if k is None:
        return
    row = result.lcdps.iloc[k]
    corners = siz_box_corners(row)
    lat, lon = frame.to_latlon(corners[:, 0], corners[:, 1])
    ring = [[float(lo), float(la)] for lo, la in zip(lon, lat, strict=True)]
    geometry = {"type": "Polygon", "coordinates": [[*ring, ring[0]]]}
    props = {"name": "SIZ box", "lcdp": k + 1, "r_m": float(row["r_m"]),
             "eps_m": result.params.eps_m, "declared": bool(row["declared"])}
    yield int(lcdp_ns[k]) + lam_ns, _geojson(geometry, props, "box")


def declared_source(result: Declaration, frame: LocalFrame, lcdp_ns: np.ndarray,
                    lam_ns: int) -> Iterator[Message]:
    """The declared source as a point at the declaration time; nothing without one."""
    if not result.declared or result.x_m is None or result.y_m is None:
        return
    k = result.n_lcdps_seen - 1
    lat, lon = frame.to_latlon(result.x_m, result.y_m)
    t = int(lcdp_ns[k]) + lam_ns
    props = {"name": "declared source", "time_utc": iso_utc(t),
             "n_lcdps_seen": result.n_lcdps_seen, "x_m": result.x_m, "y_m": result.y_m,
             "error_m": result.error_m}
    yield t, _geojson(_point(lon, lat), props, "declared")


def true_source(mission: Mission, frame: LocalFrame) -> Iterator[Message]:
    """The true source, when the mission knows it, as a point at the mission's start."""
    source = mission.meta.source
    if source is None:
        return
    lat: float | np.ndarray
    lon: float | np.ndarray
    if source.lat is not None and source.lon is not None:
        lat, lon = source.lat, source.lon
    elif source.x_m is not None and source.y_m is not None:
        lat, lon = frame.to_latlon(source.x_m, source.y_m)
    else:
        return
    props = {"name": "true source", "x_m": source.x_m, "y_m": source.y_m}
    yield mission.meta.t0_ns, _geojson(_point(lon, lat), props, "source")


def _point(lon: float | np.ndarray, lat: float | np.ndarray) -> dict[str, Any]:
    return {"type": "Point", "coordinates": [float(lon), float(lat)]}


def _geojson(geometry: dict[str, Any], props: dict[str, Any], layer: str) -> bytes:
    """A ``foxglove.GeoJSON`` payload: a FeatureCollection of one feature."""
    feature = {"type": "Feature", "geometry": geometry,
               "properties": {**{k: _plain(v) for k, v in props.items()},
                              "style": {"color": COLORS[layer]}}}
    collection = {"type": "FeatureCollection", "features": [feature]}
    return _json({"geojson": json.dumps(collection, allow_nan=False)})


def _plain(value: Any) -> Any:
    """A JSON value: numpy scalars as Python ones, a non-finite number as null."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _json(doc: dict[str, Any]) -> bytes:
    return json.dumps(doc, allow_nan=False).encode()
