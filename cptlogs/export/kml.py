"""The mission on a map as KML 2.2 (Google Earth, QGIS, GIS tools).

One ``Document`` with a ``Placemark`` per feature of :mod:`cptlogs.export.features`:
its ``name``, a ``TimeStamp`` where the feature has a time, its properties as
``ExtendedData``, a shared ``Style`` per kind, and its geometry (``Point``,
``LineString`` or ``Polygon``; coordinates ``lon,lat``).  The comment
``<!-- written by cptlogs -->`` after the XML declaration is the stamp by which
``force`` knows the file as cptlogs' own.
"""

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from cptlogs.dataset.mission import Mission
from cptlogs.export.features import Feature, map_features
from cptlogs.files.atomic import atomic_file
from cptlogs.files.outputs import KML, MARKDOWN_STAMP
from cptlogs.replay.declare import Declaration

NAMESPACE = "http://www.opengis.net/kml/2.2"
STYLES = {
    # kind -> (KML colour aabbggrr, line width or icon scale)
    "track": ("ff2d7bd8", 2.0),
    "true_source": ("ff2424d6", 1.2),
    "lcdp": ("ff1f1ff5", 0.8),
    "siz_box": ("ffa0308a", 2.0),
    "declared_source": ("ff00a5ff", 1.2),
}


def _sub(parent: ET.Element, tag: str, text: str | None = None) -> ET.Element:
    element = ET.SubElement(parent, tag)
    if text is not None:
        element.text = text
    return element


def _coordinates(lonlat: np.ndarray) -> str:
    return " ".join(f"{lon!r},{lat!r}" for lon, lat in lonlat.tolist())


def _style(document: ET.Element, kind: str) -> None:
    colour, size = STYLES[kind]
    style = ET.SubElement(document, "Style", id=kind)
    if kind in ("track", "siz_box"):
        line = _sub(style, "LineStyle")
        _sub(line, "color", colour)
        _sub(line, "width", f"{size:g}")
        _sub(_sub(style, "PolyStyle"), "fill", "0")
    else:
        icon = _sub(style, "IconStyle")
        _sub(icon, "color", colour)
        _sub(icon, "scale", f"{size:g}")


def _geometry(placemark: ET.Element, feature: Feature) -> None:
    geometry = _sub(placemark, feature.geometry)
    if feature.geometry == "Polygon":
        ring = _sub(_sub(geometry, "outerBoundaryIs"), "LinearRing")
        _sub(ring, "coordinates", _coordinates(feature.lonlat))
        return
    if feature.geometry == "LineString":
        _sub(geometry, "tessellate", "1")
    _sub(geometry, "coordinates", _coordinates(feature.lonlat))


def _placemark(document: ET.Element, feature: Feature) -> None:
    placemark = _sub(document, "Placemark")
    _sub(placemark, "name", feature.name)
    if feature.time_utc is not None:
        _sub(_sub(placemark, "TimeStamp"), "when", feature.time_utc)
    _sub(placemark, "styleUrl", f"#{feature.kind}")
    data = _sub(placemark, "ExtendedData")
    for key, value in feature.properties.items():
        if value is not None:
            text = str(value).lower() if isinstance(value, bool) else str(value)
            _sub(ET.SubElement(data, "Data", name=key), "value", text)
    _geometry(placemark, feature)


def kml_text(mission: Mission, declaration: Declaration | None = None) -> str:
    """The KML document of ``mission`` (and of ``declaration`` when given)."""
    features = map_features(mission, declaration, "a KML export")
    root = ET.Element("kml", xmlns=NAMESPACE)
    document = _sub(root, "Document")
    _sub(document, "name", f"cptlogs mission {mission.meta.mission_id}")
    for kind in dict.fromkeys(f.kind for f in features):
        _style(document, kind)
    for feature in features:
        _placemark(document, feature)
    ET.indent(root, space=" ")
    body = ET.tostring(root, encoding="unicode")
    return f'<?xml version="1.0" encoding="UTF-8"?>\n{MARKDOWN_STAMP}\n{body}\n'


def write_kml(mission: Mission, path: Path | str, declaration: Declaration | None = None,
              force: bool = False) -> Path:
    """Write the KML of ``mission`` to ``path`` atomically (replacing only with ``force``
    a KML file cptlogs wrote)."""
    path = Path(path)
    text = kml_text(mission, declaration)
    with atomic_file(path, force=force, kind=KML) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return path
