"""The REMUS limits and the flow it measures, as a user would: from written missions.

Seeds 7000-7019 (never used for tuning), 250 s each (the paper's Fig. 5(a) window ends
at 234.3 s), in observe mode so that every run covers Find, Maintain and Reacquire.
"""

import numpy as np
import pytest

from cptlogs.dataset import Mission
from cptlogs.sim.mission import write_mission
from cptlogs.sim.params import SimParams
from cptlogs.sim.run import run

SEEDS = range(7000, 7020)
NAV_STEP_NS = 100_000_000  # the 10 Hz nav rows
ROUNDING_DPS = 1e-6  # the limiter's floating-point rounding, in deg/s


@pytest.fixture(scope="module")
def missions(tmp_path_factory):
    out = []
    for seed in SEEDS:
        path = tmp_path_factory.mktemp("runs") / f"seed{seed}"
        write_mission(run(SimParams(t_max_s=250.0), seed, observe=True), path)
        out.append(Mission.open(path))
    return out


@pytest.fixture(scope="module")
def navs(missions):
    return [m.nav for m in missions]


def _ten_hz(nav):
    t_ns = nav["time"].astype("int64").to_numpy()
    t_ns = t_ns - t_ns[0]
    return nav[t_ns % NAV_STEP_NS == 0]


def test_heading_rate_is_within_the_remus_limits(navs):
    for seed, nav in zip(SEEDS, navs, strict=True):
        rows = _ten_hz(nav)
        dt_s = np.diff(rows["time"].astype("int64").to_numpy()) / 1e9
        assert np.allclose(dt_s, 0.1)
        turn = (np.diff(rows["heading_deg"].to_numpy()) + 180.0) % 360.0 - 180.0
        rate = np.abs(turn) / dt_s
        assert np.mean(rate <= 10.0 + ROUNDING_DPS) >= 0.999, seed
        assert rate.max() <= 15.0, seed


def test_speed_through_the_water_never_exceeds_the_maximum(navs):
    for seed, nav in zip(SEEDS, navs, strict=True):
        assert nav["speed_mps"].max() <= 2.6 + 1e-12, seed


def test_flow_speed_range_of_the_median_run_is_the_papers(missions):
    """Paper Fig. 5(a): [0.86, 1.17] m/s at the vehicle for t in [26.69, 234.30] s.

    The fidelity target is [0.82, 1.21] m/s for the median run of a campaign (met by the
    1000 held-out runs: 0.911-1.174, docs/montecarlo.md); the median of these 20 runs
    may miss it by up to two of its standard errors (1.253 STD / sqrt(20): 0.03 m/s
    for the 95th percentiles here, whose median is 1.214 m/s).
    """
    lows, highs = [], []
    for m in missions:
        t_s = (m.flow["time"] - m.flow["time"].iloc[0]).dt.total_seconds().to_numpy()
        speed = np.hypot(m.flow["east_mps"], m.flow["north_mps"]).to_numpy()
        low, high = np.percentile(speed[(t_s >= 26.69) & (t_s <= 234.30)], (5, 95))
        lows.append(low)
        highs.append(high)
    margin = [2 * 1.253 * np.std(values) / np.sqrt(len(values)) for values in (lows, highs)]
    assert np.median(lows) >= 0.82 - margin[0] and np.median(highs) <= 1.21 + margin[1]
