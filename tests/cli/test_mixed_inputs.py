"""A mission from three instruments: vehicle nav in MCAP, current from a real PD0 file,
fluorometer in CSV; merged by time, then declared on."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from cptlogs import Mission
from cptlogs.cli.main import cli
from cptlogs.export import write_csv, write_mcap

WINRIVER = Path(__file__).parents[1] / "data" / "adcp" / "winriver01.PD0"  # see its README.md
START_NS = 1_491_394_184_640_000_000  # the first ensemble of winriver01.PD0, UTC (see docs)


def _utc(t_s: np.ndarray) -> pd.Series:
    return pd.Series(pd.to_datetime(START_NS + (t_s * 1e9).astype(np.int64), utc=True))


def test_pd0_mcap_csv_merge_and_declare(tmp_path):
    t = np.arange(0.0, 330.0, 0.1)
    x = 40.0 - 0.1 * t + 3.0 * np.sin(t / 5.0)  # zig-zags up-stream, 4 m across
    y = 3.0 * np.cos(t / 5.0)
    nav = pd.DataFrame({"time": _utc(t), "x_m": x, "y_m": y})
    hits = (np.abs(y) < 1.0) & ((t % 37.0) < 25.0)  # plume crossings with pauses
    chem = pd.DataFrame({"time": _utc(t), "value": np.where(hits, 1.0, 0.05)})
    write_mcap(Mission.build("nav", nav=nav), tmp_path / "vehicle.mcap")
    write_csv(Mission.build("chem", chem=chem), tmp_path / "fluoro")
    runner = CliRunner()
    result = runner.invoke(cli, ["ingest", str(tmp_path / "vehicle.mcap"), str(WINRIVER),
                                 str(tmp_path / "fluoro"), "-o", str(tmp_path / "m"),
                                 "--origin", "44.92,-66.99"])
    assert result.exit_code == 0, result.output
    mission = Mission.open(tmp_path / "m")
    assert mission.streams == ("nav", "flow", "chem")
    assert [p.format for p in mission.meta.provenance] == ["mcap", "pd0", "csv"]
    assert len(mission.nav) == len(t)  # the vehicle's nav, not the ADCP's 34 GPS fixes
    assert len(mission.flow) == 262
    assert mission.nav["x_m"].to_numpy() == pytest.approx(x, abs=1e-6)
    declared = runner.invoke(cli, ["declare", str(tmp_path / "m"), "--json"])
    assert declared.exit_code == 0, declared.output
    answer = json.loads(declared.output)
    assert answer["n_lcdps"] > 3
    assert answer["mission"] == "nav"  # the id in the vehicle log's metadata
