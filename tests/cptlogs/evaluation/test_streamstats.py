"""Heading rates and flow-speed percentiles on hand-made nav and flow tables."""

import math

import numpy as np
import pandas as pd
import pytest

from cptlogs.errors import DatasetError
from cptlogs.evaluation.streamstats import flow_speed_range, heading_rates


def test_heading_rates_of_a_hand_made_nav_table():
    # 10 Hz fixes; turns +1 (across north), +1, +1.5, -1 deg: 10, 10, 15, 10 deg/s
    nav = pd.DataFrame({"t_s": [0.0, 0.1, 0.2, 0.3, 0.4],
                        "heading_deg": [359.5, 0.5, 1.5, 3.0, 2.0]})
    rates = heading_rates(nav["t_s"], nav["heading_deg"])
    assert rates.max_dps == pytest.approx(15.0)
    assert rates.n_intervals == 4
    assert rates.n_over_limit == 1  # exactly 10 deg/s is within the limit, despite rounding
    assert heading_rates(nav["t_s"], nav["heading_deg"], limit_dps=9.0).n_over_limit == 4


def test_heading_rate_of_a_half_turn_and_of_uneven_steps():
    rates = heading_rates([0.0, 0.5, 2.5], [90.0, 270.0, 290.0])
    assert rates.max_dps == pytest.approx(360.0)  # 180 deg in 0.5 s
    assert rates.n_over_limit == 1  # 20 deg in 2 s is 10 deg/s


def test_heading_rates_of_one_fix():
    rates = heading_rates([3.0], [10.0])
    assert math.isnan(rates.max_dps) and rates.n_intervals == rates.n_over_limit == 0


@pytest.mark.parametrize("t, heading, match", [
    ([0.0, 0.1, 0.1], [0.0, 1.0, 2.0], "strictly increasing"),
    ([0.0, math.nan], [0.0, 1.0], "strictly increasing"),
    ([0.0, 0.1], [0.0, math.inf], "NaN or infinite"),
    ([0.0, 0.1], [0.0], "2 times"),
])
def test_heading_rates_reject_bad_series(t, heading, match):
    with pytest.raises(DatasetError, match=match):
        heading_rates(np.array(t), np.array(heading))


def test_flow_speed_percentiles_of_a_hand_made_flow_table():
    # speeds 5, 0.8, 1.0, 1.2, 0.9, 1.1, 5 m/s as 3-4-5 components; the window
    # [26.69, 234.30] s (inclusive) holds 0.8 .. 1.2: sorted 0.8, 0.9, 1.0, 1.1, 1.2,
    # 5th percentile at rank 0.2 -> 0.82, 95th at rank 3.8 -> 1.18
    speed = np.array([5.0, 0.8, 1.0, 1.2, 0.9, 1.1, 5.0])
    flow = pd.DataFrame({"t_s": [20.0, 26.69, 100.0, 150.0, 200.0, 234.30, 240.0],
                         "east_mps": 0.6 * speed, "north_mps": -0.8 * speed})
    low, high = flow_speed_range(flow["t_s"], flow["east_mps"], flow["north_mps"])
    assert (low, high) == (pytest.approx(0.82), pytest.approx(1.18))
    low, high = flow_speed_range(flow["t_s"], flow["east_mps"], flow["north_mps"],
                                 window_s=(0.0, 30.0), percentiles=(0.0, 100.0))
    assert (low, high) == (pytest.approx(0.8), pytest.approx(5.0))


def test_flow_speed_range_without_samples_in_the_window():
    low, high = flow_speed_range([0.0, 300.0], [1.0, math.nan], [0.0, 0.0],
                                 window_s=(100.0, 400.0))
    assert math.isnan(low) and math.isnan(high)
    with pytest.raises(DatasetError, match="2 times for 1 east and 1 north"):
        flow_speed_range([0.0, 1.0], [1.0], [0.0])
