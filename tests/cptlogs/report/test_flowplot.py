"""Flow against time: the drawn speed and direction are the mission's, the range is printed."""

import matplotlib.dates as mdates
import numpy as np
import pandas as pd
import pytest

from cptlogs.dataset import Mission
from cptlogs.report.errors import ReportError
from cptlogs.report.flowplot import flow_figure, gap_breaks

T0 = pd.Timestamp("2026-01-01T00:00:00Z")


def test_speed_and_direction_match_the_flow():
    t = np.array([0.0, 1.0, 2.0, 3.0])
    east, north = np.array([1.0, 0.0, -0.5, 0.0]), np.array([0.0, 2.0, 0.0, -0.86])
    flow = pd.DataFrame({"time": pd.Series(T0 + pd.to_timedelta(t, unit="s")),
                         "east_mps": east, "north_mps": north})
    fig = flow_figure(Mission.build("f", flow=flow))
    speed_ax, dir_ax = fig.axes
    line = speed_ax.findobj(lambda a: a.get_gid() == "speed")[0]
    assert line.get_xdata().tolist() == t.tolist()
    assert line.get_ydata().tolist() == pytest.approx([1.0, 2.0, 0.5, 0.86])
    points = dir_ax.findobj(lambda a: a.get_gid() == "direction")[0].get_offsets()
    assert np.asarray(points)[:, 1].tolist() == pytest.approx([90, 0, 270, 180])  # toward
    title = speed_ax.get_title(loc="left")
    assert "flow speed in [0.50, 2.00] m/s for t in [0.00, 3.00] s (4 samples)" in title
    assert speed_ax.get_ylabel() == "speed (m/s)"
    assert "deg from north" in dir_ax.get_ylabel() and dir_ax.get_ylim() == (0, 360)
    assert dir_ax.get_xlabel() == "time since t0 = 2026-01-01T00:00:00Z (s)"


def test_flow_plot_needs_flow(fig_mission):
    with pytest.raises(ReportError, match="mission 'fig-m' has no flow stream"):
        flow_figure(fig_mission(streams=("nav", "chem")))


def gappy_flow() -> Mission:
    """Flow every 1.5 s for 60 s, nothing for 471 s (as RDI_withBT, whose ensembles without
    a good cell are dropped), then every 1.5 s again."""
    t = np.r_[np.arange(0.0, 60.0, 1.5), 58.5 + 471 + np.arange(0.0, 90.0, 1.5)]
    flow = pd.DataFrame({"time": pd.Series(T0 + pd.to_timedelta(t, unit="s")),
                         "east_mps": 0.2 + 0.01 * np.arange(len(t)), "north_mps": 0.0})
    return Mission.build("gap", flow=flow), t


def drawn_spans(line) -> list[float]:
    """The longest step in x between consecutive finite points of each unbroken piece."""
    x, y = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
    pieces = np.split(np.arange(len(y)), np.flatnonzero(np.isnan(y)))
    return [float(np.diff(x[p][np.isfinite(y[p])]).max()) for p in pieces
            if np.isfinite(y[p]).sum() > 1]


def test_the_speed_line_breaks_at_gaps_but_keeps_every_sample():
    mission, t = gappy_flow()
    line = flow_figure(mission).axes[0].findobj(lambda a: a.get_gid() == "speed")[0]
    y = np.asarray(line.get_ydata(), float)
    assert np.isnan(y).sum() == 1 and np.isfinite(y).sum() == len(t)
    assert max(drawn_spans(line)) == pytest.approx(1.5)  # no straight line over 471 s
    assert "1 gap not joined" in flow_figure(mission).axes[0].get_title(loc="left")


def test_a_utc_time_axis_draws_the_clock_times():
    mission, t = gappy_flow()
    speed_ax, dir_ax = flow_figure(mission, time="utc").axes
    line = speed_ax.findobj(lambda a: a.get_gid() == "speed")[0]
    x = pd.to_datetime(np.asarray(line.get_xdata()))
    finite = np.isfinite(np.asarray(line.get_ydata(), float))
    expected = (T0 + pd.to_timedelta(t, unit="s")).tz_localize(None)
    assert (x[finite] == expected).all()
    points = np.asarray(dir_ax.findobj(lambda a: a.get_gid() == "direction")[0].get_offsets())
    assert points[:, 0] == pytest.approx(mdates.date2num(expected.to_numpy()))
    assert dir_ax.get_xlabel() == "time (UTC)"
    with pytest.raises(ReportError, match="unknown time axis 'hours': use one of s, utc"):
        flow_figure(mission, time="hours")


def test_the_title_and_t0_speak_the_axis_terms_to_the_digit():
    t0 = pd.Timestamp("2026-01-01T12:02:53.9Z")
    t = np.array([0.0, 1.5, 1819.5])
    flow = pd.DataFrame({"time": pd.Series(t0 + pd.to_timedelta(t, unit="s")),
                         "east_mps": 0.5, "north_mps": 0.0})
    mission = Mission.build("clock", flow=flow)
    speed_ax, dir_ax = flow_figure(mission).axes
    assert "for t in [0.00, 1819.50] s (3 samples" in speed_ax.get_title(loc="left")
    assert dir_ax.get_xlabel() == "time since t0 = 2026-01-01T12:02:53.9Z (s)"
    speed_ax, dir_ax = flow_figure(mission, time="utc").axes
    title = speed_ax.get_title(loc="left")
    assert "for 2026-01-01T12:02:53.9Z .. 12:33:13.4Z (3 samples" in title  # 53.9 + 1819.5 s
    assert " s (" not in title and "t in" not in title
    assert dir_ax.get_xlabel() == "time (UTC)"


def test_gaps_are_counted_in_positive_sample_intervals():
    assert gap_breaks(np.array([0.0, 0.0, 1.0, 1.0, 2.0, 9.0, 10.0])).tolist() == [5]
    assert gap_breaks(np.array([0.0, 0.0, 0.0])).tolist() == []
    assert gap_breaks(np.array([0.0, 100.0])).tolist() == []  # one interval: no median
