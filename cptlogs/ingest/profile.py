"""Ingest profiles: how the topics, files and fields of a log map onto the dataset.

A profile is TOML with one table per stream (``[nav]``, ``[flow]``, ``[chem]``,
``[behavior]``) and a ``[mission]`` table.  Streams a profile does not name keep
the default layout (``/nav``, ``/adcp``, ``/fluorometer``, ``/behavior`` topics;
``nav.csv``, ``adcp.csv``, ``fluorometer.csv``, ``behavior.csv`` files).  Every
key is documented in ``docs/ingest.md``; an unknown key is an error.
"""

import contextlib
import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any, ClassVar, Self

from cptlogs.errors import IngestError, ProfileError
from cptlogs.files.textfiles import read_toml
from cptlogs.flowref import MODES

log = logging.getLogger(__name__)

MISSION_KEYS = (
    "mission_id", "origin_lat", "origin_lon", "full_scale", "threshold", "units",
    "source_lat", "source_lon", "source_x", "source_y",
)
TIME_UNITS = {"s": 1e9, "ms": 1e6, "us": 1e3, "ns": 1.0}


def _within(limit: float) -> Callable[[float], bool]:
    """The rule ``-limit <= value <= limit``."""
    return lambda value: -limit <= value <= limit


def _positive(value: float) -> bool:
    return value > 0.0


NUMBERS: dict[str, tuple[Callable[[float], bool], str]] = {
    "origin_lat": (_within(90.0), "a latitude in [-90, 90] degrees"),
    "origin_lon": (_within(180.0), "a longitude in [-180, 180] degrees"),
    "source_lat": (_within(90.0), "a latitude in [-90, 90] degrees"),
    "source_lon": (_within(180.0), "a longitude in [-180, 180] degrees"),
    "source_x": (_within(math.inf), "a finite number of metres"),
    "source_y": (_within(math.inf), "a finite number of metres"),
    "full_scale": (_positive, "a finite number above 0"),
    "threshold": (_positive, "a finite number above 0"),
    "scale": (_within(math.inf), "a finite number"),
    "offset": (_within(math.inf), "a finite number"),
    "time_offset_s": (_within(math.inf), "a finite number of seconds"),
    "declination_deg": (_within(180.0), "an angle in [-180, 180] degrees"),
    "gps_clock_offset_s": (_within(1e9), "a number of seconds in [-1e9, 1e9]"),
}
"""Every numeric key of a profile, ``mission.toml`` or ``cpt`` metadata: its rule and its text."""
TEXTS = ("mission_id", "units")
"""The keys of ``[mission]`` that hold text."""


def number(key: str, value: Any, where: str, error: type[IngestError] = ProfileError,
           text_ok: bool = False) -> float:
    """``value`` of numeric ``key`` as a float, or ``error`` naming ``where``, the key and value.

    A bool is not a number; text is read as a number only with ``text_ok`` (MCAP
    metadata, whose values are all text).  The number must be finite and meet
    the key's rule in :data:`NUMBERS`.
    """
    rule, wanted = NUMBERS[key]
    parsed = math.nan
    if isinstance(value, str) and text_ok:
        with contextlib.suppress(ValueError):
            parsed = float(value)
    elif isinstance(value, int | float) and not isinstance(value, bool):
        with contextlib.suppress(OverflowError):
            parsed = float(value)
    if not (math.isfinite(parsed) and rule(parsed)):
        raise error(f"{where} {key} = {_shown(value)}: expected {wanted}")
    return parsed


def mission_values(doc: dict[str, Any], where: str, error: type[IngestError] = ProfileError,
                   text_ok: bool = False) -> dict[str, float | str]:
    """The ``[mission]`` keys of ``doc`` checked and typed (see :func:`number`).

    An unknown key is an ``error``; ``mission_id`` and ``units`` must be text.
    """
    bad = set(doc) - set(MISSION_KEYS)
    if bad:
        raise error(f"{where}: unknown key(s) {sorted(bad)}; known: {list(MISSION_KEYS)}")
    return {key: _text(value, f"{where} {key}", "text", error) if key in TEXTS
            else number(key, value, where, error, text_ok) for key, value in doc.items()}


def _shown(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else f"{text[:57]}..."


@dataclass(frozen=True)
class StreamSpec:
    """Where one stream comes from and how its time is read.

    ``fields`` maps each role (``lat``, ``east``, ``value`` ...) to a dotted field
    path or a CSV column; roles in ``required`` were named by the user and must
    exist in the data, the others are taken when present.  ``time`` is
    ``log_time``, ``publish_time`` (MCAP) or a field path; ``None`` means the
    reader's own clock (``log_time`` in MCAP, the ``time`` column in CSV).
    """

    STREAM: ClassVar[str] = ""
    ROLES: ClassVar[tuple[str, ...]] = ()
    DEFAULT_TOPIC: ClassVar[str] = ""
    DEFAULT_FILE: ClassVar[str] = ""

    topic: str | None = None
    file: str | None = None
    time: str | None = None
    time_units: str = "s"
    time_offset_s: float = 0.0
    fields: dict[str, str] = field(default_factory=dict)
    required: frozenset[str] = frozenset()
    from_profile: bool = False

    @classmethod
    def default(cls) -> Self:
        """The default layout of this stream: every role under its own name, none required."""
        return cls(fields={role: role for role in cls.ROLES})

    @property
    def stream(self) -> str:
        return self.STREAM

    def topic_name(self) -> str:
        """The MCAP topic to read."""
        return self.topic or self.DEFAULT_TOPIC

    def file_name(self) -> str:
        """The CSV (or instrument) file to read."""
        return self.file or self.DEFAULT_FILE

    def time_from(self) -> str:
        """Where the stream's times come from, for messages."""
        return f"field {self.time!r}" if self.time else "the default time"

    def time_scale_ns(self) -> float:
        """Nanoseconds per unit of a numeric time field."""
        return TIME_UNITS[self.time_units]


@dataclass(frozen=True)
class NavSpec(StreamSpec):
    """Navigation: lat/lon (degrees) or x/y (metres east/north), depth, altitude, heading, speed.

    ``heading_quaternion`` names an orientation object with ``x, y, z, w`` (ENU);
    its yaw becomes the heading.  ``declination_deg`` (degrees, east positive) is
    added to a heading that refers to magnetic north.
    """

    STREAM: ClassVar[str] = "nav"
    ROLES: ClassVar[tuple[str, ...]] = (
        "lat", "lon", "x", "y", "depth", "altitude", "heading", "speed",
    )
    DEFAULT_TOPIC: ClassVar[str] = "/nav"
    DEFAULT_FILE: ClassVar[str] = "nav.csv"
    heading_units: str = "deg"
    heading_ref: str = "compass"
    heading_quaternion: str | None = None
    declination_deg: float = 0.0


@dataclass(frozen=True)
class FlowSpec(StreamSpec):
    """Water velocity: east/north (m/s, earth frame) or direction and speed.

    ``bins`` and ``reference`` (what the platform's motion is taken from:
    ``auto``, ``bottom-track``, ``gps`` or ``none``) apply to ADCP profile files,
    ``plan`` (which of an AD2CP file's burst and averaged profiles feeds ``flow``)
    to AD2CP files (``docs/ingest.md``);
    ``declination_deg`` (east positive) turns velocities from magnetic to true north;
    ``gps_clock_offset_s`` (GPS UTC minus the ADCP clock, s) replaces the one a PD0
    reader takes from the file's GPS fixes.
    The optional role ``velocity_reference`` is a text field naming each row's
    reference as ``flow.reference`` stores it (what cptlogs' own logs carry).
    """

    STREAM: ClassVar[str] = "flow"
    ROLES: ClassVar[tuple[str, ...]] = ("east", "north", "direction", "speed",
                                        "velocity_reference")
    DEFAULT_TOPIC: ClassVar[str] = "/adcp"
    DEFAULT_FILE: ClassVar[str] = "adcp.csv"
    direction_units: str = "deg"
    direction_ref: str = "compass"
    direction_sense: str = "toward"
    bins: str | None = None
    reference: str = "auto"
    plan: str = "auto"
    declination_deg: float = 0.0
    gps_clock_offset_s: float | None = None


@dataclass(frozen=True)
class ChemSpec(StreamSpec):
    """Chemical sensor: ``value`` converted to ``units`` as ``raw * scale + offset``."""

    STREAM: ClassVar[str] = "chem"
    ROLES: ClassVar[tuple[str, ...]] = ("value",)
    DEFAULT_TOPIC: ClassVar[str] = "/fluorometer"
    DEFAULT_FILE: ClassVar[str] = "fluorometer.csv"
    scale: float = 1.0
    offset: float = 0.0
    full_scale: float | None = None
    threshold: float | None = None
    units: str | None = None


@dataclass(frozen=True)
class BehaviorSpec(StreamSpec):
    """The vehicle's own behaviour log: ``mode`` (text)."""

    STREAM: ClassVar[str] = "behavior"
    ROLES: ClassVar[tuple[str, ...]] = ("mode",)
    DEFAULT_TOPIC: ClassVar[str] = "/behavior"
    DEFAULT_FILE: ClassVar[str] = "behavior.csv"


SPECS: dict[str, type[StreamSpec]] = {
    s.STREAM: s for s in (NavSpec, FlowSpec, ChemSpec, BehaviorSpec)
}
CHOICES = {
    "time_units": tuple(TIME_UNITS),
    "heading_units": ("deg", "rad"),
    "heading_ref": ("compass", "math"),
    "direction_units": ("deg", "rad"),
    "direction_ref": ("compass", "math"),
    "direction_sense": ("toward", "from"),
    "reference": MODES,
    "plan": ("auto", "burst", "averaged"),
}


DEFAULT_NAME = "default"
"""The name of the default layouts (no profile): what ``cptlogs info`` prints, and a name
:func:`resolve_profile` takes."""


@dataclass(frozen=True)
class Profile:
    """A complete mapping: one spec per stream and the ``[mission]`` values.

    A ``file`` read from a profile file is already resolved against its folder.
    ``ros_distro`` is not a key of the file: the ROS 2 distribution whose standard
    message types decode a bag that stores no definitions (``None``: the default of
    :mod:`cptlogs.rosdistro`), set by the ingest for the run.
    """

    nav: NavSpec = field(default_factory=NavSpec.default)
    flow: FlowSpec = field(default_factory=FlowSpec.default)
    chem: ChemSpec = field(default_factory=ChemSpec.default)
    behavior: BehaviorSpec = field(default_factory=BehaviorSpec.default)
    mission: dict[str, Any] = field(default_factory=dict)
    name: str = DEFAULT_NAME
    ros_distro: str | None = None

    def specs(self) -> tuple[StreamSpec, ...]:
        """The stream specs in the documented order."""
        return (self.nav, self.flow, self.chem, self.behavior)


SHIPPED_DIR = Path(__file__).resolve().parent.parent / "profiles"


def shipped_profiles() -> dict[str, Path]:
    """The profiles shipped with cptlogs, by name (file name without ``.toml``)."""
    return {p.stem: p for p in sorted(SHIPPED_DIR.glob("*.toml"))}


def shipped_summary(path: Path) -> str:
    """The first comment line of a shipped profile: what it maps."""
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.startswith("#"):
            return line.lstrip("# ").strip()
    return ""


def resolve_profile(name_or_path: str | Path) -> Profile:
    """A profile file, the shipped profile of that name (``ros2-navsat``), or ``default``
    (the default layouts, the name ``cptlogs info`` prints for a mission ingested without one).
    """
    path = Path(name_or_path)
    shipped = shipped_profiles()
    if not path.exists() and str(name_or_path) == DEFAULT_NAME:
        return Profile()
    if not path.exists() and str(name_or_path) in shipped:
        return load_profile(shipped[str(name_or_path)])
    if not path.exists():
        raise ProfileError(f"no profile file {path} and no shipped profile of that name "
                           f"(shipped: {', '.join([DEFAULT_NAME, *shipped])})")
    return load_profile(path)


ProfileLike = Profile | str | Path
"""What the Python API takes as a profile: a :class:`Profile`, a TOML file's path, or a
shipped profile's name."""


def as_profile(value: ProfileLike | Sequence[ProfileLike] | None,
               name: str = "profile") -> Profile:
    """One :class:`Profile` from ``value``: a profile, a path or shipped name, or a sequence of
    those combined as :func:`combine` does (later ones win); ``None`` is the default layouts.

    Raises :class:`ProfileError` naming the argument ``name`` for anything else.
    """
    if value is None:
        return Profile()
    if isinstance(value, Profile):
        return value
    if isinstance(value, str | Path):
        return resolve_profile(value)
    if isinstance(value, Sequence) and all(isinstance(v, Profile | str | Path) for v in value):
        return combine([as_profile(v, name) for v in value])
    raise ProfileError(f"{name} {value!r}: expected a Profile, a profile file's path or a "
                       "shipped profile's name, or a list of those")


def combine(profiles: list[Profile]) -> Profile:
    """One profile from several: each stream and mission key from the last that names it."""
    if not profiles:
        return Profile()
    merged = profiles[0]
    for later in profiles[1:]:
        named: dict[str, Any] = {s.stream: s for s in later.specs() if s.from_profile}
        merged = replace(merged, **named, mission={**merged.mission, **later.mission},
                         name=f"{merged.name}+{later.name}")
    return merged


def load_profile(path: Path | str) -> Profile:
    """Read a profile from a TOML file; raises :class:`ProfileError` naming the bad key."""
    path = Path(path)
    doc = read_toml(path, "profile", ProfileError)
    return parse_profile(doc, str(path), base_dir=path.parent)


def parse_profile(doc: dict[str, Any], name: str, base_dir: Path | None = None) -> Profile:
    """Build a profile from its parsed TOML tables; ``file`` paths start at ``base_dir``."""
    unknown = set(doc) - {*SPECS, "mission"}
    if unknown:
        raise ProfileError(
            f"profile {name}: unknown table(s) {sorted(unknown)}; "
            f"expected {sorted({*SPECS, 'mission'})}"
        )
    specs: dict[str, Any] = {
        stream: _parse_stream(SPECS[stream], doc[stream], name, base_dir)
        for stream in SPECS
        if stream in doc
    }
    where = f"profile {name} [mission]"
    mission = mission_values(_table(doc.get("mission", {}), where), where)
    return Profile(**specs, mission=mission, name=name)


def profile_tables(profile: Profile) -> dict[str, dict[str, Any]]:
    """The TOML tables of ``profile`` with every default filled in (``parse_profile``
    reads them back): per stream its role -> field mapping and options (the default
    topic and file included), and ``[mission]``.  Options left unset are left out."""
    internal = {"fields", "required", "from_profile"}
    tables = {}
    for spec in profile.specs():
        options = {f.name: getattr(spec, f.name) for f in fields(spec) if f.name not in internal}
        options.update(topic=spec.topic_name(), file=spec.file_name())
        tables[spec.stream] = {**spec.fields,
                               **{k: v for k, v in options.items() if v is not None}}
    return {**tables, "mission": dict(profile.mission)}


def with_declination(profile: Profile, declination_deg: float | None) -> Profile:
    """``profile`` with ``declination_deg`` (east positive) for both the nav heading and the
    flow, replacing the profile's own; ``None`` keeps the profile's."""
    if declination_deg is None:
        return profile
    value = number("declination_deg", declination_deg, "declination", IngestError)
    return replace(profile, nav=replace(profile.nav, declination_deg=value),
                   flow=replace(profile.flow, declination_deg=value))


def _table(value: Any, where: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise ProfileError(f"{where} must be a table, got {value!r}")
    return value


def _parse_stream(spec: type[StreamSpec], doc: Any, name: str,
                  base_dir: Path | None) -> StreamSpec:
    where = f"profile {name} [{spec.STREAM}]"
    doc = _table(doc, where)
    options = {f.name for f in fields(spec)} - {"fields", "required", "from_profile"}
    known = set(spec.ROLES) | options
    if spec is FlowSpec:
        doc = _old_bottom_track(doc, where)
    bad = set(doc) - known
    if bad:
        raise ProfileError(
            f"{where}: unknown key(s) {sorted(bad)}; known: {sorted(known)}"
        )
    roles = {k: _text(v, f"{where} {k}") for k, v in doc.items() if k in spec.ROLES}
    values = {k: _option(k, v, where) for k, v in doc.items() if k in options}
    if "file" in values and base_dir is not None:
        values["file"] = str(base_dir / values["file"])
    if spec is NavSpec and values.get("heading_quaternion") and "heading" in roles:
        raise ProfileError(f"{where}: give heading or heading_quaternion, not both")
    return replace(
        spec.default(), fields=roles or dict(spec.default().fields),
        required=frozenset(roles), from_profile=True, **values,
    )


OLD_BOTTOM_TRACK = "bottom_track"
"""The flow key that ``reference`` replaces: ``on``, ``off``, ``auto`` read as below."""
_OLD_REFERENCES = {"on": "bottom-track", "off": "none", "auto": "auto"}


def with_reference(profile: Profile, reference: str | None) -> Profile:
    """``profile`` with the flow's ``reference`` replaced; ``None`` keeps the profile's."""
    if reference is None:
        return profile
    if reference not in CHOICES["reference"]:
        raise IngestError(f"reference {reference!r}: expected one of "
                          f"{list(CHOICES['reference'])}", option="reference")
    return replace(profile, flow=replace(profile.flow, reference=reference))


def _old_bottom_track(doc: dict[str, Any], where: str) -> dict[str, Any]:
    """``doc`` with an old ``bottom_track`` key read as the ``reference`` it means."""
    if OLD_BOTTOM_TRACK not in doc:
        return doc
    value = doc[OLD_BOTTOM_TRACK]
    if "reference" in doc or value not in _OLD_REFERENCES:
        raise ProfileError(f"{where} {OLD_BOTTOM_TRACK} = {_shown(value)}: replaced by "
                           f"reference = one of {list(CHOICES['reference'])} (bottom_track "
                           "'on' is 'bottom-track', 'off' is 'none'); give reference only")
    log.warning("%s: bottom_track = %r is read as reference = %r (the key's new name)",
                where, value, _OLD_REFERENCES[value])
    rest = {k: v for k, v in doc.items() if k != OLD_BOTTOM_TRACK}
    return {**rest, "reference": _OLD_REFERENCES[value]}


def _text(value: Any, where: str, kind: str = "a field name (text)",
          error: type[IngestError] = ProfileError) -> str:
    if not isinstance(value, str) or not value:
        raise error(f"{where} must be {kind}, got {_shown(value)}")
    return value


def _option(key: str, value: Any, where: str) -> Any:
    if key in CHOICES:
        if value not in CHOICES[key]:
            raise ProfileError(f"{where} {key} = {value!r}: expected one of {list(CHOICES[key])}")
        return value
    if key in NUMBERS:
        return number(key, value, where)
    return _text(value, f"{where} {key}")
