"""CSV export: one file per stream with the dataset's columns, ISO 8601 times; read back
by pandas, every value is the dataset's."""

import json
import re

import numpy as np
import pandas as pd
import pytest

from cptlogs.errors import OutputError
from cptlogs.export import export
from cptlogs.export.tables import META_FILE, write_tables
from cptlogs.files.outputs import MANIFEST, read_manifest
from tests.conftest import small_mission
from tests.cptlogs.export.kit import ALL


@pytest.mark.parametrize("name", ALL)
def test_every_table_reads_back_as_the_dataset(missions, declarations, tmp_path, name):
    m = missions[name]
    folder = export(m, "csv", tmp_path / "csv", declaration=declarations[name])
    tables = {s: m.table(s) for s in m.streams}
    if m.flow_profile is not None:
        tables["flow_profile"] = m.flow_profile
    expected = {f"{t}.csv" for t in tables} | {META_FILE, "lcdps.csv"}
    assert read_manifest(folder) == expected
    for table, df in tables.items():
        back = pd.read_csv(folder / f"{table}.csv", keep_default_na=False, na_values=[""])
        assert list(back.columns) == list(df.columns)
        text = (folder / f"{table}.csv").read_text().splitlines()[1]
        assert re.match(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{9}Z,", text), text
        assert (pd.to_datetime(back["time"], utc=True) == df["time"]).all()
        for column in df.columns[1:]:
            np.testing.assert_array_equal(_plain(back[column]), _plain(df[column]))
    lcdps = pd.read_csv(folder / "lcdps.csv")
    np.testing.assert_array_equal(lcdps["t_last_s"], declarations[name].lcdps["t_last_s"])
    assert json.loads((folder / META_FILE).read_text())["mission_id"] == m.meta.mission_id


def _plain(column: pd.Series) -> np.ndarray:
    """The values, numbers as they are and every missing text as None (a text column
    with no value reads back from CSV as floats)."""
    if column.dtype != object and not column.isna().all():
        return column.to_numpy()
    return np.array([None if pd.isna(v) else v for v in column], dtype=object)


def test_force_replaces_only_a_csv_folder_cptlogs_wrote(tmp_path):
    folder = write_tables(small_mission(), tmp_path / "csv")
    write_tables(small_mission(), folder, force=True)
    (folder / "thesis.tex").write_text("mine")
    with pytest.raises(OutputError, match=r"holds 'thesis.tex', which cptlogs did not write"):
        write_tables(small_mission(), folder, force=True)
    assert (folder / "thesis.tex").read_text() == "mine" and (folder / MANIFEST).exists()
