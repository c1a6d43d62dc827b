"""Hand-built missions for the replay tests (see the table in ``five_lcdps``)."""

import numpy as np
import pandas as pd
import pytest

from cptlogs.dataset import Mission, Origin, Source

T0 = pd.Timestamp("2026-01-01T00:00:00Z")


def times(seconds) -> pd.Series:
    """UTC times at ``seconds`` after T0."""
    return pd.Series(T0 + pd.to_timedelta(np.asarray(seconds, dtype=float), unit="s"))


def build(chem_hits, nav, flow, *, end_s=60.0, hit_value=1.0, extra=None, **kwargs) -> Mission:
    """A mission with 1 Hz chem over [0, end_s] (0 V except 1 V at ``chem_hits``),
    nav ``(t, x, y)`` and flow ``(t, east, north)`` samples."""
    t = np.arange(0.0, end_s + 0.5, 1.0)
    value = np.where(np.isin(t, chem_hits), hit_value, 0.0)
    for when, v in (extra or {}).items():
        value[t == when] = v
    nav = np.asarray(nav, dtype=float)
    flow = np.asarray(flow, dtype=float)
    return Mission.build(
        "m-test",
        chem=pd.DataFrame({"time": times(t), "value": value}),
        nav=pd.DataFrame({"time": times(nav[:, 0]), "x_m": nav[:, 1], "y_m": nav[:, 2]}),
        flow=pd.DataFrame({"time": times(flow[:, 0]), "east_mps": flow[:, 1],
                           "north_mps": flow[:, 2]}),
        **kwargs,
    )


# Hits at 2,3,4 | 10,11 | 20 | 30,33 | 45: with lam = 5 s the LCDPs are the hits at
# 4, 11, 20, 33 and 45 s (30 is followed by 33).  A 0.2 V sample (== threshold) at 50 s.
HITS = [2, 3, 4, 10, 11, 20, 30, 33, 45]
NAV = [(0, 50, 0), (4, 30, 0), (11, 20, 1), (20, 21, -1), (33, 19.5, 0.5), (45, 40, 0),
       (60, 60, 0)]
EAST = [(0, 1.0, 0.0), (60, 1.0, 0.0)]
# Flow toward east until 34 s, toward north from 36 s: the LCDP at 33 s (t_eval 38 s)
# is evaluated in a north flow.
TURNING = [(0, 1.0, 0.0), (34, 1.0, 0.0), (36, 0.0, 1.0), (60, 0.0, 1.0)]


@pytest.fixture
def five_lcdps() -> Mission:
    """Five LCDPs, an east flow, the true source at (20, 0) m, an origin."""
    return build(HITS, NAV, EAST, extra={50: 0.2}, origin=Origin(36.18, -75.75),
                 source=Source(lat=None, lon=None, x_m=20.0, y_m=0.0))


@pytest.fixture
def turning() -> Mission:
    """The same LCDPs in a flow that turns from east to north at 35 s; no truth, no origin."""
    return build(HITS, NAV, TURNING, extra={50: 0.2})


@pytest.fixture
def build_mission():
    """The :func:`build` helper, for tests that need their own mission."""
    return build
