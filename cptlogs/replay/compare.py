"""Several declarers on the same missions: one row per mission and method, Table II per method.

:func:`compare` replays every method (a :class:`MethodSpec`: a declarer's name and its
parameters) over every mission whose true source is known and returns one row per
mission and method (:data:`COLUMNS`).  The outcome and the identification time follow
:mod:`cptlogs.evaluation.table2` (valid within 10 m; identification time from the first nav fix
within 10 m of the source), with ``none`` for no declaration (Table II's over-time).
:func:`tables` and :func:`to_markdown` give one Table II per method, side by side;
:func:`write_compare` and :func:`read_compare` the Parquet file.  ``docs/declarers.md``
documents the comparison.
"""

import json
import logging
import math
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from cptlogs.dataset import Mission
from cptlogs.dataset.mission import META_FILE
from cptlogs.errors import ReplayError
from cptlogs.evaluation.table2 import (
    VALID_RADIUS_M,
    Table2,
    classify,
    identification_time_s,
    summarize,
    table_rows,
)
from cptlogs.files.atomic import atomic_file
from cptlogs.files.outputs import PARQUET, stamp_parquet
from cptlogs.files.textfiles import loads
from cptlogs.replay.declare import Declaration, declare, read_summarised
from cptlogs.replay.methods import get_method

log = logging.getLogger(__name__)

COLUMNS = ("mission", "method", "params", "declared", "t_s", "x_m", "y_m", "lat", "lon",
           "error_m", "ident_time_s", "outcome")
"""The columns of a comparison, one row per mission and method."""
OUTCOMES = ("valid", "spurious", "none")
"""A row's outcome: declared within 10 m, declared farther away, no declaration."""
NONE_IS = "overtime"
"""The Table II outcome (:data:`cptlogs.evaluation.table2.OUTCOMES`) of a row without
declaration."""
NONE_NOTE = "Over-time: no declaration by the end of the mission."
PARQUET_META_KEY = b"cptlogs.compare"
"""The Parquet key-value entry holding the comparison's skipped missions."""
SCHEMA = pa.schema([
    ("mission", pa.string()), ("method", pa.string()), ("params", pa.string()),
    ("declared", pa.bool_()), ("t_s", pa.float64()), ("x_m", pa.float64()),
    ("y_m", pa.float64()), ("lat", pa.float64()), ("lon", pa.float64()),
    ("error_m", pa.float64()), ("ident_time_s", pa.float64()), ("outcome", pa.string()),
])
FIND_DEPTH = 2
"""How deep below a folder that is not a mission its missions are looked for (a Monte
Carlo results directory holds them in ``missions/seed-NNNNNN/``)."""


@dataclass(frozen=True)
class MethodSpec:
    """A declarer to compare: its registered ``name`` and the ``params`` it is given
    (by field name, values or their text as for ``cptlogs declare --param``; the
    method's defaults for the rest)."""

    name: str
    params: dict[str, Any] = field(default_factory=dict)

    @property
    def label(self) -> str:
        """``name``, then the given parameters: ``siz_m eps_m=3`` (for messages)."""
        return " ".join([self.name, *(f"{k}={v}" for k, v in sorted(self.params.items()))])


@dataclass(frozen=True)
class PreparedMethod:
    """A :class:`MethodSpec` checked once, before any mission: its ``params`` as the row's
    JSON (every parameter, defaults included) and the replay it runs on each mission."""

    spec: MethodSpec
    params: str
    replay: Callable[[Mission], Declaration]


def prepare(spec: MethodSpec) -> PreparedMethod:
    """Check ``spec`` against the registry (:mod:`cptlogs.replay.methods`); raises
    :class:`ReplayError` for an unknown method or a bad parameter.  The replay uses exactly
    these parameters (a ``threshold`` of ``None`` is each mission's own), never the
    declarer a simulated mission recorded."""
    method = get_method(spec.name)
    params = method.make_params(spec.params)
    doc = json.dumps(method.params_json(params), allow_nan=False)
    return PreparedMethod(spec, doc, lambda mission: declare(mission, method, params))


def compare(missions: Iterable[Mission], methods: Sequence[MethodSpec]) -> pd.DataFrame:
    """One row per mission with a known source and per method (:data:`COLUMNS`).

    Missions are read one at a time (pass a generator for many); one without a known
    source is skipped with a logged warning, and the frame's ``attrs["skipped"]`` lists
    the ids of those skipped.  Raises :class:`ReplayError` for no method, a method
    given twice, two missions with one id, no mission with a known source, or a mission
    a method cannot replay.
    """
    prepared = prepare_methods(methods)
    rows: list[dict[str, Any]] = []
    skipped: list[str] = []
    seen: dict[str, str] = {}
    for mission in missions:
        mission_id = mission.meta.mission_id
        where = str(mission.path or "(in memory)")
        if mission_id in seen:
            raise ReplayError(f"two missions have the id {mission_id!r} ({seen[mission_id]} "
                              f"and {where}): compare needs distinct mission ids")
        seen[mission_id] = where
        if not has_known_source(mission):
            log.warning("mission %r (%s) has no known source: skipped", mission_id, where)
            skipped.append(mission_id)
            continue
        first_s = first_approach_s(mission)
        rows.extend(_row(mission, m, first_s) for m in prepared)
    if not rows:
        raise ReplayError(f"none of the {len(seen)} missions given has a known source: "
                          "nothing to compare")
    frame = pd.DataFrame(rows, columns=list(COLUMNS)).astype(
        {"declared": bool, **{c: float for c in COLUMNS[4:11]}})
    frame.attrs["skipped"] = skipped
    return frame


def prepare_methods(methods: Sequence[MethodSpec]) -> tuple[PreparedMethod, ...]:
    """Every one of ``methods`` prepared (:func:`prepare`); raises :class:`ReplayError` for
    none, one given twice, or a bad one."""
    prepared = tuple(map(prepare, methods))
    if not prepared:
        raise ReplayError("compare needs at least one method")
    seen: set[tuple[str, str]] = set()
    for method in prepared:
        key = (method.spec.name, method.params)
        if key in seen:
            raise ReplayError(f"the method {method.spec.label!r} is given twice (with the "
                              "same parameters): give each method once")
        seen.add(key)
    return prepared


def has_known_source(mission: Mission) -> bool:
    """Whether the true source of ``mission`` is known in the local frame."""
    source = mission.meta.source
    return source is not None and source.x_m is not None and source.y_m is not None


def first_approach_s(mission: Mission, radius_m: float = VALID_RADIUS_M) -> float:
    """The first nav time (s since t0) within ``radius_m`` of the true source, NaN if none."""
    source = mission.meta.source
    if source is None or source.x_m is None or source.y_m is None:
        raise ValueError(f"mission {mission.meta.mission_id!r} has no known source")
    nav = mission.table("nav")
    d = np.hypot(nav["x_m"].to_numpy(float) - source.x_m, nav["y_m"].to_numpy(float) - source.y_m)
    inside = np.flatnonzero(d <= radius_m)
    return float(mission.t_s("nav")[inside[0]]) if len(inside) else math.nan


def _row(mission: Mission, method: PreparedMethod, first_s: float) -> dict[str, Any]:
    result = method.replay(mission)
    outcome = classify(result.declared, _nan(result.error_m) if result.declared else math.nan)
    return {
        "mission": mission.meta.mission_id, "method": method.spec.name, "params": method.params,
        "declared": result.declared, "t_s": _nan(result.t_s), "x_m": _nan(result.x_m),
        "y_m": _nan(result.y_m), "lat": _nan(result.lat), "lon": _nan(result.lon),
        "error_m": _nan(result.error_m),
        "ident_time_s": identification_time_s(_nan(result.t_s), first_s),
        "outcome": "none" if outcome == NONE_IS else outcome,
    }


def _nan(value: float | None) -> float:
    return math.nan if value is None else float(value)


def method_groups(frame: pd.DataFrame) -> Iterator[tuple[str, pd.DataFrame]]:
    """The rows of each method (name and parameters), in the frame's order, labelled by the
    method's name (with its parameters when the name appears with several)."""
    keys = list(dict.fromkeys(zip(frame["method"], frame["params"], strict=True)))
    for name, params in keys:
        rows = frame[(frame["method"] == name) & (frame["params"] == params)]
        yield _label(name, params, [p for n, p in keys if n == name]), rows


def _label(name: str, params: str, variants: list[str]) -> str:
    """``name``, with the parameters in which it differs from its ``variants``."""
    docs = [loads(v) for v in variants]
    doc = loads(params)
    differ = sorted(k for k in doc if any(d.get(k) != doc[k] for d in docs))
    return " ".join([name, *(f"{k}={doc[k]}" for k in differ)])


def tables(frame: pd.DataFrame) -> list[tuple[str, Table2]]:
    """Table II (:func:`cptlogs.evaluation.table2.summarize`) of each method, labelled as in
    :func:`method_groups`; a row without declaration counts as over-time."""
    return [(label, summarize(rows.assign(outcome=rows["outcome"].replace("none", NONE_IS))))
            for label, rows in method_groups(frame)]


def side_by_side(frame: pd.DataFrame) -> tuple[list[str], list[tuple[str, ...]]]:
    """The methods' labels and Table II's rows (:func:`cptlogs.evaluation.table2.table_rows`),
    each row its heading then one formatted value per method."""
    named = tables(frame)
    columns = [table_rows(table) for _, table in named]
    rows = [(heading, *(col[i][1] for col in columns))
            for i, (heading, _) in enumerate(columns[0] if columns else [])]
    return [label for label, _ in named], rows


def to_markdown(frame: pd.DataFrame) -> str:
    """The methods' Tables II side by side, as Markdown (over-time: no declaration)."""
    labels, rows = side_by_side(frame)
    lines = ["| Table II | " + " | ".join(labels) + " |", "| --- |" + " --- |" * len(labels)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + f"\n\n{NONE_NOTE}\n"


def to_json(frame: pd.DataFrame, rows: bool = True) -> dict[str, Any]:
    """The ``cptlogs compare --json`` object: Table II per method, the skipped missions and,
    with ``rows``, every row (NaN as null)."""
    doc: dict[str, Any] = {
        "missions": int(frame["mission"].nunique()),
        "skipped": list(frame.attrs.get("skipped", [])),
        "methods": [{"label": label, "method": g["method"].iloc[0],
                     "params": loads(g["params"].iloc[0]),
                     "table2": table.to_json()}
                    for (label, g), (_, table) in zip(method_groups(frame), tables(frame),
                                                      strict=True)],
    }
    if rows:
        doc["rows"] = [{k: _json_value(v) for k, v in row.items()}
                       for row in frame.to_dict(orient="records")]
    return doc


def _json_value(value: Any) -> Any:
    if isinstance(value, float) and math.isnan(value):
        return None
    return value.item() if isinstance(value, np.generic) else value


def find_missions(paths: Iterable[Path | str]) -> list[Path]:
    """The mission directories ``paths`` name: a mission itself, or every mission up to
    :data:`FIND_DEPTH` levels below a folder that is not one (sorted by path).  Raises
    :class:`ReplayError` for a path that is neither, or a mission named twice."""
    found: list[Path] = []
    for given in map(Path, paths):
        if (given / META_FILE).is_file():
            found.append(given)
            continue
        if not given.is_dir():
            raise ReplayError(f"{given}: no such mission or folder")
        below = sorted(p.parent for depth in range(1, FIND_DEPTH + 1)
                       for p in given.glob("/".join(["*"] * depth) + "/" + META_FILE))
        if not below:
            raise ReplayError(f"{given}: not a mission dataset (no {META_FILE}) and no mission "
                              f"in it up to {FIND_DEPTH} levels down")
        found.extend(below)
    resolved = [p.resolve() for p in found]
    twice = [p for p, r in zip(found, resolved, strict=True) if resolved.count(r) > 1]
    if twice:
        raise ReplayError(f"{twice[0]}: the mission is given twice: give each mission once")
    return found


def write_compare(frame: pd.DataFrame, path: Path | str, force: bool = False) -> Path:
    """Write a comparison as Parquet, atomically; the schema's ``cptlogs.compare`` entry
    holds the skipped missions.  An existing ``path`` is replaced only with ``force``."""
    path = Path(path)
    table = pa.Table.from_pandas(frame[list(COLUMNS)], schema=SCHEMA, preserve_index=False)
    meta = json.dumps({"skipped": list(frame.attrs.get("skipped", []))}, allow_nan=False)
    table = table.replace_schema_metadata({**(table.schema.metadata or {}),
                                           PARQUET_META_KEY: meta.encode()})
    with atomic_file(path, force=force, kind=PARQUET) as tmp:
        pq.write_table(stamp_parquet(table), tmp)
    return path


def read_compare(path: Path | str) -> pd.DataFrame:
    """Read a file of :func:`write_compare` (``attrs["skipped"]`` restored); raises
    :class:`ReplayError` when it is not one."""
    table, meta = read_summarised(path, PARQUET_META_KEY,
                                  "a cptlogs compare output (make one with cptlogs compare)")
    missing = [c for c in COLUMNS if c not in table.column_names]
    if missing:
        raise ReplayError(f"{path}: not a cptlogs compare output: it lacks the columns {missing}")
    try:
        skipped = loads(meta)["skipped"]
    except (ValueError, KeyError, TypeError) as err:
        raise ReplayError(f"{path}: the {PARQUET_META_KEY!r} key is not a compare "
                          f"summary: {err}") from err
    frame = table.select(list(COLUMNS)).to_pandas()
    unknown = sorted(set(frame["outcome"]) - set(OUTCOMES))
    if unknown:
        raise ReplayError(f"{path}: unknown outcome(s) {unknown}: expected one of "
                          f"{list(OUTCOMES)}")
    frame.attrs["skipped"] = list(skipped)
    return frame
