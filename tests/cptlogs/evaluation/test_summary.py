"""The campaign summary files: Table II and the fidelity table, written and read back."""

import json

import pandas as pd
import pytest

from cptlogs.errors import DatasetError
from cptlogs.evaluation.fidelity import ObserveRun, fidelity_table
from cptlogs.evaluation.fidelity import to_markdown as fidelity_markdown
from cptlogs.evaluation.summary import (
    read_fidelity,
    read_json,
    to_markdown,
    write_json,
    write_markdown,
)
from cptlogs.evaluation.table2 import summarize
from cptlogs.evaluation.table2 import to_markdown as table2_markdown
from cptlogs.files.outputs import MARKDOWN_STAMP


def runs_table() -> pd.DataFrame:
    """4 valid runs and 1 over-time, with every per-run column."""
    return pd.DataFrame({
        "seed": range(5), "outcome": ["valid"] * 4 + ["overtime"],
        "decl_x_m": 0.0, "decl_y_m": 0.0, "error_m": [1.0, 2.5, 3.0, 6.0, None],
        "decl_t_s": 100.0, "ident_time_s": [80.0, 90.0, 120.0, 150.0, None],
        "total_time_s": [300.0, 310.0, 280.0, 400.0, 1000.0], "n_hits": 2000, "n_lcdps": 8,
        "returned": [True] * 4 + [False], "flow_p05_mps": 0.8, "flow_p95_mps": 1.3,
        "max_heading_rate_dps": 30.0, "n_heading_intervals": 3000,
        "n_heading_over_10_dps": 40, "max_water_speed_mps": 2.6, "params_hash": "x"})


@pytest.mark.parametrize("rows", [slice(None), slice(0, 0)])
def test_json_round_trip(tmp_path, rows):
    runs = runs_table().iloc[rows]
    table, fidelity = summarize(runs), fidelity_table(runs, [ObserveRun(0, 150.0, 900, 6)])
    path = write_json(table, fidelity, tmp_path / "summary.json")
    assert read_json(path).to_json() == table.to_json()
    assert [r.to_json() for r in read_fidelity(path)] == [r.to_json() for r in fidelity]
    doc = json.loads(path.read_text())
    assert doc["paper"]["n_valid"] == 968
    assert doc["campaign"]["success_rate"] == (0.8 if table.n_runs else None)
    success = doc["fidelity"][0]
    assert success["name"] == "success rate" and success["paper_ci"]["low"] == \
        pytest.approx(95.51, abs=0.01)
    assert success["met"] is False  # 80 % (or none) is below 95.5 %


def test_markdown_is_table_ii_then_the_fidelity_table(tmp_path):
    runs = runs_table()
    table, fidelity = summarize(runs), fidelity_table(runs)
    path = write_markdown(table, fidelity, tmp_path / "summary.md")
    text = path.read_text(encoding="utf-8")
    assert text == to_markdown(table, fidelity) + f"\n{MARKDOWN_STAMP}\n"
    assert text == f"{table2_markdown(table)}\n{fidelity_markdown(fidelity)}\n{MARKDOWN_STAMP}\n"
    assert "| Success rate | 4 of 5 (80.00 %) | 968 of 1000 (96.80 %) |" in text
    with pytest.raises(Exception, match="already exists: choose another path"):
        write_markdown(table, fidelity, path)
    with pytest.raises(Exception, match="already exists: choose another path"):
        write_json(table, fidelity, path)
    write_markdown(summarize(runs.iloc[:3]), fidelity_table(runs.iloc[:3]), path, force=True)
    assert "3 of 3" in path.read_text(encoding="utf-8")


def test_read_errors(tmp_path):
    with pytest.raises(DatasetError, match="cannot read the Table II summary"):
        read_json(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(DatasetError, match="is not a Table II summary"):
        read_json(bad)
    bad.write_text(json.dumps({"campaign": {"n_runs": 3}, "fidelity": []}))
    with pytest.raises(DatasetError, match="lacks the field 'n_valid'"):
        read_json(bad)
    bad.write_text(json.dumps({"campaign": [], "fidelity": {}}))
    with pytest.raises(DatasetError, match="'campaign' is not an object"):
        read_json(bad)
    with pytest.raises(DatasetError, match="'fidelity' is not a list"):
        read_fidelity(bad)
    bad.write_text(json.dumps({"campaign": {}}))
    with pytest.raises(DatasetError, match="lacks 'campaign' or 'fidelity'"):
        read_fidelity(bad)


def test_a_deep_summary_is_a_dataset_error(tmp_path):
    path = tmp_path / "summary.json"
    path.write_text('{"campaign": ' + "[" * 50_000 + "]" * 50_000 + ', "fidelity": []}')
    with pytest.raises(DatasetError, match="nested too deeply"):
        read_json(path)
