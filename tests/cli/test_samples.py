"""The data_samples/ missions are what make_samples.py says (declare on them: test_replay.py)."""

import importlib.util
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner

from cli.main import cli
from cptlogs import Mission

SAMPLES = Path(__file__).resolve().parents[2] / "data_samples"


def _script():
    spec = importlib.util.spec_from_file_location("make_samples", SAMPLES / "make_samples.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize(("sample", "mission_id", "seed", "has_origin"), [
    ("duck_mission.mcap", "duck-sample", 7, True),
    ("sci_mission", "sci-sample", 11, False),
])
def test_committed_samples_match_the_script(tmp_path, sample, mission_id, seed, has_origin):
    runner = CliRunner()
    result = runner.invoke(cli, ["ingest", str(SAMPLES / sample), "-o", str(tmp_path / "m")])
    assert result.exit_code == 0, result.output
    back = Mission.open(tmp_path / "m")
    script = _script()
    origin = script.Origin(36.1833, -75.75) if has_origin else None
    expected = script.make_mission(mission_id, seed=seed, origin=origin)
    for stream in expected.streams:
        pd.testing.assert_frame_equal(back.table(stream), expected.table(stream),
                                      check_exact=False, rtol=0, atol=1e-6)
    assert back.meta.source.x_m == pytest.approx(20.0, abs=1e-6)
