"""CSV inputs: a folder in the default layout, or single CSV files named by a profile.

The default folder holds ``nav.csv``, ``adcp.csv``, ``fluorometer.csv`` and
optionally ``behavior.csv`` (first column ``time``: ISO 8601 UTC or Unix
seconds) and ``mission.toml`` (the ``[mission]`` keys at top level).
Files are parsed with Arrow's multi-threaded CSV reader.  Every row is one record and
takes nothing from another (reach 0), but each column's type is inferred from the whole
file: the reader's :class:`~cptlogs.ingest.source.RecordOrder` names every file's
columns with their types, which a part of the file read alone must infer alike.
"""

from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv

from cptlogs.errors import IngestError
from cptlogs.files.textfiles import read_toml
from cptlogs.ingest.extract import extract_stream
from cptlogs.ingest.profile import Profile, StreamSpec, mission_values
from cptlogs.ingest.source import InputData, Progress, RecordOrder, file_provenance

MISSION_FILE = "mission.toml"
TIME_COLUMN = "time"
"""The column of a row's time when the profile names none."""
ONE_BLOCK_BYTES = pacsv.ReadOptions().block_size
"""A CSV shorter than Arrow's block is parsed on one thread: it is one block, and
starting the thread pool costs more than parsing a few rows."""


class CsvReader:
    """The CSV reader (``format = "csv"``): a folder or one ``.csv`` file."""

    name = "csv"
    description = "CSV folder (nav.csv, adcp.csv, fluorometer.csv, behavior.csv) or CSV file"
    suffixes = (".csv",)

    def sniff(self, path: Path, head: bytes) -> bool:
        return path.is_dir()

    def read(self, path: Path, profile: Profile, progress: Progress | None) -> InputData:
        data = InputData(provenance=[])
        tables: dict[Path, pa.Table] = {}
        times: dict[Path, list[np.ndarray]] = {}
        for spec in profile.specs():
            file = spec_file(spec, path)
            if file is None:
                continue
            if file not in tables:
                tables[file] = read_csv(file)
                data.provenance.append(
                    file_provenance(file, self.name, True, tables[file].num_rows))
                if progress is not None:
                    progress(file.stat().st_size)
            data.streams[spec.stream] = extract_stream(
                spec, tables[file], str(file), default_time=TIME_COLUMN)
            times.setdefault(file, []).append(data.streams[spec.stream]["time_ns"].to_numpy())
        if path.is_dir() and (path / MISSION_FILE).is_file():
            data.metadata = read_mission_toml(path / MISSION_FILE)
        if not data.streams:
            expected = [s.file_name() for s in profile.specs()]
            raise IngestError(f"{path}: no CSV file of the layout found (looked for {expected}); "
                              "name the files in a profile ([nav] file = ...)")
        data.order = rows_order(tables, times)
        return data


def rows_order(tables: dict[Path, pa.Table], times: dict[Path, list[np.ndarray]]
               ) -> RecordOrder | None:
    """How the rows lie in each file read (``times``: each stream's row times, in file
    order), its columns and their inferred types as its sources; None when a file has
    no row."""
    files = []
    for file, table in tables.items():
        stamps = times[file]
        if not all(len(t) for t in stamps):
            return None
        sources = tuple((file.name, f"{name}:{kind}")
                        for name, kind in zip(table.column_names, table.schema.types,
                                              strict=True))
        files.append((file.name, RecordOrder(
            first_ns=min(int(t[0]) for t in stamps), last_ns=max(int(t.max()) for t in stamps),
            ordered=all(bool(np.all(np.diff(t) >= 0)) for t in stamps), reach_ns=0,
            local=True, sources=sources)))
    if not files:
        return None
    parts = [order for _, order in files]
    return RecordOrder(first_ns=min(o.first_ns for o in parts),
                       last_ns=max(o.last_ns for o in parts),
                       ordered=all(o.ordered for o in parts), reach_ns=0, local=True,
                       sources=tuple(s for o in parts for s in o.sources), files=tuple(files))


def spec_file(spec: StreamSpec, path: Path) -> Path | None:
    """The CSV file of ``spec`` in input ``path`` (a folder or a file), or None.

    A folder contributes the file of that name inside it (or the profile's
    path when it points into the folder); a file input is used by the spec
    whose ``file`` is that file or has its name.
    """
    wanted = Path(spec.file_name())
    if path.is_dir():
        for candidate in (wanted, path / wanted.name):
            if candidate.is_file() and candidate.parent.samefile(path):
                return candidate
        return None
    if (wanted.is_file() and wanted.samefile(path)) or wanted.name == path.name:
        return path
    return None


def read_csv(file: Path, text: bytes | None = None, columns: list[str] | None = None
             ) -> pa.Table:
    """Parse one CSV file (``text``: these bytes of it instead, its header first;
    ``columns``: only these); IngestError naming the file when it is malformed or not
    UTF-8, or lacks one of ``columns``."""
    try:
        size = file.stat().st_size if text is None else len(text)
        table = pacsv.read_csv(file if text is None else pa.BufferReader(text),
                               read_options=pacsv.ReadOptions(
                                   use_threads=size >= ONE_BLOCK_BYTES),
                               convert_options=pacsv.ConvertOptions(
                                   include_columns=columns or []))
        names = table.column_names
    except OSError as err:
        raise IngestError(f"cannot read {file}: {err}") from err
    except pa.ArrowInvalid as err:
        raise IngestError(f"{file}: malformed CSV: {err}") from err
    except UnicodeDecodeError as err:
        raise IngestError(f"{file}: the header is not UTF-8 text ({err.reason}); "
                          "save the file as UTF-8") from err
    for name, kind in zip(names, table.schema.types, strict=True):
        if pa.types.is_binary(kind) or pa.types.is_large_binary(kind):
            raise IngestError(f"{file}: column {name!r} is not UTF-8 text in data row "
                              f"{_first_not_utf8(table.column(name)) + 1}; save the file as UTF-8")
    return table


def _first_not_utf8(column: pa.ChunkedArray) -> int:
    """The row of the first value in ``column`` that does not decode as UTF-8."""
    for row, value in enumerate(column.to_pylist()):
        if value is not None and not _is_utf8(value):
            return row
    return 0


def _is_utf8(value: bytes) -> bool:
    try:
        value.decode("utf-8")
    except UnicodeDecodeError:
        return False
    return True


def read_mission_toml(file: Path) -> dict[str, object]:
    """The ``[mission]`` keys of a CSV folder's ``mission.toml``."""
    return dict(mission_values(read_toml(file, "mission metadata", IngestError), str(file),
                               IngestError))
