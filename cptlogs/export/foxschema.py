"""The JSON schemas of the Foxglove MCAP export's channels (``cptlogs.export.foxglove``).

Foxglove recognises a channel by its schema *name* with schema encoding
``jsonschema`` and message encoding ``json``: ``foxglove.LocationFix`` for the
Map panel's track, ``foxglove.GeoJSON`` for its shapes.  Those two follow the
published definitions (Foxglove's "Message schemas" reference: every field,
and the fields it marks required).  The plot topics are cptlogs' own
``cptlogs.*`` schemas: flat objects of numbers (and the behaviour's text),
which the Plot and State Transitions panels read by message path
(``/fluorometer.value``).
"""

import json
from typing import Any

ENCODING = "jsonschema"
"""The schema encoding of every channel (messages are ``json``)."""
LOCATION_FIX = "foxglove.LocationFix"
GEOJSON = "foxglove.GeoJSON"

_NUMBER = {"type": "number"}
_LOCATION_FIX: dict[str, Any] = {
    "title": LOCATION_FIX,
    "description": "A navigation satellite fix",
    "type": "object",
    "properties": {
        "timestamp": {
            "type": "object", "title": "time",
            "properties": {"sec": {"type": "integer", "minimum": 0},
                           "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}},
            "description": "Time of the fix",
        },
        "frame_id": {"type": "string", "description": "Frame of the position"},
        "latitude": {**_NUMBER, "description": "Latitude in degrees"},
        "longitude": {**_NUMBER, "description": "Longitude in degrees"},
        "altitude": {**_NUMBER, "description": "Altitude in metres"},
        "position_covariance": {
            "type": "array", "items": _NUMBER, "minItems": 9, "maxItems": 9,
            "description": "Position covariance (m^2), ENU, row-major",
        },
        "position_covariance_type": {
            "title": "foxglove.PositionCovarianceType",
            "description": "How the covariance is known",
            "oneOf": [{"title": name, "const": value} for value, name in
                      enumerate(("UNKNOWN", "APPROXIMATED", "DIAGONAL_KNOWN", "KNOWN"))],
        },
        "heading": {**_NUMBER, "description": "Heading in radians, clockwise from north"},
    },
    "required": ["timestamp", "frame_id", "latitude", "longitude", "altitude",
                 "position_covariance", "position_covariance_type"],
}
_GEOJSON: dict[str, Any] = {
    "title": GEOJSON,
    "description": "GeoJSON data for annotating maps",
    "type": "object",
    "properties": {"geojson": {"type": "string",
                               "description": "GeoJSON data encoded as a UTF-8 string"}},
    "required": ["geojson"],
}


def _plot_schema(name: str, description: str, fields: dict[str, tuple[str, str]]
                 ) -> dict[str, Any]:
    """A flat object schema: ``fields`` maps each field to its JSON type and description."""
    return {"title": name, "description": description, "type": "object",
            "properties": {field: {"type": kind, "description": text}
                           for field, (kind, text) in fields.items()}}


PLOT_SCHEMAS: dict[str, dict[str, Any]] = {
    "nav": _plot_schema("cptlogs.Nav", "Vehicle navigation (fields missing when unknown)", {
        "x": ("number", "metres east of the mission origin"),
        "y": ("number", "metres north of the mission origin"),
        "lat": ("number", "latitude, degrees WGS84"),
        "lon": ("number", "longitude, degrees WGS84"),
        "depth": ("number", "metres below the surface"),
        "altitude": ("number", "metres above the bottom"),
        "heading": ("number", "degrees clockwise from true north"),
        "speed": ("number", "m/s"),
    }),
    "flow": _plot_schema("cptlogs.Flow", "Water velocity at the vehicle, earth frame", {
        "east": ("number", "m/s toward east"),
        "north": ("number", "m/s toward north"),
        "speed": ("number", "m/s"),
        "direction": ("number", "degrees clockwise from north the water flows toward"),
        "velocity_reference": ("string", "what the platform's motion is taken from: "
                               "bottom-track, gps or none (ADCP flow; missing when unknown)"),
    }),
    "chem": _plot_schema("cptlogs.Chem", "Chemical sensor", {
        "value": ("number", "sensor value in the mission's chem units"),
        "threshold": ("number", "the hit threshold: a hit is value > threshold"),
    }),
    "behavior": _plot_schema("cptlogs.Behavior", "The vehicle's behaviour log", {
        "mode": ("string", "behaviour mode"),
    }),
    "siz": _plot_schema("cptlogs.SizEvaluation", "One SIZ_M evaluation, at each new LCDP", {
        "lcdp": ("integer", "number of the LCDP, from 1"),
        "r_m": ("number", "SIZ box diagonal R (m); missing when not evaluated"),
        "eps_m": ("number", "largest R that declares (m)"),
        "declared": ("boolean", "R <= eps_m"),
    }),
}
"""The plot topics' schemas, by stream (and ``siz`` for the replay's evaluations)."""

SCHEMAS: dict[str, dict[str, Any]] = {LOCATION_FIX: _LOCATION_FIX, GEOJSON: _GEOJSON,
                                      **{s["title"]: s for s in PLOT_SCHEMAS.values()}}
"""Every schema of the export, by name."""


def schema_bytes(name: str) -> bytes:
    """The text of schema ``name`` as written into the MCAP schema record."""
    return json.dumps(SCHEMAS[name], separators=(",", ":")).encode()
