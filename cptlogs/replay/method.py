"""The declarer interface: what one source-declaration method provides (``docs/declarers.md``).

A method is one module under ``cptlogs/replay/`` holding a :class:`Method`: its name, a
frozen parameter dataclass (defaults and units; ``lam_s`` and ``threshold`` among its
fields when it uses them), an offline ``replay`` from :class:`Streams` to
:class:`Evaluations`, and, to fly on the simulated vehicle, a numba ``step`` over an
:class:`OnlineState` dispatched by :attr:`Method.online_id` in ``cptlogs.replay.dispatch``.
"""

import functools
import math
import types
import typing
from collections.abc import Callable, Mapping
from dataclasses import MISSING, dataclass, fields
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from cptlogs.dataset import Mission
from cptlogs.errors import ReplayError
from cptlogs.replay.lcdp import check_streams
from cptlogs.timefmt import NS_PER_S

if TYPE_CHECKING:
    import pandas as pd

COMMON_COLUMNS = ("t_eval_s", "declared", "est_x_m", "est_y_m")
"""The columns every evaluation table starts with: evaluation time (s since t0), whether
this evaluation declares, and the estimate there (m east, north; NaN when none)."""


@dataclass(frozen=True, eq=False)
class Streams:
    """A mission's arrays as every method's replay consumes them, for one threshold.

    Per chem sample, in time order: ``t_ns`` (int64 ns since the mission's ``t0``, exact
    for the gap rules), ``value`` (float64), ``hit`` (``value > threshold``), the nav
    position ``x_m``, ``y_m`` and the flow ``east_mps``, ``north_mps`` (m/s, toward)
    interpolated at the sample (linear, first/last held; computed on first use).
    ``t_end_ns``: the last chem sample.  :meth:`position_at` and :meth:`flow_at`
    interpolate at other times; ``mission`` is the source (for the LCDP table's warnings).
    """

    mission: Mission
    threshold: float
    t_ns: np.ndarray
    value: np.ndarray
    hit: np.ndarray

    @classmethod
    def of(cls, mission: Mission, threshold: float | None = None) -> "Streams":
        """The arrays of ``mission`` (needs chem, nav and flow: :class:`ReplayError`);
        ``threshold`` defaults to the mission's own."""
        check_streams(mission)
        threshold = mission.meta.chem.threshold if threshold is None else float(threshold)
        if not math.isfinite(threshold):
            raise ReplayError(f"threshold must be a finite number, got {threshold!r}")
        t_ns = np.ascontiguousarray(mission.column("chem", "time") - mission.meta.t0_ns,
                                    dtype=np.int64)
        if len(t_ns) == 0:
            raise ReplayError(f"mission {mission.meta.mission_id!r}: the chem stream is empty")
        value = np.ascontiguousarray(mission.column("chem", "value"), dtype=float)
        return cls(mission, threshold, t_ns, value, value > threshold)

    @functools.cached_property
    def _position(self) -> tuple[np.ndarray, np.ndarray]:
        x, y = self.position_at(self.t_ns / NS_PER_S)
        return np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(y, dtype=float)

    @functools.cached_property
    def _flow(self) -> tuple[np.ndarray, np.ndarray]:
        east, north = self.flow_at(self.t_ns / NS_PER_S)
        return np.ascontiguousarray(east, dtype=float), np.ascontiguousarray(north, dtype=float)

    @property
    def x_m(self) -> np.ndarray:
        """Nav x (m east) at each chem sample."""
        return self._position[0]

    @property
    def y_m(self) -> np.ndarray:
        """Nav y (m north) at each chem sample."""
        return self._position[1]

    @property
    def east_mps(self) -> np.ndarray:
        """Flow east (m/s) at each chem sample."""
        return self._flow[0]

    @property
    def north_mps(self) -> np.ndarray:
        """Flow north (m/s) at each chem sample."""
        return self._flow[1]

    @property
    def mission_id(self) -> str:
        """The mission's id."""
        return self.mission.meta.mission_id

    @property
    def t_end_ns(self) -> int:
        """The last chem sample (ns since t0)."""
        return int(self.t_ns[-1])

    @property
    def n_hits(self) -> int:
        """Number of hit samples."""
        return int(np.count_nonzero(self.hit))

    def position_at(self, t_s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Nav x, y (m) at ``t_s`` (s since t0), as :meth:`Mission.position_at`."""
        return self.mission.position_at(t_s)

    def flow_at(self, t_s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Flow east, north (m/s) at ``t_s`` (s since t0), as :meth:`Mission.flow_at`."""
        return self.mission.flow_at(t_s)


@dataclass(frozen=True, eq=False)
class Evaluations:
    """What a method's replay returns: one row per evaluation, in time order, with at
    least the :data:`COMMON_COLUMNS` and the method's own :attr:`Method.columns`.

    ``columns``: each column's values in row order (a NumPy array, or a list); the
    first row with ``declared`` True is the declaration.  :attr:`table` is the same as a
    DataFrame, built on first use (a replay that reports its declaration alone loads no
    pandas).
    """

    columns: Mapping[str, Any]

    def __post_init__(self) -> None:
        missing = [c for c in COMMON_COLUMNS if c not in self.columns]
        if missing:
            raise ValueError(f"an evaluation table lacks the columns {missing}")

    def __len__(self) -> int:
        """The number of evaluations."""
        return len(self.columns["t_eval_s"])

    @functools.cached_property
    def table(self) -> "pd.DataFrame":
        """The evaluations as a DataFrame (columns in the order given)."""
        import pandas as pd

        return pd.DataFrame(dict(self.columns))

    @property
    def first(self) -> int | None:
        """Index of the first declaring evaluation, ``None`` when none declares."""
        declared = np.asarray(self.columns["declared"], dtype=bool)
        return int(np.argmax(declared)) if declared.any() else None


class OnlineState(NamedTuple):
    """A method's online state, one record type for all methods (so one compiled kernel
    dispatches them by id).  ``n``: int64 counters, ``n[0]`` the rows of ``rows`` used,
    ``n[1]`` 1 once declared, the rest the method's; ``f``: float64 scalars, the
    method's; ``rows``: the evaluations, columns :data:`COMMON_COLUMNS` then the method's
    (``declared`` as 0/1); ``grid`` and ``history``: 2-D float64 work arrays the method
    sizes and uses as it likes (``(0, 0)`` when unused)."""

    n: np.ndarray
    f: np.ndarray
    rows: np.ndarray
    grid: np.ndarray
    history: np.ndarray


def online_state(n_ints: int, n_floats: int, n_rows: int, n_columns: int,
                 grid: tuple[int, int] = (0, 0), history: tuple[int, int] = (0, 0)) -> OnlineState:
    """A zeroed :class:`OnlineState`; ``n_columns`` counts :data:`COMMON_COLUMNS` too."""
    return OnlineState(np.zeros(max(n_ints, 2), dtype=np.int64), np.zeros(max(n_floats, 1)),
                       np.full((n_rows, n_columns), np.nan), np.zeros(grid), np.zeros(history))


@dataclass(frozen=True)
class Method:
    """One source-declaration method.

    ``name``: the ``--method`` name; ``params``: its frozen parameter
    dataclass (every field has a default; units in the names; a ``threshold`` field of
    ``None`` means the mission's own); ``summary``: one line for help texts;
    ``replay(streams, params) -> Evaluations``: the offline replay; ``columns``: its
    table's columns besides :data:`COMMON_COLUMNS`.  Online: ``online_columns``, the
    columns of :attr:`OnlineState.rows` after :data:`COMMON_COLUMNS`; ``online_kernel``: the
    module whose ``online_step`` is the method's compiled step (empty for an offline-only
    method; its branch in ``cptlogs.replay.dispatch`` is generated from the registry),
    ``online_init(params, n_samples, dt_ns) -> OnlineState`` and ``online_vector(params)
    -> float64 array`` (the ``q`` of the step); ``every_sample``: the online step reads
    position and flow at every sample (a simulator logs nav and flow at every step so
    the offline replay sees the same values), else only at the evaluations.
    ``per_lcdp``: one evaluation per LCDP (the result then also counts LCDPs).
    """

    name: str
    params: type
    summary: str
    replay: Callable[[Streams, Any], Evaluations]
    columns: tuple[str, ...]
    online_columns: tuple[str, ...] = ()
    online_kernel: str = ""
    online_init: Callable[[Any, int, int], OnlineState] | None = None
    online_vector: Callable[[Any], np.ndarray] | None = None
    every_sample: bool = False
    per_lcdp: bool = False

    def online_evaluations(self, state: OnlineState) -> Evaluations:
        """The online evaluations recorded in ``state`` (``declared`` as bool)."""
        rows = state.rows[:int(state.n[0])]
        names = COMMON_COLUMNS + self.online_columns
        return Evaluations({name: rows[:, i].astype(bool if name == "declared" else float)
                            for i, name in enumerate(names)})

    def online_table(self, state: OnlineState) -> "pd.DataFrame":
        """The online evaluations recorded in ``state`` as a DataFrame (``declared`` as
        bool)."""
        return self.online_evaluations(state).table

    @property
    def online(self) -> bool:
        """Whether the method can fly on the simulated vehicle."""
        return bool(self.online_kernel)

    @property
    def online_id(self) -> int:
        """The method's branch in ``cptlogs.replay.dispatch.online_step`` (-1: none), from
        the registry (:func:`cptlogs.replay.methods.online_ids`)."""
        from cptlogs.replay.methods import online_ids

        return online_ids().get(self.name, -1)

    def defaults(self) -> Any:
        """The default parameters."""
        return self.params()

    def make_params(self, values: Mapping[str, Any], base: Any = None) -> Any:
        """Parameters from ``values`` (JSON-like or text, by field name) over ``base``
        (default :meth:`defaults`); unknown names and bad values raise :class:`ReplayError`."""
        known = {f.name: f for f in fields(self.params)}
        unknown = sorted(set(values) - set(known))
        if unknown:
            raise ReplayError(f"method {self.name}: unknown parameter(s) {', '.join(unknown)}; "
                              f"its parameters are {', '.join(known)}", option=tuple(unknown))
        base = self.defaults() if base is None else base
        current = {name: getattr(base, name) for name in known}
        hints = typing.get_type_hints(self.params)
        for name, value in values.items():
            current[name] = convert_value(f"{self.name} parameter {name}", value, hints[name],
                                          option=name)
        try:
            return self.params(**current)
        except (TypeError, ValueError) as err:
            raise ReplayError(f"method {self.name}: {err}") from err

    def params_json(self, params: Any) -> dict[str, Any]:
        """``params`` as a JSON object, field by field."""
        return {f.name: getattr(params, f.name) for f in fields(params)}

    def field_defaults(self) -> dict[str, Any]:
        """Each parameter's default value, by name."""
        return {f.name: (f.default if f.default_factory is MISSING else f.default_factory())
                for f in fields(self.params)}


def convert_value(what: str, value: Any, kind: Any, option: str | None = None) -> Any:
    """``value`` (text from the command line, or a JSON value) as the field type ``kind``
    (``float``, ``int``, ``bool``, ``str`` or one of them ``| None``); :class:`ReplayError`
    naming ``what`` (its ``option``: the parameter ``option``) when it is not one."""
    options = typing.get_args(kind) if isinstance(kind, types.UnionType) else (kind,)
    if value is None or (isinstance(value, str) and value.strip().lower() in ("none", "null")):
        if type(None) in options:
            return None
        raise ReplayError(f"{what} cannot be none", option=option)
    kind = next(k for k in options if k is not type(None))
    if isinstance(value, str):
        return _from_text(what, value.strip(), kind, option)
    if kind is float and isinstance(value, int | float) and not isinstance(value, bool):
        return float(value)
    if kind is int and isinstance(value, int) and not isinstance(value, bool):
        return value
    if kind is int and isinstance(value, float) and value.is_integer():
        return int(value)
    if isinstance(value, kind) and (kind is bool or not isinstance(value, bool)):
        return value
    raise ReplayError(f"{what} must be {_kind_name(kind)}, got {value!r}", option=option)


def _from_text(what: str, text: str, kind: type, option: str | None) -> Any:
    if kind is str:
        return text
    if kind is bool:
        if text.lower() in ("true", "yes", "1"):
            return True
        if text.lower() in ("false", "no", "0"):
            return False
        raise ReplayError(f"{what} must be true or false, got {text!r}", option=option)
    try:
        return kind(text)
    except ValueError as err:
        raise ReplayError(f"{what} must be {_kind_name(kind)}, got {text!r}",
                          option=option) from err


def _kind_name(kind: type) -> str:
    return {float: "a number", int: "a whole number", bool: "true or false",
            str: "a text"}.get(kind, kind.__name__)
