"""Parameter sweeps: one method replayed for every parameter combination on every mission.

:class:`MethodGrid` holds the values swept for any method's parameters (the threshold
is one value, not swept); :class:`SweepGrid` is the ``siz_m`` grid of the SIZ options.
Every method's combination is replayed with :attr:`Method.replay`; for ``siz_m``,
LCDPs depend only on ``lam`` and the threshold, so they are extracted once per
``(mission, lam)`` and a numba kernel runs every combination of that ``lam`` through
:func:`~cptlogs.replay.siz.siz_evaluate`, stopping at the first declaration.  Each
row equals what :func:`~cptlogs.replay.declare.declare` gives.
"""

import itertools
import math
import typing
from collections.abc import Iterable
from dataclasses import dataclass, fields, replace
from decimal import Decimal, InvalidOperation
from pathlib import Path

import numba
import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from cptlogs import replay
from cptlogs.dataset import Mission
from cptlogs.errors import ReplayError
from cptlogs.files.atomic import atomic_file
from cptlogs.files.outputs import PARQUET, stamp_parquet
from cptlogs.humanfmt import count, whole
from cptlogs.replay.lcdp import check_streams, lam_ns, lcdp_columns
from cptlogs.replay.method import Method, Streams, convert_value
from cptlogs.replay.paramchecks import check_count
from cptlogs.replay.siz import METHOD as SIZ_M
from cptlogs.replay.siz import lcdp_arrays, siz_evaluate
from cptlogs.replay.sizparams import ESTIMATES, SizParams

PARAM_COLUMNS = ("eps_m", "n_dec", "n_m", "n_ini", "estimate", "lam_s")
"""The ``siz_m`` parameters a sweep row holds (its threshold has a column of its own)."""
RESULT_COLUMNS = ("declared", "t_s", "x_m", "y_m", "error_m", "n_lcdps_seen", "truth_known")
"""The outcome columns of a sweep row: the declaration, its error and the LCDPs seen."""
OPTION_NAMES = {"eps_m": "eps", "n_dec": "n-dec", "n_m": "n-m", "n_ini": "n-ini",
                "lam_s": "lam"}
"""Short names a figure accepts for a ``siz_m`` parameter (``eps`` for ``eps_m``);
messages name the parameters themselves."""
BOTH_ESTIMATES = "both"
"""The estimate text that sweeps every estimate (:data:`~cptlogs.replay.sizparams.ESTIMATES`)."""
MAX_VALUES = 100_000
"""The most values one swept parameter may take."""
MAX_COMBINATIONS = 1_000_000
"""The most combinations a grid may have (the product of the value counts, counted before
combinations with ``n_dec > n_m`` or ``n_ini > n_m`` are skipped)."""
MAX_ROWS = 2_000_000
"""The most rows (missions x combinations) one sweep may hold in memory (about 250 MB)."""


def parse_values(text: str, name: str, kind: type[float] = float) -> tuple[float, ...]:
    """Values of parameter ``name``: ``a:b:step`` or ``a:b`` (inclusive, step 1) or
    ``v1,v2,...``.

    ``kind`` is ``float`` or ``int``; decimal arithmetic keeps ``0:1:0.1`` exact.
    Raises :class:`ReplayError` naming the parameter (its ``option``) on malformed text.
    """
    text = text.strip()
    try:
        if ":" in text:
            values = _range(text, name)
        else:
            values = [Decimal(v.strip()) for v in text.split(",")]
    except InvalidOperation as err:
        raise _bad(name, text, "is not a list v1,v2,... or a range a:b:step") \
            from err
    if not all(v.is_finite() for v in values):
        raise _bad(name, text, "has a value that is not a finite number")
    if kind is int:
        if any(v != v.to_integral_value() for v in values):
            raise _bad(name, text, "must contain whole numbers only")
        return tuple(dict.fromkeys(int(v) for v in values))
    return tuple(dict.fromkeys(float(v) for v in values))


def _bad(name: str, text: str, why: str) -> ReplayError:
    """The error for the values ``text`` of parameter ``name``; the CLI adds its flag."""
    return ReplayError(f"{name} values {text!r} {why}", option=name)


def value_count(text: str, name: str) -> int:
    """How many values :func:`parse_values` makes of ``text`` (at most; duplicates count),
    computed from the range or list without building it."""
    text = text.strip()
    if ":" not in text:
        return len(text.split(","))
    try:
        return _range_spec(text, name)[2]
    except InvalidOperation as err:
        raise _bad(name, text, "is not a list v1,v2,... or a range a:b:step") \
            from err


def _range_spec(text: str, name: str) -> tuple[Decimal, Decimal, int]:
    """``(start, step, count)`` of the range ``a:b[:step]``, checked."""
    parts = text.split(":")
    if len(parts) not in (2, 3):
        raise _bad(name, text, "is not a range a:b or a:b:step")
    start, stop = Decimal(parts[0]), Decimal(parts[1])
    step = Decimal(parts[2]) if len(parts) == 3 else Decimal(1)
    if not (step.is_finite() and step > 0) or not (start.is_finite() and stop.is_finite()):
        raise _bad(name, text, "needs finite bounds and a step > 0")
    if stop < start:
        raise _bad(name, text, "is empty: the end is below the start")
    count = int((stop - start) / step) + 1
    if count > MAX_VALUES:
        raise _bad(name, text, f"has {count} values, more than {MAX_VALUES}")
    return start, step, count


def _range(text: str, name: str) -> list[Decimal]:
    start, step, count = _range_spec(text, name)
    return [start + i * step for i in range(count)]


def _estimates(text: str) -> tuple[str, ...]:
    """The estimate names of a comma-separated list, or all of them for ``"both"`` (alone);
    :class:`ReplayError` for any other name."""
    if text.strip() == BOTH_ESTIMATES:
        return ESTIMATES
    names = tuple(dict.fromkeys(e.strip() for e in text.split(",")))
    if BOTH_ESTIMATES in names:
        raise _bad("estimate", text, f"lists {BOTH_ESTIMATES!r} with others: {BOTH_ESTIMATES!r} "
                   f"must stand alone (it is every estimate, {','.join(ESTIMATES)})")
    unknown = [e for e in names if e not in ESTIMATES]
    if unknown:
        raise _bad("estimate", text, f"has {unknown[0]!r}: give {', '.join(ESTIMATES)}, a "
                   f"list of them or {BOTH_ESTIMATES}")
    return names


def check_grid_size(counts: dict[str, int]) -> None:
    """Raise :class:`ReplayError` if the value ``counts`` (per :data:`PARAM_COLUMNS` name)
    make more than :data:`MAX_COMBINATIONS` combinations."""
    total = math.prod(counts.values())
    if total > MAX_COMBINATIONS:
        swept = tuple(name for name, count in counts.items() if count > 1)
        sizes = " x ".join(f"{name} {counts[name]}" for name in swept)
        raise ReplayError(f"sweep: the grid has {total} combinations ({sizes}), more than the "
                          f"limit of {MAX_COMBINATIONS}: sweep fewer values", option=swept)


@dataclass(frozen=True)
class SweepGrid:
    """The values swept for each parameter; every valid combination is replayed.

    Combinations with ``n_dec > n_m`` or ``n_ini > n_m`` are skipped; any other
    invalid value (see :class:`SizParams`, ``lam_s >= 0``) raises :class:`ReplayError`.
    """

    eps_m: tuple[float, ...] = (SizParams.eps_m,)
    n_dec: tuple[int, ...] = (SizParams.n_dec,)
    n_m: tuple[int, ...] = (SizParams.n_m,)
    n_ini: tuple[int, ...] = (SizParams.n_ini,)
    estimate: tuple[str, ...] = (SizParams.estimate,)
    lam_s: tuple[float, ...] = (SizParams.lam_s,)

    def __post_init__(self) -> None:
        for name in PARAM_COLUMNS:
            if not getattr(self, name):
                raise ReplayError(f"sweep: no value given for {name}", option=name)
        check_grid_size({name: len(getattr(self, name)) for name in PARAM_COLUMNS})
        for eps in self.eps_m:
            SizParams(eps_m=eps)
        for name in ("n_dec", "n_m", "n_ini"):
            for value in getattr(self, name):
                check_count(name, value)
        for estimate in self.estimate:
            SizParams(estimate=estimate)
        for lam in self.lam_s:
            lam_ns(lam)

    @classmethod
    def parse(cls, **texts: str) -> "SweepGrid":
        """A grid from option texts keyed by field name (see :func:`parse_values`);
        ``estimate`` is a comma-separated list of names, or ``"both"`` for every estimate.
        The grid's size is checked (:func:`check_grid_size`) before any value list is built."""
        check_grid_size({name: len(_estimates(text)) if name == "estimate"
                         else value_count(text, name)
                         for name, text in texts.items()})
        values: dict[str, tuple[typing.Any, ...]] = {}
        for name, text in texts.items():
            if name == "estimate":
                values[name] = _estimates(text)
            else:
                kind = int if name in ("n_dec", "n_m", "n_ini") else float
                values[name] = parse_values(text, name, kind)
        return cls(**values)

    def combinations(self) -> pd.DataFrame:
        """One row per valid combination, columns :data:`PARAM_COLUMNS`."""
        rows = [c for c in itertools.product(*(getattr(self, n) for n in PARAM_COLUMNS))
                if c[1] <= c[2] and c[3] <= c[2]]
        if not rows:
            raise ReplayError("sweep: no combination has n_dec <= n_m and n_ini <= n_m",
                              option=("n_dec", "n_ini", "n_m"))
        combos = pd.DataFrame(rows, columns=list(PARAM_COLUMNS))
        return combos.astype({"eps_m": float, "n_dec": np.int64, "n_m": np.int64,
                              "n_ini": np.int64, "lam_s": float})

    def method_grid(self) -> "MethodGrid":
        """The same grid as a ``siz_m`` :class:`MethodGrid`."""
        return MethodGrid(SIZ_M, {name: getattr(self, name) for name in PARAM_COLUMNS})


def swept_names(method: Method) -> tuple[str, ...]:
    """The parameters of ``method`` a grid sweeps: all but ``threshold``."""
    return tuple(f.name for f in fields(method.params) if f.name != "threshold")


@dataclass(frozen=True, eq=False)
class MethodGrid:
    """The values swept for each parameter of ``method`` (:func:`swept_names`; a name
    left out keeps its default).  Every combination the method's parameters accept is
    replayed; a value no combination accepts raises that combination's
    :class:`ReplayError`."""

    method: Method
    values: dict[str, tuple[typing.Any, ...]]

    def __post_init__(self) -> None:
        names = swept_names(self.method)
        unknown = sorted(set(self.values) - set(names))
        if unknown:
            raise ReplayError(f"sweep: method {self.method.name} has no parameter(s) "
                              f"{', '.join(unknown)}; it sweeps {', '.join(names)}",
                              option=tuple(unknown))
        for name, values in self.values.items():
            if not values:
                raise ReplayError(f"sweep: no value given for {name}", option=name)
        check_grid_size({name: len(v) for name, v in self.values.items()})

    @classmethod
    def parse(cls, method: Method, texts: dict[str, str]) -> "MethodGrid":
        """A grid from texts by parameter name: numbers as :func:`parse_values`
        (``a:b:step``, ``a:b`` or ``v1,v2``), texts and flags as ``v1,v2`` (``estimate``
        of ``siz_m`` also ``both``).  The size is checked before any list is built; errors
        name the parameter (their ``option``)."""
        names = swept_names(method)
        unknown = sorted(set(texts) - set(names))
        if unknown:
            raise ReplayError(f"sweep: method {method.name} has no parameter(s) "
                              f"{', '.join(unknown)}; it sweeps {', '.join(names)}",
                              option=tuple(unknown))
        hints = typing.get_type_hints(method.params)
        kinds = {name: _base_kind(hints[name]) for name in texts}
        check_grid_size({name: value_count(text, name)
                         if kinds[name] in (int, float) else len(text.split(","))
                         for name, text in texts.items()})
        values: dict[str, tuple[typing.Any, ...]] = {}
        for name, text in texts.items():
            if method is SIZ_M and name == "estimate":
                values[name] = _estimates(text)
            elif kinds[name] in (int, float):
                values[name] = parse_values(text, name, int if kinds[name] is int else float)
            else:
                values[name] = tuple(dict.fromkeys(
                    convert_value(f"{method.name} parameter {name}", v, hints[name], name)
                    for v in text.split(",")))
        return cls(method, values)

    @property
    def size(self) -> int:
        """The combinations asked: the product of the value counts (a parameter left out
        counts once), before any is skipped."""
        return math.prod(len(v) for v in self.values.values())

    def skipped_reason(self) -> str:
        """What the combinations the grid asks for but never replays have: for ``siz_m``
        ``with n_dec > n_m`` (or ``n_ini``, or both, whichever of them exceeds an ``n_m``
        value), for another method ``that METHOD refuses``."""
        if self.method is not SIZ_M:
            return f"that {self.method.name} refuses"
        defaults = self.method.defaults()
        value = {n: self.values.get(n, (getattr(defaults, n),)) for n in ("n_dec", "n_ini", "n_m")}
        above = [n for n in ("n_dec", "n_ini") if max(value[n]) > min(value["n_m"])]
        return f"with {' or '.join(above)} > n_m"

    def combinations(self) -> pd.DataFrame:
        """One row per accepted combination; columns :func:`swept_names` (for ``siz_m``
        those of :meth:`SweepGrid.combinations`, which checks each value once rather
        than each combination)."""
        names = swept_names(self.method)
        defaults = self.method.defaults()
        columns = [self.values.get(n, (getattr(defaults, n),)) for n in names]
        if self.method is SIZ_M:
            return SweepGrid(**dict(zip(names, columns, strict=True))).combinations()
        rows: list[tuple[typing.Any, ...]] = []
        errors: dict[tuple[str, typing.Any], ReplayError] = {}
        accepted: set[tuple[str, typing.Any]] = set()
        for combo in itertools.product(*columns):
            try:
                self.method.params(**dict(zip(names, combo, strict=True)))
            except ReplayError as err:
                for item in zip(names, combo, strict=True):
                    errors.setdefault(item, err)
                continue
            rows.append(combo)
            accepted.update(zip(names, combo, strict=True))
        unfit = [(item, err) for item, err in errors.items() if item not in accepted]
        if unfit:  # blame a value of the parameter the error is about, if there is one
            item, cause = next(((i, e) for i, e in unfit if i[0] in _option_names(e)), unfit[0])
            raise ReplayError(f"sweep: {item[0]} = {item[1]!r} fits no combination: "
                              f"{cause}", option=item[0]) from cause
        if not rows:
            raise ReplayError(f"sweep: no combination of the {self.method.name} values is valid")
        return pd.DataFrame(rows, columns=list(names))


def combination_count(grid: MethodGrid, replayed: int) -> str:
    """``1,653 combinations (57 with n_dec > n_m skipped)``: the ``replayed`` combinations
    of ``grid`` and, when fewer than it asks for (:attr:`MethodGrid.size`), how many were
    skipped and why (:meth:`MethodGrid.skipped_reason`)."""
    skipped = grid.size - replayed
    note = f" ({whole(skipped)} {grid.skipped_reason()} skipped)" if skipped else ""
    return count(replayed, "combination") + note


def _option_names(err: ReplayError) -> tuple[str, ...]:
    return (err.option,) if isinstance(err.option, str) else err.option or ()


def _base_kind(kind: object) -> object:
    args = [k for k in typing.get_args(kind) if k is not type(None)]
    return args[0] if args else kind


@numba.njit(cache=True)
def first_declarations(
    x: np.ndarray, y: np.ndarray, flow_east: np.ndarray, flow_north: np.ndarray,
    eps_m: np.ndarray, n_dec: np.ndarray, n_m: np.ndarray, n_ini: np.ndarray,
    upflow: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """For each combination ``c`` (parallel parameter arrays), the index of the first
    declaring LCDP (-1 if none) and the estimate there (NaN if none)."""
    m = len(eps_m)
    first = np.full(m, -1, dtype=np.int64)
    est = np.full((m, 2), np.nan)
    for c in range(m):
        for k in range(len(x)):
            out = siz_evaluate(x, y, k, flow_east[k], flow_north[k], eps_m[c], n_dec[c],
                               n_m[c], n_ini[c], upflow[c])
            if out[0]:
                first[c] = k
                est[c, 0] = out[2]
                est[c, 1] = out[3]
                break
    return first, est


def sweep(
    missions: Iterable[Mission], grid: "SweepGrid | MethodGrid", threshold: float | None = None
) -> pd.DataFrame:
    """One row per (mission, combination): ``mission``, ``method``, the swept parameters
    (:func:`swept_names`; for ``siz_m`` :data:`PARAM_COLUMNS`), ``threshold`` and
    :data:`RESULT_COLUMNS` (times in seconds since each mission's t0).

    ``threshold`` defaults to each mission's own.  More than :data:`MAX_ROWS` rows
    raise :class:`ReplayError` before the mission that would exceed them is replayed.
    """
    grid = grid.method_grid() if isinstance(grid, SweepGrid) else grid
    combos = grid.combinations()
    replay.announce_if_stale()
    frames = []
    for done, mission in enumerate(missions):
        if (done + 1) * len(combos) > MAX_ROWS:
            raise ReplayError(f"sweep: {len(combos)} combinations x {done + 1} missions is more "
                              f"than the limit of {MAX_ROWS} rows: sweep fewer missions or "
                              "fewer values at a time")
        check_streams(mission)
        if grid.method is SIZ_M:
            for lam, group in combos.groupby("lam_s", sort=False):
                frames.append(_sweep_siz(mission, group, float(lam), threshold))
        else:
            frames.append(_sweep_any(mission, grid.method, combos, threshold))
    if not frames:
        raise ReplayError("sweep: no mission given")
    rows = pd.concat(frames, ignore_index=True)
    rows.insert(1, "method", grid.method.name)
    return rows


def _sweep_siz(
    mission: Mission, combos: pd.DataFrame, lam_s: float, threshold: float | None
) -> pd.DataFrame:
    lcdps, _ = lcdp_columns(mission, lam_s, threshold)
    first, est = first_declarations(
        *lcdp_arrays(lcdps), combos["eps_m"].to_numpy(float), combos["n_dec"].to_numpy(np.int64),
        combos["n_m"].to_numpy(np.int64), combos["n_ini"].to_numpy(np.int64),
        (combos["estimate"] == "upflow").to_numpy(bool),
    )
    declared = first >= 0
    t_eval = np.append(lcdps["t_eval_s"], np.nan)  # first == -1 reads NaN
    n_seen = np.where(declared, first + 1, len(t_eval) - 1)
    return _rows(mission, combos, threshold, declared, t_eval[first], est, n_seen)


def _sweep_any(
    mission: Mission, method: Method, combos: pd.DataFrame, threshold: float | None
) -> pd.DataFrame:
    streams = Streams.of(mission, threshold)
    n = len(combos)
    declared = np.zeros(n, dtype=bool)
    t_s = np.full(n, np.nan)
    est = np.full((n, 2), np.nan)
    n_seen = np.zeros(n, dtype=np.int64)
    for i, values in enumerate(combos.to_dict("records")):
        params = method.params(**values)
        if hasattr(params, "threshold"):
            params = replace(params, threshold=streams.threshold)
        evaluations = method.replay(streams, params)
        first = evaluations.first
        n_seen[i] = len(evaluations) if first is None else first + 1
        if first is not None:
            columns = evaluations.columns
            declared[i] = True
            t_s[i] = float(columns["t_eval_s"][first])
            est[i] = (float(columns["est_x_m"][first]), float(columns["est_y_m"][first]))
    return _rows(mission, combos, threshold, declared, t_s, est, n_seen)


def _rows(mission: Mission, combos: pd.DataFrame, threshold: float | None,
          declared: np.ndarray, t_s: np.ndarray, est: np.ndarray,
          n_seen: np.ndarray) -> pd.DataFrame:
    source = mission.meta.source
    known, error = False, np.full(len(declared), np.nan)
    if source is not None and source.x_m is not None and source.y_m is not None:
        known, error = True, np.hypot(est[:, 0] - source.x_m, est[:, 1] - source.y_m)
    rows = combos.reset_index(drop=True).assign(
        threshold=mission.meta.chem.threshold if threshold is None else float(threshold),
        declared=declared, t_s=t_s, x_m=est[:, 0], y_m=est[:, 1], error_m=error,
        n_lcdps_seen=n_seen, truth_known=known,
    )
    rows.insert(0, "mission", mission.meta.mission_id)
    return rows


def summarize(rows: pd.DataFrame, radius_m: float = 10.0) -> pd.DataFrame:
    """Per combination of the swept parameters (and ``method``; every column but
    ``mission``, ``threshold`` and :data:`RESULT_COLUMNS`), over all missions (with each
    mission's own threshold unless one was given): ``missions``, ``declarations``,
    ``success_rate`` (declared within ``radius_m`` of the truth, over the missions whose
    truth is known; NaN when none is), ``mean_error_m`` and ``mean_t_s`` over
    declarations; best first."""
    if not (math.isfinite(radius_m) and radius_m > 0):
        raise ReplayError(f"radius must be a positive number of metres, got {radius_m!r}")
    keys = [c for c in rows.columns if c not in ("mission", "threshold", *RESULT_COLUMNS)]
    data = rows.assign(success=rows["declared"] & (rows["error_m"] <= radius_m))
    summary = data.groupby(keys, sort=False, dropna=False).agg(
        missions=("mission", "size"), declarations=("declared", "sum"),
        successes=("success", "sum"), known=("truth_known", "sum"),
        mean_error_m=("error_m", "mean"), mean_t_s=("t_s", "mean"),
    ).reset_index()
    rate = (summary["successes"] / summary["known"]).where(summary["known"] > 0)
    summary.insert(len(keys) + 2, "success_rate", rate)
    summary = summary.drop(columns=["successes", "known"])
    order = ["success_rate", "declarations", "mean_error_m", "mean_t_s"]
    return summary.sort_values(order, ascending=[False, False, True, True],
                               na_position="last", kind="stable").reset_index(drop=True)


def write_sweep(rows: pd.DataFrame, path: Path | str, force: bool = False) -> Path:
    """Write the sweep rows as Parquet atomically; an existing file needs ``force``."""
    path = Path(path)
    table = stamp_parquet(pa.Table.from_pandas(rows, preserve_index=False))
    with atomic_file(path, force=force, kind=PARQUET) as tmp:
        pq.write_table(table, tmp)
    return path
