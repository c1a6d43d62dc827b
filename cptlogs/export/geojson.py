"""The mission on a map as GeoJSON (RFC 7946): one FeatureCollection, longitude first.

The features are those of :mod:`cptlogs.export.features`; each carries its
properties (``kind`` says which it is) and, for LCDPs, boxes and the declaration,
``time_utc``.  The collection's foreign member ``"generator": "cptlogs"`` is the
stamp by which ``force`` knows the file as cptlogs' own.
"""

import json
from pathlib import Path
from typing import Any

from cptlogs.dataset.mission import Mission
from cptlogs.export.features import Feature, map_features
from cptlogs.files.atomic import atomic_file
from cptlogs.files.outputs import GENERATOR, JSON
from cptlogs.replay.declare import Declaration


def _geometry(feature: Feature) -> dict[str, Any]:
    points = feature.lonlat.tolist()
    coordinates = {"Point": points[0], "LineString": points, "Polygon": [points]}
    return {"type": feature.geometry, "coordinates": coordinates[feature.geometry]}


def geojson_document(mission: Mission, declaration: Declaration | None = None) -> dict:
    """The FeatureCollection of ``mission`` (and of ``declaration`` when given)."""
    features = [{"type": "Feature", "id": f"{f.kind}-{i}", "geometry": _geometry(f),
                 "properties": {"name": f.name, **f.properties}}
                for i, f in enumerate(map_features(mission, declaration, "a GeoJSON export"))]
    return {"generator": GENERATOR, "type": "FeatureCollection",
            "mission_id": mission.meta.mission_id, "features": features}


def write_geojson(mission: Mission, path: Path | str, declaration: Declaration | None = None,
                  force: bool = False) -> Path:
    """Write the GeoJSON of ``mission`` to ``path`` atomically (replacing only with
    ``force`` a GeoJSON file cptlogs wrote)."""
    path = Path(path)
    text = json.dumps(geojson_document(mission, declaration), allow_nan=False)
    with atomic_file(path, force=force, kind=JSON) as tmp:
        tmp.write_text(text + "\n", encoding="utf-8")
    return path
