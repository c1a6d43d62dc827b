"""The lag gate: the horizon is the earliest of the streams' last times (before the rows that
may still change), hand-built."""

import numpy as np
import pandas as pd

from cptlogs.dataset import Mission
from cptlogs.watch.gate import SILENT_S, LagGate, settled_until

T0 = pd.Timestamp("2026-01-01T00:00:00Z")


def _times(*seconds):
    return pd.Series([T0 + pd.Timedelta(seconds=s) for s in seconds])


def _mission(nav_end, flow_end, chem_end):
    return Mission.build(
        "gate", nav=pd.DataFrame({"time": _times(0, nav_end), "x_m": [0.0, 1.0],
                                  "y_m": [0.0, 0.0]}),
        flow=pd.DataFrame({"time": _times(0, flow_end), "east_mps": [1.0, 1.0],
                           "north_mps": [0.0, 0.0]}),
        chem=pd.DataFrame({"time": _times(0, chem_end), "value": [0.0, 0.0]}))


def _ns(seconds):
    return T0.value + int(seconds * 1e9)


def test_the_horizon_waits_for_the_stream_furthest_behind():
    gate = LagGate()
    assert gate.horizon(_mission(30, 12.5, 40)) == (_ns(12.5), [])


def test_without_a_limit_a_silent_stream_is_reported_but_waited_for():
    gate = LagGate()
    horizon, notices = gate.horizon(_mission(200, 10, 190))
    assert horizon == _ns(10)
    assert notices == ["still waiting for flow: no sample after 10.0 s, 3 min 10 s behind nav"]
    assert gate.horizon(_mission(210, 11, 210)) == (_ns(11), [])  # said once
    assert gate.horizon(_mission(210, 200, 210)) == (_ns(200), ["flow caught up"])
    assert SILENT_S == 60


def test_with_max_lag_the_gate_stops_waiting_and_says_for_which_stream():
    gate = LagGate(max_lag_s=20)
    assert gate.horizon(_mission(30, 15, 30)) == (_ns(15), [])  # 15 s behind: waited for
    horizon, notices = gate.horizon(_mission(50, 15, 45))
    assert horizon == _ns(45)
    assert notices == ["stopped waiting for flow: no sample after 15.0 s, 35 s behind nav"]


def test_no_horizon_while_a_stream_is_missing():
    mission = Mission.build("gate", nav=pd.DataFrame({"time": _times(0, 1), "x_m": [0.0, 1.0],
                                                      "y_m": [0.0, 0.0]}))
    assert LagGate().horizon(mission) == (None, [])


def test_rows_that_may_still_change_hold_the_horizon_before_the_last_row_before_them():
    t = np.array([10, 20, 30, 40])
    assert settled_until(t, None) == 40
    assert settled_until(t, 30) == 19  # a step after 20 would read the row at 30
    assert settled_until(t, 35) == 29
    assert settled_until(t, 10) is None  # no row settled yet
    gate = LagGate()
    flow_end = _ns(12.5)
    assert gate.horizon(_mission(30, 12.5, 40), {"flow": flow_end}) == (_ns(0) - 1, [])
