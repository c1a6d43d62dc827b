"""Hypothesis strategies for hostile structured inputs: CSV, TOML profiles, metadata, options.

Numbers include what broke cptlogs before (NaN, inf, 1e308, 2**70, 8e9 s,
0, negatives); text includes empty strings, control characters and bytes
that are not UTF-8.  The profile keys are those of docs/ingest.md.
"""

import math

from hypothesis import strategies as st

HOSTILE_NUMBERS = (0, -1, -0.5, 1e10, 1e30, 1e308, -1e308, 2**63, 2**70, -(2**70), 8e9,
                   math.nan, math.inf, -math.inf)
STREAM_KEYS = ("topic", "file", "time", "time_units", "time_offset_s")
TABLE_KEYS = {
    "nav": ("lat", "lon", "x", "y", "depth", "altitude", "heading", "speed", "heading_units",
            "heading_ref", "heading_quaternion", "declination_deg"),
    "flow": ("east", "north", "direction", "speed", "direction_units", "direction_ref",
             "direction_sense", "bins", "reference", "declination_deg"),
    "chem": ("value", "scale", "offset", "full_scale", "threshold", "units"),
    "behavior": ("mode",),
}
MISSION_KEYS = ("mission_id", "origin_lat", "origin_lon", "full_scale", "threshold", "units",
                "source_lat", "source_lon", "source_x", "source_y")
CHOICES = ("s", "ms", "us", "ns", "deg", "rad", "compass", "math", "toward", "from", "auto",
           "bottom-track", "gps", "none", "log_time", "publish_time", "1-3", "2.0m-4.5m", "0", "99")
FIELDS = {"nav.csv": ("lat", "lon", "x", "y", "depth", "heading", "speed"),
          "adcp.csv": ("east", "north"), "fluorometer.csv": ("value",),
          "behavior.csv": ("mode",)}


def numbers() -> st.SearchStrategy:
    """Hostile and ordinary numbers, integers and floats."""
    return st.one_of(st.sampled_from(HOSTILE_NUMBERS), st.floats(),
                     st.integers(min_value=-(2**70), max_value=2**70),
                     st.floats(min_value=-200, max_value=200))


def texts() -> st.SearchStrategy:
    """Short text, including empty, whitespace and control characters."""
    return st.one_of(st.sampled_from(("", " ", "nan", "inf", "1e308", "true", "x" * 300)),
                     st.text(max_size=12))


def number_texts() -> st.SearchStrategy:
    """Numbers written as text, as MCAP metadata and CLI options carry them."""
    return st.one_of(numbers().map(repr), texts())


def toml_values() -> st.SearchStrategy:
    """A TOML value: number, bool, string, array or table."""
    scalar = st.one_of(numbers(), st.booleans(), texts(), st.sampled_from(CHOICES))
    return st.one_of(scalar, st.lists(scalar, max_size=3),
                     st.dictionaries(st.sampled_from(("a", "sec")), scalar, max_size=2))


def toml_literal(value: object) -> str:
    """``value`` as a TOML literal (inline tables and arrays included)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float) and math.isnan(value):
        return "nan"
    if isinstance(value, float) and math.isinf(value):
        return "inf" if value > 0 else "-inf"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return '"' + "".join(c if c.isprintable() and c not in '"\\' else f"\\u{ord(c):04x}"
                             for c in value) + '"'
    if isinstance(value, list):
        return "[" + ", ".join(toml_literal(v) for v in value) + "]"
    return "{" + ", ".join(f"{k} = {toml_literal(v)}" for k, v in value.items()) + "}"


@st.composite
def profiles(draw) -> str:
    """A TOML profile text: some tables, some of their keys, hostile values."""
    tables = {**{t: STREAM_KEYS + keys for t, keys in TABLE_KEYS.items()},
              "mission": MISSION_KEYS}
    lines = []
    for table in draw(st.lists(st.sampled_from(sorted(tables)), min_size=1, max_size=3,
                               unique=True)):
        keys = draw(st.lists(st.sampled_from(tables[table]), min_size=1, max_size=3,
                             unique=True))
        lines.append(f"[{table}]")
        lines += [f"{k} = {toml_literal(draw(toml_values()))}" for k in keys]
    return "\n".join(lines) + "\n"


def metadata() -> st.SearchStrategy:
    """An MCAP ``cpt`` metadata record: known and unknown keys, text values."""
    keys = st.one_of(st.sampled_from(MISSION_KEYS), st.text(max_size=8))
    return st.dictionaries(keys, number_texts(), max_size=6)


@st.composite
def csv_cells(draw, kind: str) -> bytes:
    """One CSV cell: a number, text, empty, or bytes that are not UTF-8."""
    if kind == "text":
        return draw(st.one_of(texts().map(str.encode), st.sampled_from((b"\xff\xfe", b"\x80"))))
    return draw(st.one_of(numbers().map(lambda v: repr(v).encode()),
                          st.sampled_from((b"", b"nan", b"NaN", b"inf", b"-inf", b"\xff", b"1e400",
                                           b"abc")),
                          st.floats(min_value=-5, max_value=5).map(lambda v: repr(v).encode())))


@st.composite
def csv_times(draw, rows: int) -> list[bytes]:
    """A ``time`` column in Unix s, ms or ns, ISO 8601, or hostile values."""
    unit = draw(st.sampled_from((1, 1_000, 1_000_000_000, 0)))
    start = draw(st.sampled_from((1_700_000_000, 0, -1, 10**12, 4_102_444_800)))
    step = draw(st.sampled_from((0.1, 0, -0.1, 1.0)))
    if unit == 0:
        return [f"2023-11-14T22:13:{20 + i * step:09.6f}Z".encode() for i in range(rows)]
    times = [repr((start + i * step) * unit).encode() for i in range(rows)]
    if draw(st.booleans()):
        times[draw(st.integers(0, rows - 1))] = draw(csv_cells("number"))
    return times


@st.composite
def csv_files(draw, name: str) -> bytes:
    """A CSV file of the default layout ``name``, with hostile headers, times and cells."""
    columns = list(draw(st.lists(st.sampled_from(FIELDS[name]), min_size=1, unique=True)))
    if draw(st.integers(0, 4)) == 0:
        columns.append(draw(st.sampled_from(("time", "", "Ünïcode", "a,b", "\ufeffx"))))
    rows = draw(st.integers(1, 25))
    kind = "text" if name == "behavior.csv" else "number"
    body = [b",".join([t, *(draw(csv_cells(kind)) for _ in columns)])
            for t in draw(csv_times(rows))]
    header = b",".join([b"time", *(c.encode() for c in columns)])
    if draw(st.integers(0, 9)) == 0:
        header = header.replace(b"time", b"t\xffime", 1)
    return b"\n".join([header, *body]) + b"\n"


def option_numbers() -> st.SearchStrategy:
    """Hostile values of a numeric CLI option, as text."""
    return st.one_of(st.sampled_from(("0", "-1", "1e10", "1e308", "nan", "inf", "-inf",
                                      str(2**70), str(10**30), "", "abc")),
                     numbers().map(repr))


@st.composite
def declare_options(draw) -> list[str]:
    """Options of ``cptlogs declare``: each given or not, hostile values."""
    return _options(draw, ("--eps", "--n-dec", "--n-m", "--n-ini", "--lam", "--threshold"))


@st.composite
def sweep_options(draw) -> list[str]:
    """Options of ``cptlogs sweep``: value lists and ranges with hostile numbers."""
    grid = st.one_of(option_numbers(), st.builds(lambda a, b, c: f"{a}:{b}:{c}",
                                                  option_numbers(), option_numbers(),
                                                  option_numbers()))
    out = []
    for flag in draw(st.lists(st.sampled_from(("--eps", "--n-dec", "--n-m", "--n-ini", "--lam")),
                              unique=True, max_size=3)):
        out += [flag, draw(grid)]
    return out + _options(draw, ("--threshold", "--radius", "--top"))


@st.composite
def sim_options(draw) -> list[str]:
    """Options of ``cptlogs sim run``: seed, time limit, snapshots, origin."""
    out = _options(draw, ("--seed", "--t-max", "--snapshots"))
    if draw(st.booleans()):
        out += ["--origin", draw(option_numbers()), draw(option_numbers())]
    return out


def _options(draw, flags: tuple[str, ...]) -> list[str]:
    out = []
    for flag in draw(st.lists(st.sampled_from(flags), unique=True, max_size=3)):
        out += [flag, draw(option_numbers())]
    return out


@st.composite
def ingest_options(draw) -> list[str]:
    """``--origin`` and ``--mission-id`` of ``cptlogs ingest`` with hostile text."""
    out = []
    if draw(st.booleans()):
        out += ["--origin", f"{draw(option_numbers())},{draw(option_numbers())}"]
    if draw(st.booleans()):
        out += ["--mission-id", draw(st.one_of(texts(), st.just("../escape"), st.just("a/b")))]
    return out
