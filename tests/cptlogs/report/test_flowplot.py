"""Flow against time: the drawn speed and direction are the mission's, the range is printed."""

import numpy as np
import pandas as pd
import pytest

from cptlogs.dataset import Mission
from cptlogs.report.errors import ReportError
from cptlogs.report.flowplot import flow_figure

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
