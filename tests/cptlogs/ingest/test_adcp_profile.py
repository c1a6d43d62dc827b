"""The per-cell ADCP profile (``flow_profile``) from the real PD0 and AD2CP files.

The independent check: the cells are chosen here from the profile's own
``cell`` and ``good`` columns (not its ``used`` flag) and averaged per time;
that must give the ``flow`` row of the same time.
"""

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cptlogs.ingest import ingest
from cptlogs.ingest.ad2cp import Ad2cpReader
from cptlogs.ingest.pd0 import Pd0Reader
from cptlogs.ingest.profile import FlowSpec, Profile

ADCP = Path(__file__).parents[2] / "data" / "adcp"


def mean_of(cells: pd.DataFrame, time: str) -> pd.DataFrame:
    return cells.groupby(time)[["east_mps", "north_mps"]].mean().reset_index()


def test_pd0_profile_averaged_over_chosen_cells_is_the_flow():
    data = Pd0Reader().read(ADCP / "RDI_test01.000", Profile(flow=FlowSpec(bins="1-3")), None)
    cells, flow = data.flow_profile, data.streams["flow"]
    assert len(cells) == 22 * 36
    chosen = cells[cells["good"] & (cells["cell"] <= 3)]
    got = mean_of(chosen, "time_ns")
    np.testing.assert_array_equal(got["time_ns"], flow["time_ns"])
    np.testing.assert_allclose(got[["east_mps", "north_mps"]], flow[["east_mps", "north_mps"]],
                               rtol=0, atol=1e-12)
    pd.testing.assert_frame_equal(cells[cells["used"]].reset_index(drop=True),
                                  chosen.reset_index(drop=True))


def test_default_bins_with_bottom_track_through_ingest(tmp_path):
    """winriver01: the first 3 good cells of each time, water over ground, shifted and turned."""
    spec = FlowSpec(time_offset_s=5.0, declination_deg=-21.4)
    result = ingest([ADCP / "winriver01.PD0"], tmp_path / "m", profile=Profile(flow=spec))
    cells, flow = result.mission.flow_profile, result.mission.flow
    good = cells[cells["good"]]
    first3 = good[good.groupby("time").cumcount() < 3]
    got = mean_of(first3, "time")
    np.testing.assert_array_equal(got["time"], flow["time"])
    np.testing.assert_allclose(got[["east_mps", "north_mps"]], flow[["east_mps", "north_mps"]],
                               rtol=0, atol=1e-12)
    assert cells["cell"].max() == 132 and cells["time"].nunique() == 262
    assert np.isfinite(cells.loc[cells["good"], "up_mps"]).all()


def test_ad2cp_profile_cells_at_the_configured_ranges():
    path = ADCP / "Sig1000_online.ad2cp"
    config = path.read_bytes()[:4707].decode("ascii", "replace")
    burst = next(x for x in config.splitlines() if x.startswith("GETBURST,"))
    nc, cs, bd = (float(re.search(rf"\b{k}=([\d.]+)", burst).group(1)) for k in ("NC", "CS", "BD"))
    data = Ad2cpReader().read(path, Profile(), None)
    cells = data.flow_profile
    assert len(cells) == 59 * nc
    np.testing.assert_allclose(np.sort(cells["range_m"].unique()),
                               bd + cs * np.arange(1, nc + 1), atol=1e-9)
    used = mean_of(cells[cells["used"]], "time_ns")
    np.testing.assert_allclose(used[["east_mps", "north_mps"]],
                               data.streams["flow"][["east_mps", "north_mps"]], atol=1e-12)


@pytest.mark.parametrize("bins", ["2", "1.0m-2.0m"])
def test_ad2cp_bins_by_cell_and_by_metres(bins):
    data = Ad2cpReader().read(ADCP / "Sig1000_online.ad2cp", Profile(flow=FlowSpec(bins=bins)),
                              None)
    used = data.flow_profile[data.flow_profile["used"]]
    expected = {"2": {1.1}, "1.0m-2.0m": {1.1, 1.6}}[bins]
    assert set(np.round(used["range_m"], 6)) == expected
