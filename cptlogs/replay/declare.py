"""Offline replay of one mission with one method: every evaluation and the first declaration.

:func:`declare` returns a :class:`Declaration`; :meth:`Declaration.to_json` is the
``cptlogs declare --json`` object and :func:`write_evaluations` the ``-o`` Parquet
file (one row per evaluation).  ``docs/declarers.md`` has the methods, and
:func:`recorded_declarer` the declarer a simulated mission flew.
"""

import json
import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from numbers import Real
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from cptlogs.dataset import Mission
from cptlogs.errors import ReplayError
from cptlogs.files.atomic import atomic_file
from cptlogs.files.outputs import PARQUET, stamp_parquet
from cptlogs.files.textfiles import loads
from cptlogs.geo import LocalFrame
from cptlogs.humanfmt import count
from cptlogs.replay.lcdp import LCDP_COLUMNS, REQUIRED_STREAMS
from cptlogs.replay.method import Evaluations, Method, Streams
from cptlogs.replay.methods import DEFAULT_METHOD, get_method, method_of
from cptlogs.timefmt import NS_PER_S, iso_utc

if TYPE_CHECKING:
    import pandas as pd

log = logging.getLogger(__name__)

PARQUET_META_KEY = b"cptlogs.replay"
RECORDED_KEY = "declarer"
"""The key of ``attributes.simulator`` (``mission.json``) holding the declarer the
simulated vehicle flew: ``{"method": name, "params": {...}}``."""


@dataclass(frozen=True, eq=False)
class Declaration:
    """The outcome of replaying one method over one mission.

    ``replayed`` is what the method's replay returned; :attr:`lcdps` (also
    :attr:`evaluations`) is its table, one row per evaluation in time order (for
    ``siz_m``, one per LCDP: the columns of ``lcdp.LCDP_COLUMNS``, ``declared`` and
    ``siz.EVALUATION_COLUMNS``), built when first used.  ``params`` is the method's
    parameters with the threshold used filled in.  Times are seconds since the mission's
    ``t0``; ``t_s`` is the ``t_eval_s`` of the first declaring evaluation.
    ``n_lcdps_seen`` counts the evaluations up to it (all of them when none declared).
    """

    mission_id: str
    method: Method
    params: Any
    n_hits: int
    replayed: Evaluations
    declared: bool
    t_s: float | None
    time_utc: str | None
    x_m: float | None
    y_m: float | None
    lat: float | None
    lon: float | None
    n_lcdps_seen: int
    error_m: float | None

    @property
    def lcdps(self) -> "pd.DataFrame":
        """Every evaluation as a DataFrame (``replayed.table``)."""
        return self.replayed.table

    @property
    def evaluations(self) -> "pd.DataFrame":
        """Every evaluation (the same table as :attr:`lcdps`)."""
        return self.lcdps

    @property
    def n_lcdps(self) -> int:
        """Number of evaluations in the whole log (of LCDPs, for an LCDP method)."""
        return len(self.replayed)

    @property
    def lam_s(self) -> float | None:
        """The method's ``lam_s`` (s), ``None`` when it has none."""
        return getattr(self.params, "lam_s", None)

    @property
    def threshold(self) -> float:
        """The hit threshold used."""
        threshold: float = self.params.threshold
        return threshold

    def params_json(self) -> dict[str, Any]:
        """Every parameter used, as JSON values."""
        return self.method.params_json(self.params)

    def to_json(self, evaluations: bool = False) -> dict[str, Any]:
        """The ``cptlogs declare --json`` object; ``evaluations`` adds every evaluation.

        ``n_lcdps_seen`` and ``n_lcdps`` for an LCDP method, ``n_evaluations_seen`` and
        ``n_evaluations`` for every method."""
        doc: dict[str, Any] = {
            "declared": self.declared, "t_s": self.t_s, "time_utc": self.time_utc,
            "x_m": self.x_m, "y_m": self.y_m, "lat": self.lat, "lon": self.lon,
        }
        if self.method.per_lcdp:
            doc |= {"n_lcdps_seen": self.n_lcdps_seen, "n_lcdps": self.n_lcdps}
        doc |= {"n_evaluations_seen": self.n_lcdps_seen, "n_evaluations": self.n_lcdps,
                "n_hits": self.n_hits, "error_m": self.error_m, "method": self.method.name,
                "params": self.params_json(), "mission": self.mission_id}
        if evaluations:
            doc["evaluations"] = [_evaluation_json(row, self.method)
                                 for row in self.lcdps.itertuples()]
        return doc

    def summary(self, evaluations: bool = False) -> str:
        """A few lines for people; ``evaluations`` adds one line per evaluation."""
        unit = "LCDP" if self.method.per_lcdp else "evaluation"
        params = ", ".join(f"{k} {_text(v)}" for k, v in self.params_json().items())
        lines = [f"mission {self.mission_id}: {count(self.n_hits, 'hit')}, "
                 f"{count(self.n_lcdps, unit)}",
                 f"method {self.method.name} ({params})"]
        if self.declared:
            where = f"x {self.x_m:.2f} m, y {self.y_m:.2f} m"
            if self.lat is not None:
                where += f" (lat {self.lat:.7f}, lon {self.lon:.7f})"
            lines.append(f"declared at t {self.t_s:.3f} s ({self.time_utc}) after "
                         f"{count(self.n_lcdps_seen, unit)}: {where}")
            if self.error_m is not None:
                lines.append(f"error to the true source: {self.error_m:.2f} m")
        else:
            lines.append(f"no declaration after {count(self.n_lcdps, unit)}")
        if evaluations:
            lines.extend(_evaluation_line(row) for row in self.lcdps.itertuples())
        return "\n".join(lines)


def _text(value: object) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def _evaluation_line(row: Any) -> str:
    head = f"  t_eval {row.t_eval_s:10.3f} s"
    mark = "  declared" if row.declared else ""
    if hasattr(row, "r_m"):
        if math.isnan(row.r_m):
            return f"{head}  not evaluated (< n_ini LCDPs or zero flow)"
        return f"{head}  R {row.r_m:8.2f} m{mark}"
    if math.isnan(row.est_x_m):
        return f"{head}  no estimate"
    return f"{head}  estimate x {row.est_x_m:.2f} m, y {row.est_y_m:.2f} m{mark}"


def _evaluation_json(row: Any, method: Method) -> dict[str, Any]:
    """One evaluation as JSON: ``t_eval``, the estimate, the method's own columns (not
    the LCDP's inputs; ``siz_m``: R, the flow-frame box, its corners and
    ``box_members``) and ``declared``."""
    doc: dict[str, Any] = {"t_eval": row.t_eval_s, "est_x_m": _or_none(row.est_x_m),
                           "est_y_m": _or_none(row.est_y_m)}
    for name in method.columns:
        if name in LCDP_COLUMNS or name in doc:
            continue
        value = getattr(row, name)
        if name == "box_members":
            doc[name] = [int(i) for i in value]
        elif isinstance(value, Real) and not isinstance(value, bool | np.bool_):
            doc[name] = _or_none(float(value))
    doc["declared"] = bool(row.declared)
    return doc


def _or_none(value: float) -> float | None:
    return None if math.isnan(value) else float(value)


def declare(
    mission: Mission,
    method: Any = DEFAULT_METHOD,
    params: Any = None,
) -> Declaration:
    """Replay ``method`` (a name, a :class:`Method`, or parameters of a registered
    method, which name it) over ``mission`` as the vehicle would have run it online;
    ``params`` default to the method's (a ``threshold`` of ``None`` is the mission's own).

    Raises :class:`ReplayError` when the mission lacks chem, nav or flow, or when
    ``params`` is not the method's parameter type.  No hit or no declaration is a
    normal result.
    """
    if not isinstance(method, str | Method):
        method, params = method_of(method), method
    method = get_method(method) if isinstance(method, str) else method
    params = method.defaults() if params is None else params
    if not isinstance(params, method.params):
        raise ReplayError(f"method {method.name} takes {method.params.__name__} parameters, "
                          f"got {type(params).__name__}")
    streams = Streams.of(mission, getattr(params, "threshold", None))
    if hasattr(params, "threshold"):
        params = replace(params, threshold=streams.threshold)
    if streams.n_hits == 0:
        log.warning("mission %r: no chem value above the threshold %g: no LCDP, no declaration",
                    mission.meta.mission_id, streams.threshold)
    return declaration_of(mission, method, params, streams.n_hits,
                          method.replay(streams, params))


def declaration_of(
    mission: Mission, method: Method, params: Any, n_hits: int, replayed: Evaluations,
) -> Declaration:
    """The :class:`Declaration` of ``replayed``, evaluations of ``method`` with ``params``
    over ``mission`` whose log held ``n_hits`` hits (an offline replay, or an online one:
    ``cptlogs watch``)."""
    common = {"mission_id": mission.meta.mission_id, "method": method, "params": params,
              "n_hits": n_hits, "replayed": replayed}
    first = replayed.first
    if first is None:
        return Declaration(**common, declared=False, t_s=None, time_utc=None, x_m=None,
                           y_m=None, lat=None, lon=None, n_lcdps_seen=len(replayed),
                           error_m=None)
    columns = replayed.columns
    x, y = float(columns["est_x_m"][first]), float(columns["est_y_m"][first])
    t_s = float(columns["t_eval_s"][first])
    lat = lon = None
    if mission.meta.origin is not None:
        origin = mission.meta.origin
        lat_a, lon_a = LocalFrame(origin.lat, origin.lon).to_latlon(x, y)
        lat, lon = float(lat_a), float(lon_a)
    return Declaration(
        **common, declared=True, t_s=t_s,
        time_utc=iso_utc(mission.meta.t0_ns + _eval_ns(columns, first)),
        x_m=x, y_m=y, lat=lat, lon=lon, n_lcdps_seen=first + 1,
        error_m=source_error_m(mission, x, y),
    )


def _eval_ns(columns: Mapping[str, Any], row: int) -> int:
    """Row ``row``'s evaluation time, exact int64 ns since ``t0``: the LCDP methods' own
    ``t_eval_ns``; else ``t_eval_s`` rounded to the ns (exact while the time since ``t0``
    is under about 100 days, 2**53 ns, where float64 seconds still resolve a nanosecond)."""
    if "t_eval_ns" in columns:
        return int(columns["t_eval_ns"][row])
    return round(float(columns["t_eval_s"][row]) * NS_PER_S)


def declare_if_possible(mission: Mission, method: Any = DEFAULT_METHOD,
                        params: Any = None) -> Declaration | None:
    """The replay of ``method`` over ``mission`` (as :func:`declare`), or ``None`` when it
    lacks a stream the replay needs.

    Invalid parameters still raise :class:`~cptlogs.errors.ReplayError`.
    """
    if not set(REQUIRED_STREAMS) <= set(mission.streams):
        return None
    return declare(mission, method, params)


def siz_box_corners(row: "pd.Series") -> np.ndarray:
    """The four corners (4 x 2 array, m east and north) of one evaluation's SIZ box, as
    the evaluation gives them (``box_x0_m .. box_y3_m``, ``cptlogs.replay.siz``)."""
    corners = np.array([[row[f"box_x{i}_m"], row[f"box_y{i}_m"]] for i in range(4)], float)
    if not np.isfinite(corners).all():
        raise ReplayError(f"evaluation at t_eval {row['t_eval_s']} s has no SIZ box")
    return corners


def shown_box(result: Declaration) -> int | None:
    """Index of the evaluation whose box the map draws: the first declaration, else the
    smallest box evaluated (``None`` when nothing was evaluated)."""
    table = result.lcdps
    if "r_m" not in table:
        return None
    if result.declared:
        return int(np.argmax(table["declared"].to_numpy()))
    r = table["r_m"].to_numpy(float)
    return int(np.nanargmin(r)) if np.isfinite(r).any() else None


def recorded_declarer(mission: Mission) -> tuple[Method, Any] | None:
    """The method and parameters a simulated mission's vehicle declared with online
    (``attributes.simulator.declarer`` of ``mission.json``), ``None`` for a mission
    without.  A simulated mission written before that key gets ``siz_m`` with the
    recorded ``siz`` parameters and ``lam_s``.  A malformed record is a :class:`ReplayError`.
    """
    simulator = mission.meta.attributes.get("simulator")
    if not isinstance(simulator, dict):
        return None
    record = simulator.get(RECORDED_KEY)
    where = f"mission {mission.meta.mission_id!r}: attributes.simulator.{RECORDED_KEY}"
    if record is None:
        sim_params = simulator.get("params")
        if not (isinstance(sim_params, dict) and isinstance(sim_params.get("siz"), dict)):
            return None
        record = {"method": DEFAULT_METHOD,
                  "params": {**sim_params["siz"], "lam_s": sim_params.get("lam_s", 5.0)}}
        where = f"mission {mission.meta.mission_id!r}: attributes.simulator.params"
    if not (isinstance(record, dict) and isinstance(record.get("method"), str)
            and isinstance(record.get("params", {}), dict)):
        raise ReplayError(f"{where} must be an object with a method name and params")
    try:
        method = get_method(record["method"])
        return method, method.make_params(record.get("params", {}))
    except ReplayError as err:
        raise ReplayError(f"{where}: {err}") from err


def source_error_m(mission: Mission, x_m: float, y_m: float) -> float | None:
    """Distance (m) from (``x_m``, ``y_m``) to the true source, ``None`` when unknown."""
    source = mission.meta.source
    if source is None or source.x_m is None or source.y_m is None:
        return None
    return math.hypot(x_m - source.x_m, y_m - source.y_m)


def write_evaluations(result: Declaration, path: Path | str, force: bool = False) -> Path:
    """Write ``result.lcdps`` (LCDPs with their evaluations) as Parquet, atomically.

    The schema metadata key ``cptlogs.replay`` holds the JSON summary (without
    evaluations); an existing ``path`` is replaced only with ``force``.
    """
    path = Path(path)
    table = pa.Table.from_pandas(result.lcdps, preserve_index=False)
    meta = json.dumps(result.to_json(), allow_nan=False).encode()
    table = table.replace_schema_metadata({**(table.schema.metadata or {}),
                                           PARQUET_META_KEY: meta})
    with atomic_file(path, force=force, kind=PARQUET) as tmp:
        pq.write_table(stamp_parquet(table), tmp)
    return path


def read_summarised(path: Path | str, key: bytes, what: str) -> tuple[pa.Table, bytes]:
    """A Parquet file cptlogs wrote with a summary under the schema metadata ``key``: the
    table and the summary's bytes; :class:`ReplayError` naming ``what`` it should be."""
    try:
        table = pq.read_table(path)
    except (OSError, pa.ArrowException) as err:
        raise ReplayError(f"{path}: cannot read Parquet: {err}") from err
    meta = (table.schema.metadata or {}).get(key)
    if meta is None:
        raise ReplayError(f"{path}: not {what} (no {key!r} key)")
    return table, meta


def read_evaluations(path: Path | str) -> tuple["pd.DataFrame", dict[str, Any]]:
    """Read a file of :func:`write_evaluations`: the LCDP table and the JSON summary."""
    table, meta = read_summarised(path, PARQUET_META_KEY, "a cptlogs declare output")
    try:
        return _tuples(table.to_pandas()), loads(meta)
    except ValueError as err:
        raise ReplayError(f"{path}: the {PARQUET_META_KEY!r} key is not JSON: {err}") from err


def _tuples(table: "pd.DataFrame") -> "pd.DataFrame":
    """``table`` with its list columns (Parquet gives arrays) as tuples, as written."""
    for name in table.columns:
        if table[name].dtype == object and len(table) and \
                isinstance(table[name].iloc[0], np.ndarray):
            table[name] = [tuple(int(i) for i in v) for v in table[name]]
    return table
