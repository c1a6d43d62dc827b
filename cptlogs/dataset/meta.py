"""``mission.json``: the metadata of a mission dataset, as typed records.

The records mirror the JSON keys of ``docs/dataset.md`` one to one; parsing
checks every key and the type of every value (a number is never a bool or a
text) and raises :class:`DatasetError` naming the key.
"""

import types
from dataclasses import asdict, dataclass, field, fields
from typing import TYPE_CHECKING, Any, get_args, get_origin

import numpy as np

from cptlogs.dataset.schema import FORMAT, PROFILE, READABLE_FORMATS, STREAMS
from cptlogs.errors import DatasetError, OriginError
from cptlogs.geo import check_degrees
from cptlogs.timefmt import NS_PER_S, iso_utc, parse_iso_ns

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

KIND_NAMES = {float: "number", int: "whole number", str: "text", bool: "true or false",
              dict: "JSON object", list: "JSON array"}
"""How messages name the JSON type a key must have."""


@dataclass(frozen=True)
class Origin:
    """The fixed origin of the local x/y frame, degrees WGS84."""

    lat: float
    lon: float


OriginLike = Origin | tuple[float, float] | list[float] | str
"""What the Python API takes as an origin: an :class:`Origin`, ``(lat, lon)`` in degrees, or
the command line's ``"LAT,LON"`` text."""


def as_origin(value: OriginLike | None, name: str = "origin") -> Origin | None:
    """``value`` as a checked :class:`Origin` (``None`` stays ``None``).

    Raises :class:`OriginError` naming the argument ``name`` for anything that is not two
    finite numbers of degrees in range.
    """
    if value is None:
        return None
    pair: tuple[object, ...]
    if isinstance(value, Origin):
        pair = (value.lat, value.lon)
    elif isinstance(value, str):
        pair = tuple(part.strip() for part in value.split(","))
    elif isinstance(value, tuple | list | np.ndarray):
        pair = tuple(value)
    else:
        raise OriginError(f"{name} {value!r}: expected (lat, lon) in degrees or 'LAT,LON'")
    try:
        lat, lon = (_degrees(v) for v in pair)
    except (TypeError, ValueError) as err:
        raise OriginError(f"{name} {value!r}: expected LAT,LON in degrees") from err
    check_degrees(lat, lon)
    return Origin(lat, lon)


def _degrees(value: Any) -> float:
    if isinstance(value, bool):
        raise TypeError("a bool is not a number of degrees")
    return float(value)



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

    @classmethod
    def of(cls, t_ns: np.ndarray) -> "StreamInfo":
        """The entry of a stream whose sorted sample times (int64 ns) are ``t_ns``."""
        if len(t_ns) == 0:
            raise DatasetError("a stream table is empty; leave the stream out instead")
        steps = np.diff(t_ns)
        median = float(np.median(steps)) if len(steps) else 0.0
        return cls(
            rows=len(t_ns),
            start_utc=iso_utc(t_ns[0]),
            end_utc=iso_utc(t_ns[-1]),
            median_rate_hz=round(NS_PER_S / median, 6) if median > 0 else None,
        )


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
class InputStream:
    """What one stream took from one input: rows read and their span (ISO 8601 UTC) after
    ``time_offset_s``, the seconds added to their times (the input's and the profile's)."""

    rows: int
    start_utc: str
    end_utc: str
    time_offset_s: float


@dataclass(frozen=True)
class InputRecord:
    """One input of an ingest: its path as given, format, the time offset given for it (s),
    what each stream (or ``flow_profile``) took from it, and every note ingest made on it."""

    path: str
    format: str
    time_offset_s: float
    streams: dict[str, InputStream]
    notes: tuple[str, ...]


@dataclass(frozen=True)
class IngestRecord:
    """How ingest made the mission: the effective profile (its name and TOML tables, defaults
    and options filled in), the inputs, and the notes on the merge as a whole."""

    profile_name: str
    profile: dict[str, dict[str, Any]]
    inputs: tuple[InputRecord, ...]
    notes: tuple[str, ...]

    def to_json(self) -> dict[str, Any]:
        """The ``ingest`` object of ``mission.json``."""
        return {"profile_name": self.profile_name, "profile": self.profile,
                "inputs": [{**asdict(i), "notes": list(i.notes)} for i in self.inputs],
                "notes": list(self.notes)}

    @classmethod
    def from_json(cls, doc: Any) -> "IngestRecord":
        """Parse the ``ingest`` object; :class:`DatasetError` naming the bad key."""
        obj = _fields(doc, "ingest", cls)
        return cls(profile_name=obj["profile_name"],
                   profile=_profile_tables(doc["profile"]),
                   inputs=tuple(_input_record(i, n) for n, i in enumerate(doc["inputs"])),
                   notes=obj["notes"])


PROFILE_TABLES = (*STREAMS, "mission")
"""The tables of the effective profile in ``ingest.profile``."""


def _profile_tables(doc: Any) -> dict[str, dict[str, Any]]:
    """The profile's tables: exactly :data:`PROFILE_TABLES`, each of text, number or bool."""
    obj = _object(doc, "ingest.profile")
    if set(obj) != set(PROFILE_TABLES):
        raise DatasetError(f"mission.json ingest.profile: tables {sorted(obj)}, expected "
                           f"{list(PROFILE_TABLES)}")
    for name in PROFILE_TABLES:
        for key, value in _object(obj[name], f"ingest.profile.{name}").items():
            if not isinstance(value, str | int | float):
                raise DatasetError(f"mission.json ingest.profile.{name}.{key}: must be a "
                                   f"text, number or true/false, got {_short(value)}")
    return obj


def _input_record(doc: Any, n: int) -> InputRecord:
    where = f"ingest.inputs[{n}]"
    obj = _fields(doc, where, InputRecord)
    streams = _object(doc["streams"], f"{where}.streams")
    unknown = set(streams) - {*STREAMS, PROFILE}
    if unknown:
        raise DatasetError(f"mission.json {where}.streams: unknown streams {sorted(unknown)}")
    return InputRecord(**{**obj, "streams": {
        name: InputStream(**_fields(s, f"{where}.streams.{name}", InputStream))
        for name, s in streams.items()}})


@dataclass(frozen=True)
class MissionMeta:
    """Everything in ``mission.json``; ``attributes`` is free-form producer metadata.

    ``ingest`` is how ``cptlogs ingest`` made the mission (None for other producers
    and for datasets of format 1, which did not keep it).
    """

    mission_id: str
    t0_ns: int
    origin: Origin | None
    chem: ChemInfo
    source: Source | None
    streams: dict[str, StreamInfo]
    provenance: tuple[Provenance, ...]
    created_by: str
    attributes: dict[str, Any] = field(default_factory=dict)
    ingest: IngestRecord | None = None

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
            "ingest": self.ingest.to_json() if self.ingest else None,
            "created_by": self.created_by,
            "attributes": self.attributes,
        }

    @classmethod
    def from_json(cls, doc: Any) -> "MissionMeta":
        """Parse a ``mission.json`` object; raises :class:`DatasetError` naming the bad key."""
        obj = _object(doc, "mission.json")
        if obj.get("format") not in READABLE_FORMATS:
            raise DatasetError(
                f"mission.json: format is {obj.get('format')!r}, expected {FORMAT!r} "
                f"(or an older {', '.join(map(repr, READABLE_FORMATS[:-1]))})"
            )
        t0_ns = parse_iso_ns(_get(obj, "t0_utc", str), "mission.json t0_utc", DatasetError)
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
            ingest=_ingest(obj),
        )


def _ingest(obj: dict[str, Any]) -> IngestRecord | None:
    """The ``ingest`` record: a required key (null allowed) from format 2, absent before."""
    if obj["format"] == READABLE_FORMATS[0]:
        if "ingest" in obj:
            raise DatasetError(f"mission.json: {obj['format']!r} has no 'ingest' key")
        return None
    record = _optional_object(obj, "ingest")
    return None if record is None else IngestRecord.from_json(record)


def _provenance_json(p: Provenance) -> dict[str, Any]:
    doc = asdict(p)
    doc["ignored"] = list(p.ignored)
    return doc


def _parse_provenance(doc: Any) -> Provenance:
    return Provenance(**_fields(doc, "provenance entry", Provenance, optional=("ignored",)))


def _object(doc: Any, where: str) -> dict[str, Any]:
    if not isinstance(doc, dict):
        raise DatasetError(f"{where}: expected a JSON object, got {type(doc).__name__}")
    return doc


def _get(obj: dict[str, Any], key: str, kind: type) -> Any:
    if key not in obj:
        raise DatasetError(f"mission.json: missing key {key!r}")
    if not isinstance(obj[key], kind):
        raise DatasetError(f"mission.json: {key!r} must be a {KIND_NAMES[kind]}, "
                           f"got {_short(obj[key])}")
    return obj[key]


def _optional_object(obj: dict[str, Any], key: str) -> dict[str, Any] | None:
    if key not in obj:
        raise DatasetError(f"mission.json: missing key {key!r} (use null when unknown)")
    return None if obj[key] is None else _object(obj[key], key)


def _fields(
    doc: Any, where: str, record: "type[DataclassInstance]", optional: tuple[str, ...] = ()
) -> dict[str, Any]:
    obj = _object(doc, where)
    names = set(record.__dataclass_fields__)
    unknown = set(obj) - names
    missing = names - set(obj) - set(optional)
    if unknown or missing:
        raise DatasetError(
            f"mission.json {where}: unknown keys {sorted(unknown)}, missing keys {sorted(missing)}"
        )
    kinds = {f.name: f.type for f in fields(record)}
    return {key: _typed(value, kinds[key], f"{where}.{key}") for key, value in obj.items()}


def _typed(value: Any, kind: Any, where: str) -> Any:
    """``value`` as a field of type ``kind``; a bool is not a number, a text never one."""
    if isinstance(kind, types.UnionType):
        if value is None:
            return None
        (kind,) = (k for k in get_args(kind) if k is not type(None))
    if get_origin(kind) is dict:
        return _object(value, f"mission.json {where}")
    if get_origin(kind) is tuple and get_args(kind)[0] is not str:
        if isinstance(value, list):
            return value
        raise DatasetError(f"mission.json {where}: must be a JSON array, got {_short(value)}")
    if get_origin(kind) is tuple:
        if isinstance(value, list) and all(isinstance(v, str) for v in value):
            return tuple(value)
        raise DatasetError(f"mission.json {where}: must be a list of texts, got {_short(value)}")
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if isinstance(value, kind) and (kind is bool or not isinstance(value, bool)):
        return value
    raise DatasetError(f"mission.json {where}: must be a {KIND_NAMES[kind]}, got {_short(value)}")


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else f"{text[:57]}..."

