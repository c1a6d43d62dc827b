"""The mission as CSV tables: one file per stream (``nav.csv``, ``flow.csv``, ``chem.csv``,
``behavior.csv``, and ``flow_profile.csv`` when the mission has it), the dataset's own
columns in its order, times as ISO 8601 UTC with nanosecond digits, a null as an
empty field, plus ``mission.meta.json`` (the dataset's ``mission.json``).

The folder carries cptlogs' manifest, so ``force`` replaces only a folder it wrote
(:data:`~cptlogs.export.rawlog.CSV_OUTPUT`).  Unlike
:func:`~cptlogs.export.rawlog.write_csv` (the default ingest layout), the column names
are the dataset's (``x_m``, ``east_mps``, ...), for spreadsheets and other tools.
"""

import json
from pathlib import Path
from typing import TYPE_CHECKING

import pandas as pd

from cptlogs.dataset.mission import Mission
from cptlogs.dataset.schema import PROFILE
from cptlogs.export.rawlog import CSV_OUTPUT
from cptlogs.export.replayed import declaration_for
from cptlogs.files.atomic import atomic_dir
from cptlogs.timefmt import iso_utc_array, series_ns

if TYPE_CHECKING:
    from cptlogs.replay.declare import Declaration

META_FILE = "mission.meta.json"
"""The dataset's metadata in the folder (not ``mission.json``: the folder is no dataset)."""


def csv_table(table: pd.DataFrame) -> pd.DataFrame:
    """``table`` with its ``time`` column as ISO 8601 text (every other column as it is)."""
    return table.assign(time=iso_utc_array(series_ns(table["time"])))


def write_tables(mission: Mission, folder: Path | str,
                 declaration: "Declaration | None" = None, force: bool = False) -> Path:
    """Write ``mission`` as a folder of CSV tables, atomically (see the module's docstring).

    ``declaration`` (by default the mission's default replay, when it has one) adds
    ``lcdps.csv``: its LCDPs with their evaluations, times in
    seconds since the mission's ``t0`` as in ``cptlogs declare -o``.
    """
    folder = Path(folder)
    declaration = declaration_for(mission, declaration)
    tables = {s: mission.table(s) for s in mission.streams}
    if mission.flow_profile is not None:
        tables[PROFILE] = mission.flow_profile
    with atomic_dir(folder, CSV_OUTPUT, force=force) as tmp:
        for name, table in tables.items():
            csv_table(table).to_csv(tmp / f"{name}.csv", index=False)
        if declaration is not None:
            declaration.lcdps.to_csv(tmp / "lcdps.csv", index=False)
        text = json.dumps(mission.meta.to_json(), indent=2, allow_nan=False)
        (tmp / META_FILE).write_text(text + "\n", encoding="utf-8")
    return folder
