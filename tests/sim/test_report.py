"""The report's view of simulator results: the concentration field and the campaign table."""

import math

import numpy as np
import pandas as pd
import pytest

from cptlogs.dataset import Mission
from cptlogs.report.errors import ReportError
from cptlogs.sim.params import SimParams
from cptlogs.sim.report import campaign_section, field_maker, sim_params

T0 = pd.Timestamp("2026-01-01T00:00:00Z")


def sim_mission(params: SimParams | None = None) -> Mission:
    nav = pd.DataFrame({"time": pd.Series([T0, T0 + pd.Timedelta(seconds=10)]),
                        "x_m": [0.0, 10.0], "y_m": [0.0, 0.0]})
    attributes = {} if params is None else {"simulator": {"params": params.to_json()}}
    return Mission.build("s", nav=nav, attributes=attributes)


def test_one_filament_peaks_at_its_centre_with_the_gaussian_of_its_radius():
    make = field_maker(sim_mission(SimParams(gain_v_m3=1.0)), (0.0, 10.0, 0.0, 10.0), cells=10)
    field = make(pd.DataFrame({"x_m": [4.5], "y_m": [5.5], "r_m": [0.5]}), 100.0)
    assert field.x_m.tolist() == pytest.approx(np.arange(0.5, 10, 1.0).tolist())
    peak = 1.0 / ((2 * math.pi) ** 1.5 * 0.5 ** 3)  # q / ((2 pi)^(3/2) r^3), q = 1
    assert field.c[5, 4] == pytest.approx(peak)
    assert field.c[5, 5] == pytest.approx(peak * math.exp(-1 / (2 * 0.25)))
    assert field.c[0, 0] == 0.0  # beyond the 8-radius cutoff
    assert field.hit_level == pytest.approx(0.2)  # 0.2 V at 1 V per unit/m^3


def test_a_mission_not_made_by_the_simulator_has_no_field():
    with pytest.raises(ReportError, match="was not made by the simulator"):
        sim_params(sim_mission())
    with pytest.raises(ReportError, match="empty plot extent"):
        field_maker(sim_mission(SimParams()), (0.0, 0.0, 0.0, 0.0))


def test_campaign_section_reads_runs_and_sets_table_ii_beside_the_paper(tmp_path):
    pd.DataFrame({"outcome": ["valid", "spurious"], "error_m": [1.0, 20.0],
                  "ident_time_s": [80.0, float("nan")]}).to_parquet(tmp_path / "runs.parquet")
    section = campaign_section(tmp_path)
    assert section.campaign.n_valid == 1 and section.paper.n_runs == 1000
    assert section.rows[0] == ("Success rate", "1 of 2 (50.00 %)", "968 of 1000 (96.80 %)")
