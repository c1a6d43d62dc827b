"""Reading the Parquet tables the figures draw: sweeps, campaigns, simulator snapshots."""

from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from cptlogs.report.errors import ReportError


def require_columns(table: pd.DataFrame, columns: tuple[str, ...], what: str,
                    where: str) -> None:
    """:class:`ReportError` naming ``where`` unless ``table`` has every one of ``columns``."""
    missing = [c for c in columns if c not in table.columns]
    if missing:
        raise ReportError(f"{where}: not {what}: it lacks the columns {missing}")


def read_table(path: Path | str, columns: tuple[str, ...], what: str,
               min_rows: int = 0) -> pd.DataFrame:
    """The Parquet file ``path`` as a DataFrame that must hold ``columns`` (``what`` it is
    names it in errors) and at least ``min_rows`` rows."""
    try:
        table = pq.read_table(path).to_pandas()
    except (OSError, pa.ArrowException) as err:
        raise ReportError(f"{path}: cannot read Parquet: {err}") from err
    require_columns(table, columns, what, str(path))
    if len(table) < min_rows:
        raise ReportError(f"{path}: not {what}: it has no rows")
    return table
