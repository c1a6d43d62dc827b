"""The optional ``flow_profile`` table: round trip, absent by default, validation, info, force."""

import re
from dataclasses import replace

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from cptlogs import Mission
from cptlogs.dataset.summary import summarize
from cptlogs.dataset.validate import validate
from cptlogs.errors import DatasetError
from tests.conftest import T0_NS, small_mission, utc


def profile_table(times: int = 4, cells: int = 3) -> pd.DataFrame:
    """``times`` ensembles of ``cells`` cells 0.5 m apart; cell 3 of time 1 has no velocity."""
    t = T0_NS + np.repeat(np.arange(times), cells) * 1_000_000_000
    cell = np.tile(np.arange(1, cells + 1), times)
    east = 0.1 * cell + 0.01 * np.repeat(np.arange(times), cells)
    east[cells + 2] = np.nan
    return pd.DataFrame({"time": utc(t), "cell": cell, "range_m": 0.5 + 0.5 * cell,
                         "east_mps": east, "north_mps": -east, "up_mps": 0.0 * east,
                         "good": np.isfinite(east), "used": np.isfinite(east) & (cell <= 2)})


def with_profile(table: pd.DataFrame) -> Mission:
    return replace(small_mission(), flow_profile=table)


def test_round_trip(tmp_path):
    mission = with_profile(profile_table())
    mission.write(tmp_path / "m")
    back = Mission.open(tmp_path / "m")
    pd.testing.assert_frame_equal(back.flow_profile, profile_table(), check_dtype=False)
    assert back.flow_profile["cell"].dtype == np.int32
    assert back.flow_profile["good"].dtype == bool
    assert validate(tmp_path / "m") == []
    assert "flow_profile" not in back.meta.streams  # not a stream: old readers never see it


def test_build_normalises_and_sorts(tmp_path):
    shuffled = profile_table().iloc[::-1]
    mission = small_mission()
    built = Mission.build("p", flow=mission.flow, flow_profile=shuffled)
    assert built.flow_profile["time"].is_monotonic_increasing
    assert Mission.build("p", flow=mission.flow).flow_profile is None


def test_a_dataset_without_it_still_opens_and_validates(mission, tmp_path):
    mission.write(tmp_path / "m")
    assert not (tmp_path / "m" / "flow_profile.parquet").exists()
    assert Mission.open(tmp_path / "m").flow_profile is None
    assert validate(tmp_path / "m") == []


@pytest.mark.parametrize("change, problem", [
    (lambda t: t.assign(range_m=t["range_m"].where(t.index != 2, np.inf)),
     r"flow_profile: required column 'range_m' has 1 null or non-finite"),
    (lambda t: t.assign(north_mps=t["north_mps"].where(t.index != 0, -np.inf)),
     r"flow_profile: north_mps has 1 infinite values"),
    (lambda t: t.assign(time=t["time"].iloc[::-1].to_numpy()),
     r"flow_profile: times are not in order"),
    (lambda t: t.assign(cell=t["cell"] - 1), r"flow_profile: cell numbers start at 1"),
    (lambda t: t.iloc[:0], r"flow_profile: the table has 0 rows"),
], ids=["range", "inf", "order", "cell", "empty"])
def test_validation(tmp_path, change, problem):
    good = with_profile(profile_table())
    good.write(tmp_path / "m")
    table = change(profile_table())
    schema = pq.read_schema(tmp_path / "m" / "flow_profile.parquet")
    arrow = pa.Table.from_pandas(table, schema=schema, preserve_index=False)
    pq.write_table(arrow, tmp_path / "m" / "flow_profile.parquet")
    problems = validate(tmp_path / "m")
    assert any(re.search(problem, p) for p in problems), problems
    with pytest.raises(DatasetError, match=problem):
        Mission.open(tmp_path / "m")


def test_a_mission_that_would_not_validate_is_not_written(tmp_path):
    bad = profile_table().assign(range_m=np.nan)
    with pytest.raises(DatasetError, match="would not validate: flow_profile: required column"):
        with_profile(bad).write(tmp_path / "m")
    assert not (tmp_path / "m").exists()


def test_wrong_columns_are_refused(tmp_path):
    with_profile(profile_table()).write(tmp_path / "m")
    pq.write_table(pa.table({"time": [1]}), tmp_path / "m" / "flow_profile.parquet")
    with pytest.raises(DatasetError, match=r"flow_profile.parquet: columns \['time'\]"):
        Mission.open(tmp_path / "m")


def test_info_shows_cells_and_range():
    text = summarize(with_profile(profile_table())).to_text()
    assert "profile    4 times x 3 cells, 1.00-2.00 m, 92 % good, 67 % used" in text
    assert "profile" not in summarize(small_mission()).to_text()


def test_force_replaces_a_dataset_with_a_profile(tmp_path):
    mission = with_profile(profile_table())
    mission.write(tmp_path / "m")
    manifest = (tmp_path / "m" / ".cptlogs-output.json").read_text()
    assert '"flow_profile.parquet"' in manifest
    small_mission().write(tmp_path / "m", force=True)
    assert not (tmp_path / "m" / "flow_profile.parquet").exists()
