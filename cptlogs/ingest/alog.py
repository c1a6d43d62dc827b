"""MOOS-IvP alogs: MOOS variables mapped onto streams, one row per publishing cycle.

In an alog a profile field names a MOOS variable (``[chem] value = "FLUOR_V"``)
and ``topic`` the publishing app (the SOURCE column).  Streams no profile names
take the shipped ``moos-nav`` profile's mapping.  The lines of the variables a
stream uses are sorted by time (pLogger replays last values at start-up, out of
order); the variables published at one time form one row, and a variable missing
from a row takes its last value if that is at most :data:`MAX_AGE_NS` old.
The byte layout is ``cptlogs.ingest.alogscan``'s.
"""

import logging
from dataclasses import dataclass, replace
from functools import cache
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa

from cptlogs.errors import IngestError
from cptlogs.ingest.alogscan import ScanResult, head_text, is_alog, logstart_ns, numbers, scan
from cptlogs.ingest.extract import extract_stream
from cptlogs.ingest.profile import Profile, StreamSpec, load_profile, shipped_profiles
from cptlogs.ingest.source import InputData, Progress, RecordOrder, file_provenance

DEFAULT_PROFILE = "moos-nav"
"""The shipped profile whose mapping applies to the streams a profile does not name."""
MAX_AGE_NS = 1_000_000_000
"""A variable missing from a cycle takes its last value when at most this old (1 s)."""
MAX_OFFSET_S = 1e10
"""A TIME this far from LOGSTART (about 300 years) is malformed (and would overflow ns)."""
TEXT_ROLES = frozenset({"mode"})
CORE = {"nav": (("x", "y"), ("lat", "lon")), "flow": (("east", "north"), ("direction", "speed")),
        "chem": (("value",),), "behavior": (("mode",),)}
"""Per stream, the sets of roles of which one must be complete for the stream to be read."""
CLOCKS = ("log_time", None)
log = logging.getLogger(__name__)


@dataclass
class Variable:
    """The lines of one MOOS variable, sorted by time: ns, source (an index into ``apps``),
    number (NaN if text), text (for the text roles)."""

    time_ns: np.ndarray
    apps: np.ndarray
    source: np.ndarray
    number: np.ndarray
    text: np.ndarray | None


class AlogReader:
    """The MOOS-IvP alog reader (``format = "alog"``), plain or gzip."""

    name = "alog"
    description = "MOOS-IvP alog (pLogger; .alog.gz too): variables mapped by moos-nav or a profile"
    suffixes = (".alog", ".alog.gz")

    def sniff(self, path: Path, head: bytes) -> bool:
        return path.is_file() and is_alog(head_text(path))

    def read(self, path: Path, profile: Profile, progress: Progress | None) -> InputData:
        head = head_text(path)
        if not is_alog(head):
            raise IngestError(f"{path}: not a MOOS alog: it does not start with a '%%' header "
                              "holding LOGSTART")
        start_ns = logstart_ns(head, path)
        specs = alog_specs(profile)
        names = sorted({v for s in specs for v in _variables(s)})
        texts = sorted({s.fields[r] for s in specs for r in TEXT_ROLES if r in s.fields})
        result = scan(path, names, progress)
        found, line_ns = _variables_found(result, names, texts, start_ns)
        damage = damage_notes(path, result)
        for note in damage:
            log.warning("%s", note)
        notes = list(damage)
        streams: dict[str, pd.DataFrame] = {}
        for spec in specs:
            table = _stream(spec, found, path, notes)
            if table is not None:
                streams[spec.stream] = table
        if not streams:
            apps = sorted({s.topic for s in specs if s.topic})
            asked = f" as published by {', '.join(apps)}" if apps else ""
            raise IngestError(f"{path}: none of the variables {names} is in the alog{asked}; "
                              f"map its variables in a profile (it has {_some_variables(path)})")
        nav = streams.get("nav")
        notes += _frame_notes(path, _nav_spec(specs), nav)
        return InputData(
            provenance=[file_provenance(path, self.name, not damage, result.lines)],
            streams=streams, notes=notes, order=_order(line_ns, found))


def variable_streams(profile: Profile) -> dict[str, frozenset[str]]:
    """The streams each MOOS variable read from an alog feeds, under ``profile``: a
    variable not named here changes no row."""
    streams: dict[str, set[str]] = {}
    for spec in alog_specs(profile):
        for name in _variables(spec):
            streams.setdefault(name, set()).add(spec.stream)
    return {name: frozenset(s) for name, s in streams.items()}


def _nav_spec(specs: list[StreamSpec]) -> StreamSpec | None:
    """The nav spec among ``specs`` (None when a profile gave nav a CSV file)."""
    return next((s for s in specs if s.stream == "nav"), None)


def alog_specs(profile: Profile) -> list[StreamSpec]:
    """The stream specs for an alog: the profile's, ``moos-nav``'s for streams it does not name."""
    return [spec if spec.from_profile else fallback
            for spec, fallback in zip(profile.specs(), _default_specs(), strict=True)
            if not (spec.from_profile and spec.file and not spec.topic)]


@cache
def _default_specs() -> tuple[StreamSpec, ...]:
    """The stream specs of the shipped ``moos-nav`` profile (a file of the package, read
    once: every poll of ``cptlogs watch`` reads an alog)."""
    return tuple(load_profile(shipped_profiles()[DEFAULT_PROFILE]).specs())


def _variables(spec: StreamSpec) -> list[str]:
    names = list(spec.fields.values())
    if spec.time not in CLOCKS:
        names.append(spec.time)
    return names


def _variables_found(result: ScanResult, names: list[str], texts: list[str],
                     start_ns: int) -> tuple[dict[str, Variable], np.ndarray]:
    """Each variable of ``names`` that the scan found, its lines sorted by time (stable),
    and the times of those lines in file order."""
    if not result.blocks:
        return {}, np.zeros(0, dtype=np.int64)
    var = np.concatenate([b.var for b in result.blocks])
    seconds = np.concatenate([numbers(b.time) for b in result.blocks])
    _drop_wild_times(result, var, seconds)
    time_ns = start_ns + np.round(seconds * 1e9).astype(np.int64)
    sources = pa.chunked_array([b.source for b in result.blocks]).combine_chunks()
    codes = sources.dictionary_encode()
    apps = _decoded(codes.dictionary)
    source = codes.indices.to_numpy(zero_copy_only=False)
    values = pa.chunked_array([b.value for b in result.blocks])
    numeric = np.concatenate([b.numeric for b in result.blocks])
    number = np.full(len(var), np.nan)
    if numeric.any():
        number[numeric] = numbers(values.filter(pa.array(numeric)).combine_chunks())
    found = {}
    for k in np.unique(var[var >= 0]):
        rows = np.flatnonzero(var == k)
        rows = rows[np.argsort(time_ns[rows], kind="stable")]
        text = None
        if names[k] in texts:
            text = _decoded(values.take(pa.array(rows)).combine_chunks())
        found[names[k]] = Variable(time_ns[rows], apps, source[rows], number[rows], text)
    return found, time_ns[var >= 0]


def _order(line_ns: np.ndarray, found: dict[str, Variable]) -> RecordOrder | None:
    """How the lines read lie in the file: a row takes a variable's last value at most
    :data:`MAX_AGE_NS` old, and a variable with several sources has one chosen from the
    whole file."""
    if not len(line_ns):
        return None
    apps = {name: np.unique(v.apps[v.source]) for name, v in found.items()}
    return RecordOrder(first_ns=int(line_ns[0]), last_ns=int(line_ns.max()),
                       ordered=bool(np.all(np.diff(line_ns) >= 0)), reach_ns=MAX_AGE_NS,
                       local=all(len(a) == 1 for a in apps.values()),
                       sources=tuple(sorted((name, str(a[0])) for name, a in apps.items()
                                            if len(a) == 1)))


def _drop_wild_times(result: ScanResult, var: np.ndarray, seconds: np.ndarray) -> None:
    """Count lines whose TIME is :data:`MAX_OFFSET_S` or more from LOGSTART as malformed and
    take them out (``var`` set to -1): no clock runs centuries from its start."""
    wild = ~(np.abs(seconds) < MAX_OFFSET_S)
    if not wild.any():
        return
    first = int(np.concatenate([b.line for b in result.blocks])[wild].min())
    result.first_malformed = first if result.first_malformed < 0 else min(first,
                                                                          result.first_malformed)
    result.malformed += int(wild.sum())
    var[wild] = -1
    seconds[wild] = 0.0


def _decoded(array: pa.Array) -> np.ndarray:
    """Bytes as text: UTF-8 where valid, else Latin-1 (every byte a character)."""
    out = []
    for raw in array.to_pylist():
        try:
            out.append(raw.decode("utf-8"))
        except UnicodeDecodeError:
            out.append(raw.decode("latin-1"))
    return np.asarray(out, dtype=object)


def damage_notes(path: Path, result: ScanResult) -> list[str]:
    """What was dropped or cut: an unterminated last line, a gzip problem, malformed lines."""
    notes = []
    if result.stream_problem:
        notes.append(f"{path}: {result.stream_problem}; every whole line before it is kept")
    if result.cut_at is not None:
        notes.append(f"{path}: the file does not end with a newline: its last line (line "
                     f"{result.cut_at}) may be cut short and is ignored")
    if result.malformed:
        notes.append(f"{path}: {result.malformed} malformed line(s) dropped (a time that is "
                     "not a number, or fewer than the 3 fields TIME VARIABLE SOURCE), the first "
                     f"at line {result.first_malformed}")
    return notes


def _stream(spec: StreamSpec, found: dict[str, Variable], path: Path, notes: list[str]
            ) -> pd.DataFrame | None:
    """The raw stream of ``spec`` (None, with a note, when none of its variables is there)."""
    sources = {v: _one_source(v, found[v], spec, path, notes)
               for v in _variables(spec) if v in found}
    chosen = {v: var for v, var in sources.items() if var is not None}
    fields = {role: v for role, v in spec.fields.items() if v in chosen}
    if spec.stream == "nav" and {"x", "y"} <= set(fields) and {"lat", "lon"} & set(fields):
        geographic = [fields.pop(r) for r in ("lat", "lon") if r in fields]
        notes.append(f"{path}: {'/'.join(geographic)} not used: lat/lon come from "
                     f"{fields['x']}/{fields['y']} and the origin (MOOS projects them with its "
                     "own grid, which differs from cptlogs' by up to about 0.1 %)")
    if not chosen:
        notes.append(f"{path}: no {'/'.join(dict.fromkeys(_variables(spec)))} in the alog: "
                     f"{spec.stream} not read")
        return None
    if not any(set(roles) <= set(fields) for roles in CORE[spec.stream]):
        wanted = " or ".join(" and ".join(spec.fields.get(r, r) for r in roles)
                             for roles in CORE[spec.stream])
        raise IngestError(f"{path}: [{spec.stream}] needs {wanted}; the alog has only "
                          f"{sorted(chosen)} of the variables mapped")
    times = _union([var.time_ns for var in chosen.values()])
    columns = {}
    for v, var in chosen.items():
        as_text = var.text is not None and v in {spec.fields.get(r) for r in TEXT_ROLES}
        if not as_text and np.isnan(var.number).all():
            raise IngestError(f"{path}: variable {v} holds no number in its {len(var.number)} "
                              f"line(s); map a numeric variable to [{spec.stream}]")
        text = var.text if as_text else None
        columns[v] = _as_of(var.time_ns, var.number if text is None else text, times)
    table = pa.table(columns)
    narrowed = replace(spec, fields=fields, required=frozenset())
    return extract_stream(narrowed, table, str(path), {"log_time": times})


def _one_source(name: str, var: Variable, spec: StreamSpec, path: Path, notes: list[str]
                ) -> Variable | None:
    """The lines of ``var`` from the profile's ``topic`` app, else from its busiest source."""
    counts = np.bincount(var.source, minlength=len(var.apps))
    apps, counts, codes = var.apps[counts > 0], counts[counts > 0], np.flatnonzero(counts)
    if spec.topic:
        pick = spec.topic
        if pick not in apps:
            notes.append(f"{path}: {name} is not published by {pick} (only by "
                         f"{', '.join(apps)}): not used for [{spec.stream}]")
            return None
    else:
        pick = apps[np.argmax(counts)]
        if len(apps) > 1:
            shares = ", ".join(f"{a} ({c} lines)"
                               for a, c in sorted(zip(apps, counts, strict=True)))
            notes.append(f"{path}: {name} is published by {shares}: {pick} used; choose with "
                         f"topic = \"APP\" in the profile's [{spec.stream}]")
    keep = var.source == codes[list(apps).index(pick)]
    text = var.text[keep] if var.text is not None else None
    return Variable(var.time_ns[keep], var.apps, var.source[keep], var.number[keep], text)


def _union(times: list[np.ndarray]) -> np.ndarray:
    """The distinct times of sorted arrays (of one cycle's variables, often all the same)."""
    if all(np.array_equal(t, times[0]) for t in times[1:]) and np.all(np.diff(times[0]) > 0):
        return times[0]
    return np.unique(np.concatenate(times))


def _as_of(time_ns: np.ndarray, values: np.ndarray, at_ns: np.ndarray) -> np.ndarray:
    """``values`` at each of ``at_ns``: the last published at or before it, at most 1 s old.

    Of several lines at one time the last in the file wins; older or none is
    NaN (None for text).
    """
    idx = np.searchsorted(time_ns, at_ns, side="right") - 1
    fresh = (idx >= 0) & (at_ns - time_ns[np.maximum(idx, 0)] <= MAX_AGE_NS)
    out = values[np.maximum(idx, 0)].copy()
    out[~fresh] = None if out.dtype == object else np.nan
    return out


def _frame_notes(path: Path, nav_spec: StreamSpec | None, nav: pd.DataFrame | None
                 ) -> list[str]:
    if nav is None or nav_spec is None or "x_m" not in nav:
        return []
    x, y = nav_spec.fields["x"], nav_spec.fields["y"]
    return [f"{path}: {x}/{y} are metres east/north of the MOOS datum (LatOrigin/LongOrigin "
            "of the .moos file), which an alog does not record: the origin given to ingest is "
            "taken as the datum; without one the mission has local coordinates only"]


def _some_variables(path: Path) -> str:
    """The variables named in the first lines of the alog, for an error message."""
    names = []
    for line in head_text(path, 1 << 20).split(b"\n"):
        words = line.split(None, 3)
        if len(words) >= 3 and not words[0].startswith(b"%%"):
            names.append(words[1].decode("latin-1"))
    unique = sorted(set(names))
    return f"variables {unique[:20]}" + (f" and {len(unique) - 20} more" if len(unique) > 20
                                         else "") if unique else "no variable lines"
