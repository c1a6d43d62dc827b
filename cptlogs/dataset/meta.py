"""``mission.json``: the metadata of a mission dataset, as typed records.

The records mirror the JSON keys of ``docs/dataset.md`` one to one; parsing
checks every key and type and raises :class:`DatasetError` naming the key.
"""

from dataclasses import asdict, dataclass, field
from typing import Any

from cptlogs.dataset.schema import FORMAT
from cptlogs.errors import CptlogsError, DatasetError
from cptlogs.timefmt import iso_utc, parse_iso_ns


@dataclass(frozen=True)
class Origin:
    """The fixed origin of the local x/y frame, degrees WGS84."""

    lat: float
    lon: float


@dataclass(frozen=True)
class ChemInfo:
    """How to read the chemical sensor: units, full scale and hit threshold (in ``units``)."""

    units: str = "V"
    full_scale: float = 5.0
    threshold: float = 0.2


@dataclass(frozen=True)
class Source:
    """The true source (ground truth), when known: degrees WGS84 and metres in the local frame."""

    lat: float | None
    lon: float | None
    x_m: float | None
    y_m: float | None


@dataclass(frozen=True)
class StreamInfo:
    """Row count, time span (ISO 8601 UTC) and median sample rate (Hz) of one stream."""

    rows: int
    start_utc: str
    end_utc: str
    median_rate_hz: float | None


@dataclass(frozen=True)
class Provenance:
    """One input file: its path as given, SHA-256, format, completeness and message count.

    ``ignored`` lists the topics or files in it that were not mapped onto any stream.
    """

    file: str
    sha256: str
    format: str
    complete: bool
    messages: int
    ignored: tuple[str, ...] = ()


@dataclass(frozen=True)
class MissionMeta:
    """Everything in ``mission.json``; ``attributes`` is free-form producer metadata."""

    mission_id: str
    t0_ns: int
    origin: Origin | None
    chem: ChemInfo
    source: Source | None
    streams: dict[str, StreamInfo]
    provenance: tuple[Provenance, ...]
    created_by: str
    attributes: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """The JSON object of ``mission.json``, keys in the documented order."""
        return {
            "format": FORMAT,
            "mission_id": self.mission_id,
            "t0_utc": iso_utc(self.t0_ns),
            "origin": asdict(self.origin) if self.origin else None,
            "chem": asdict(self.chem),
            "source": asdict(self.source) if self.source else None,
            "streams": {name: asdict(info) for name, info in self.streams.items()},
            "provenance": [_provenance_json(p) for p in self.provenance],
            "created_by": self.created_by,
            "attributes": self.attributes,
        }

    @classmethod
    def from_json(cls, doc: Any) -> "MissionMeta":
        """Parse a ``mission.json`` object; raises :class:`DatasetError` naming the bad key."""
        obj = _object(doc, "mission.json")
        if obj.get("format") != FORMAT:
            raise DatasetError(
                f"mission.json: format is {obj.get('format')!r}, expected {FORMAT!r}"
            )
        try:
            t0_ns = parse_iso_ns(_get(obj, "t0_utc", str), "mission.json t0_utc")
        except CptlogsError as err:
            raise DatasetError(str(err)) from err
        origin = _optional_object(obj, "origin")
        source = _optional_object(obj, "source")
        return cls(
            mission_id=_get(obj, "mission_id", str),
            t0_ns=t0_ns,
            origin=Origin(**_fields(origin, "origin", Origin)) if origin is not None else None,
            chem=ChemInfo(**_fields(_get(obj, "chem", dict), "chem", ChemInfo)),
            source=Source(**_fields(source, "source", Source)) if source is not None else None,
            streams={
                name: StreamInfo(**_fields(info, f"streams.{name}", StreamInfo))
                for name, info in _get(obj, "streams", dict).items()
            },
            provenance=tuple(_parse_provenance(p) for p in _get(obj, "provenance", list)),
            created_by=_get(obj, "created_by", str),
            attributes=_object(obj.get("attributes", {}), "attributes"),
        )


def _provenance_json(p: Provenance) -> dict[str, Any]:
    doc = asdict(p)
    doc["ignored"] = list(p.ignored)
    return doc


def _parse_provenance(doc: Any) -> Provenance:
    values = _fields(doc, "provenance entry", Provenance, optional=("ignored",))
    values["ignored"] = tuple(values.get("ignored", ()))
    return Provenance(**values)


def _object(doc: Any, where: str) -> dict[str, Any]:
    if not isinstance(doc, dict):
        raise DatasetError(f"{where}: expected a JSON object, got {type(doc).__name__}")
    return doc


def _get(obj: dict[str, Any], key: str, kind: type) -> Any:
    if key not in obj:
        raise DatasetError(f"mission.json: missing key {key!r}")
    if not isinstance(obj[key], kind):
        raise DatasetError(f"mission.json: {key!r} must be a {kind.__name__}, got {obj[key]!r}")
    return obj[key]


def _optional_object(obj: dict[str, Any], key: str) -> dict[str, Any] | None:
    if key not in obj:
        raise DatasetError(f"mission.json: missing key {key!r} (use null when unknown)")
    return None if obj[key] is None else _object(obj[key], key)


def _fields(
    doc: Any, where: str, record: type, optional: tuple[str, ...] = ()
) -> dict[str, Any]:
    obj = _object(doc, where)
    names = set(record.__dataclass_fields__)
    unknown = set(obj) - names
    missing = names - set(obj) - set(optional)
    if unknown or missing:
        raise DatasetError(
            f"mission.json {where}: unknown keys {sorted(unknown)}, missing keys {sorted(missing)}"
        )
    return dict(obj)

