"""The mission dataset in Python: open, build, query and write a mission directory."""

import json
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from cptlogs import __version__
from cptlogs.angles import flow_direction_speed
from cptlogs.dataset.checks import check_mission
from cptlogs.dataset.meta import (
    ChemInfo,
    IngestRecord,
    MissionMeta,
    OriginLike,
    Provenance,
    Source,
    StreamInfo,
    as_origin,
)
from cptlogs.dataset.schema import (
    FORMAT,
    PROFILE,
    READABLE_FORMATS,
    STREAMS,
    arrow_schema,
    column_array,
    columns,
    table_file,
)
from cptlogs.errors import DatasetError
from cptlogs.files.atomic import atomic_dir, recover
from cptlogs.files.outputs import DirOutput
from cptlogs.files.textfiles import loads
from cptlogs.timefmt import NS_PER_S, is_utc_ns, series_ns

if TYPE_CHECKING:
    import pandas as pd

META_FILE = "mission.json"
SHOWN_PROBLEMS = 3
"""How many content problems an open error names (``validate`` lists them all)."""


def _is_mission(path: Path) -> bool:
    """Whether ``path`` holds a ``mission.json`` of this format (its marker as an output)."""
    try:
        doc = loads((path / META_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(doc, dict) and doc.get("format") in READABLE_FORMATS


def _legacy_entries(path: Path) -> set[str]:
    """What a mission written before output manifests may hold: its metadata and tables."""
    return {META_FILE, *(table_file(s) for s in STREAMS)}


MISSION_OUTPUT = DirOutput("a mission dataset", _is_mission, _legacy_entries)
"""A mission directory as an output: what ``force`` may replace (see ``cptlogs.files.outputs``)."""


class _Table:
    """A table field of :class:`Mission`: the DataFrame assigned (or ``None``), or the
    checked Arrow table :meth:`Mission.open` read, turned into a DataFrame (and kept) on
    first access.  A replay reads columns (:meth:`Mission.column`) and never builds one,
    so it loads no pandas."""

    def __set_name__(self, owner: type, name: str) -> None:
        self.slot = f"_{name}"

    def __get__(self, mission: "Mission | None", owner: type | None = None) -> Any:
        if mission is None:
            return None  # the field's default
        table = mission.__dict__[self.slot]
        if isinstance(table, pa.Table):
            table = mission.__dict__[self.slot] = table.to_pandas()
        return table

    def __set__(self, mission: "Mission", table: Any) -> None:
        mission.__dict__[self.slot] = table


@dataclass(repr=False)
class Mission:
    """A mission: its metadata and one DataFrame per stream (``None`` when absent).

    Tables have exactly the columns of ``docs/dataset.md``, sorted by ``time``
    (``datetime64[ns, UTC]``); nulls read as NaN in float columns.
    ``flow_profile`` is the optional per-cell ADCP table (``None`` when absent).
    An opened mission builds each DataFrame when it is first used; :meth:`column` and
    :meth:`arrow` read a table without building it.
    """

    meta: MissionMeta
    nav: "pd.DataFrame | None" = _Table()
    flow: "pd.DataFrame | None" = _Table()
    chem: "pd.DataFrame | None" = _Table()
    behavior: "pd.DataFrame | None" = _Table()
    flow_profile: "pd.DataFrame | None" = _Table()
    path: Path | None = field(default=None, compare=False)

    def __repr__(self) -> str:
        from cptlogs.dataset.summary import mission_repr

        return mission_repr(self)

    def _repr_html_(self) -> str:
        from cptlogs.dataset.summary import mission_html

        return mission_html(self)

    @classmethod
    def open(cls, path: Path | str, check: bool = True) -> "Mission":
        """Read a mission directory; raises :class:`DatasetError` if it is not a valid dataset.

        With ``check`` (the default) the content rules of ``dataset.checks`` are
        applied too and any problem is an error; ``check=False`` reads whatever
        is structurally readable (for ``validate``, which lists the problems).
        """
        path = Path(path)
        recover(path)
        meta_path = path / META_FILE
        if not meta_path.is_file():
            raise DatasetError(
                f"{path}: not a mission dataset (no {META_FILE}); see docs/dataset.md"
            )
        try:
            doc = loads(meta_path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as err:
            raise DatasetError(f"{meta_path}: cannot read JSON: {err}") from err
        try:
            meta = MissionMeta.from_json(doc)
        except DatasetError as err:
            raise DatasetError(f"{path}: {err}", option=err.option) from err
        unknown = set(meta.streams) - set(STREAMS)
        if unknown:
            raise DatasetError(f"{meta_path}: unknown streams {sorted(unknown)}")
        version = doc["format"]
        tables = {name: read_table(path, name, version) for name in meta.streams}
        if (path / table_file(PROFILE)).is_file():
            tables[PROFILE] = read_table(path, PROFILE, version)
        mission = cls(meta=meta, path=path, **tables)
        if check:
            problems = check_mission(mission)
            if problems:
                raise DatasetError(f"{path} is not a valid dataset: {summary_line(problems)}")
        return mission

    @classmethod
    def build(
        cls,
        mission_id: str,
        *,
        nav: "pd.DataFrame | None" = None,
        flow: "pd.DataFrame | None" = None,
        chem: "pd.DataFrame | None" = None,
        behavior: "pd.DataFrame | None" = None,
        flow_profile: "pd.DataFrame | None" = None,
        origin: OriginLike | None = None,
        chem_info: ChemInfo | None = None,
        source: Source | None = None,
        provenance: tuple[Provenance, ...] = (),
        attributes: dict[str, Any] | None = None,
        ingest: IngestRecord | None = None,
    ) -> "Mission":
        """A mission from stream tables; fills absent optional columns and derives the metadata.

        Each table needs ``time`` and its required columns (see ``dataset.schema``).
        ``t0`` is the earliest sample of any stream (``flow_profile`` is not one).
        ``origin``: an :class:`~cptlogs.dataset.meta.Origin`, ``(lat, lon)`` degrees or
        ``"LAT,LON"``.
        """
        given = {"nav": nav, "flow": flow, "chem": chem, "behavior": behavior}
        tables = {k: normalise_table(k, v) for k, v in given.items() if v is not None}
        if not tables:
            raise DatasetError(f"mission {mission_id!r}: no stream at all")
        starts = [int(series_ns(t["time"]).min()) for t in tables.values() if len(t)]
        if not starts:
            raise DatasetError(f"mission {mission_id!r}: every stream is empty")
        meta = MissionMeta(
            mission_id=mission_id,
            t0_ns=min(starts),
            origin=as_origin(origin),
            chem=chem_info or ChemInfo(),
            source=source,
            streams={name: StreamInfo.of(series_ns(t["time"])) for name, t in tables.items()},
            provenance=tuple(provenance),
            created_by=f"cptlogs {__version__}",
            attributes=dict(attributes or {}),
            ingest=ingest,
        )
        profile = None if flow_profile is None else normalise_table(PROFILE, flow_profile)
        return cls(meta=meta, flow_profile=profile, **tables)

    def with_meta(self, **changes: Any) -> "Mission":
        """A copy whose metadata has the given fields replaced."""
        return replace(self, meta=replace(self.meta, **changes))

    def write(self, path: Path | str, force: bool = False, checked: bool = False) -> Path:
        """Write the dataset atomically; an existing ``path`` is replaced only with ``force``,
        and only if it is a mission dataset cptlogs wrote (:data:`MISSION_OUTPUT`).

        ``checked``: the caller has just found no problem with ``check_mission``.
        """
        path = Path(path)
        with atomic_dir(path, MISSION_OUTPUT, force=force) as tmp:
            self.write_files(tmp, checked)
        return path

    def write_files(self, folder: Path, checked: bool = False) -> None:
        """Write the tables and ``mission.json`` into the existing directory ``folder``
        (not atomic: for a producer filling the temporary directory of ``atomic_dir``).

        A mission that would not validate is a :class:`DatasetError`, nothing written
        (the check is skipped when the caller says it has just ``checked``).
        """
        problems = [] if checked else check_mission(self)
        if problems:
            raise DatasetError(f"mission {self.meta.mission_id!r} would not validate: "
                               f"{summary_line(problems)}")
        tables = {name: self.table_or_none(name) for name in STREAMS}
        for name, table in {**tables, PROFILE: self.flow_profile}.items():
            if table is not None:
                pq.write_table(to_arrow(name, table, self.meta.chem.units),
                               folder / table_file(name),
                               compression="zstd", use_dictionary=["mode"],
                               write_page_checksum=True)
        text = json.dumps(self.meta.to_json(), indent=2, allow_nan=False)
        (folder / META_FILE).write_text(text + "\n", encoding="utf-8")

    def table_or_none(self, stream: str) -> "pd.DataFrame | None":
        """The table of ``stream`` or ``None`` when the mission has none."""
        if stream not in STREAMS:
            raise ValueError(f"unknown stream {stream!r}")
        return getattr(self, stream)

    def table(self, stream: str) -> "pd.DataFrame":
        """The table of ``stream``; raises :class:`DatasetError` when the mission has none."""
        table = self.table_or_none(stream)
        if table is None:
            raise DatasetError(f"mission {self.meta.mission_id!r} has no {stream} stream")
        return table

    def _stored(self, table: str) -> "pa.Table | pd.DataFrame | None":
        """What the field of ``table`` (a stream or ``flow_profile``) holds, unconverted."""
        if table not in (*STREAMS, PROFILE):
            raise ValueError(f"unknown stream {table!r}")
        return self.__dict__[f"_{table}"]

    def arrow(self, table: str) -> pa.Table | None:
        """The table of ``table`` (a stream or ``flow_profile``) in the Arrow form of its
        file (``dataset.schema``): as read, or made of its DataFrame; ``None`` when absent."""
        stored = self._stored(table)
        if stored is None or isinstance(stored, pa.Table):
            return stored
        return to_arrow(table, stored, self.meta.chem.units)

    def column(self, stream: str, name: str) -> np.ndarray:
        """One column of the table of ``stream`` as a NumPy array (:class:`DatasetError`
        when the mission has no such stream): ``time`` as int64 ns since the epoch, float
        columns as float64 (nulls NaN)."""
        stored = self._stored(stream)
        if stored is None:
            raise DatasetError(f"mission {self.meta.mission_id!r} has no {stream} stream")
        if isinstance(stored, pa.Table):
            return column_array(stored, name)
        return series_ns(stored["time"]) if name == "time" else stored[name].to_numpy()

    @property
    def streams(self) -> tuple[str, ...]:
        """Names of the streams present, in the documented order."""
        return tuple(s for s in STREAMS if self._stored(s) is not None)

    def t_s(self, stream: str) -> np.ndarray:
        """Sample times of ``stream`` in seconds since the mission's ``t0``."""
        return cast(np.ndarray, (self.column(stream, "time") - self.meta.t0_ns) / NS_PER_S)

    def position_at(self, t_s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Vehicle x, y (m) at times ``t_s`` (s since t0), linear in x and y.

        Outside the nav span the first or last fix is held.
        """
        return self._interp(t_s, "nav", "x_m", "y_m")

    def flow_at(self, t_s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Water velocity east, north (m/s) at times ``t_s``, linear in each component.

        Outside the flow span the first or last sample is held.
        """
        return self._interp(t_s, "flow", "east_mps", "north_mps")

    def _interp(self, t: Any, stream: str, *names: str) -> tuple[np.ndarray, np.ndarray]:
        ts = self.t_s(stream)
        if len(ts) == 0:
            raise DatasetError("cannot interpolate an empty stream")
        t = np.asarray(t, dtype=float)
        first, second = (np.interp(t, ts, np.asarray(self.column(stream, name), dtype=float))
                         for name in names)
        return first, second

    def flow_polar(self) -> "pd.DataFrame":
        """The flow as ``time``, ``direction_deg`` (toward, clockwise from north), ``speed_mps``."""
        import pandas as pd

        flow = self.table("flow")
        direction, speed = flow_direction_speed(flow["east_mps"], flow["north_mps"])
        return pd.DataFrame({"time": flow["time"], "direction_deg": direction, "speed_mps": speed})


def summary_line(problems: list[str]) -> str:
    """The first problems of a dataset on one line, pointing to ``validate`` for the rest."""
    shown = "; ".join(problems[:SHOWN_PROBLEMS])
    more = len(problems) - SHOWN_PROBLEMS
    rest = f"; and {more} more" if more > 0 else ""
    return f"{shown}{rest} (run `validate` for the list)"


def normalise_table(stream: str, df: "pd.DataFrame") -> "pd.DataFrame":
    """``df`` with exactly the stream's columns and types, sorted by time, index reset."""
    import pandas as pd

    specs = columns(stream)
    missing = [c.name for c in specs if not c.nullable and c.name not in df.columns]
    if missing:
        raise DatasetError(f"{stream} table lacks required columns {missing}")
    unknown = sorted(set(df.columns) - {c.name for c in specs})
    if unknown:
        raise DatasetError(f"{stream} table has unknown columns {unknown}")
    out = {spec.name: _column(spec, df) for spec in specs}
    table = pd.DataFrame(out, index=pd.RangeIndex(len(df)))
    ns = np.asarray(out["time"].asi8)
    if len(ns) and (ns[0] == np.iinfo(np.int64).min or np.any(np.diff(ns) < 0)):
        table = table.sort_values("time", kind="stable").reset_index(drop=True)
    return table


def _column(spec: Any, df: "pd.DataFrame") -> Any:
    """One column of :func:`normalise_table` as an array of the column's type (``df``'s
    own values when they have it already; NaN or null when an optional one is absent)."""
    import pandas as pd

    if spec.name == "time":
        times = df["time"] if is_utc_ns(df["time"]) else pd.to_datetime(
            df["time"], utc=True).dt.as_unit("ns")
        return times.array
    if spec.type == pa.string() and spec.nullable:
        values = df[spec.name] if spec.name in df.columns else None
        return pd.Series(values, index=df.index, dtype="str").array
    if spec.type == pa.string():
        return df[spec.name].astype("str").array
    if not spec.nullable and not pa.types.is_floating(spec.type):
        return df[spec.name].to_numpy().astype(spec.type.to_pandas_dtype())
    if spec.name in df.columns and df[spec.name].dtype == np.float64:
        return df[spec.name].to_numpy()
    values = df[spec.name] if spec.name in df.columns else np.nan
    return pd.Series(values, index=df.index, dtype="float64").to_numpy()


def to_arrow(stream: str, df: "pd.DataFrame", chem_units: str | None = None) -> pa.Table:
    """The Arrow table of a normalised stream DataFrame, with the documented schema
    (field metadata: units, CF names; ``chem_units`` is the chem value's unit)."""
    schema = arrow_schema(stream, chem_units)
    arrays = [pa.array(_plain(df[f.name]), type=f.type, from_pandas=True) for f in schema]
    return pa.Table.from_arrays(arrays, schema=schema)


def _plain(column: "pd.Series") -> Any:
    """A float64 column's NumPy values (what Arrow reads fastest, NaN null alike), else
    the column itself."""
    return column.to_numpy() if column.dtype == np.float64 else column


def read_table(path: Path, stream: str, format_version: str = FORMAT) -> pa.Table:
    """Read and check one stream's (or ``flow_profile``'s) Parquet table of the mission at
    ``path``: every page checksum, every text valid UTF-8, the columns and types of its
    ``format_version``; a column that version lacks is added as nulls.  The one reader
    of a mission's tables (:meth:`Mission.open`); read as one file, not through
    ``pyarrow.dataset`` (which loads pandas)."""
    file = path / table_file(stream)
    try:  # a damaged file: a failed page checksum, bytes that are not UTF-8 text, ...
        with pq.ParquetFile(file, page_checksum_verification=True) as parquet:
            table = parquet.read()
        table.validate(full=True)
        names = table.schema.names
    except (OSError, pa.ArrowException, UnicodeDecodeError) as err:
        raise DatasetError(f"{file}: cannot read the {stream} table: {err}") from err
    expected = arrow_schema(stream, format_version=format_version)
    if not table.schema.equals(expected, check_metadata=False):
        raise DatasetError(
            f"{file}: columns {names} with types "
            f"{[str(t) for t in table.schema.types]} do not match the format: "
            f"expected {expected.names} with types {[str(t) for t in expected.types]}"
        )
    current = arrow_schema(stream)
    for index, column in enumerate(current):
        if column.name not in names:
            table = table.add_column(index, column, pa.nulls(table.num_rows, column.type))
    return table
