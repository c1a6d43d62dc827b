"""The data_samples/ logs replay to what the simulated vehicle declared online."""

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from cptlogs import Mission
from cptlogs.cli.main import cli
from tests.conftest import assert_declares_as_online

SAMPLES = Path(__file__).resolve().parents[2] / "data_samples"


@pytest.mark.parametrize(("sample", "layout"), [("duck_mission.mcap", "mcap"),
                                                ("sci_mission", "csv")])
def test_sample_replays_the_online_declaration(tmp_path, sample, layout):
    online = json.loads((SAMPLES / f"{sample.split('.')[0]}.online.json").read_text())
    runner = CliRunner()
    result = runner.invoke(cli, ["ingest", str(SAMPLES / sample), "-o", str(tmp_path / "m")])
    assert result.exit_code == 0, result.output
    mission = Mission.open(tmp_path / "m")
    assert mission.meta.mission_id == online["mission_id"]
    assert mission.meta.provenance[0].format == layout
    assert mission.meta.source.x_m == pytest.approx(20.0, abs=1e-6)  # the paper's source
    assert_declares_as_online(runner, tmp_path / "m", online)
