"""The plume figure and animation on hand-made snapshots and a hand-made field."""

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from cptlogs.errors import CptlogsError
from cptlogs.report.errors import ReportError
from cptlogs.report.plume import (
    ConcentrationField,
    animate_plume,
    frame_times,
    plume_extent,
    plume_figure,
    read_snapshots,
    snapshot_at,
)

# snapshots at 0, 10, 20 s; snapshot k has k + 1 filaments at x = 20 + j, radius 0.1 (j + 1)
SNAPS = pd.DataFrame([(10.0 * k, 20.0 + j, 0.5 * j, 0.1 * (j + 1))
                      for k in range(3) for j in range(k + 1)],
                     columns=["t_s", "x_m", "y_m", "r_m"])


def gid(ax, name):
    found = ax.findobj(lambda a: a.get_gid() == name)
    assert len(found) == 1, name
    return found[0]


def test_nearest_snapshot_and_its_range():
    assert snapshot_at(SNAPS, 14.0)[0] == 10.0 and len(snapshot_at(SNAPS, 16.0)[1]) == 3
    assert snapshot_at(SNAPS, 29.0)[0] == 20.0
    with pytest.raises(ReportError, match=r"--t 31 s is outside the snapshots \(0 \.\. 20 s\)"):
        snapshot_at(SNAPS, 31.0)


def test_filaments_vehicle_track_and_field(fig_mission):
    mission = fig_mission()
    field = ConcentrationField(np.array([20.0, 21.0]), np.array([0.0, 1.0]),
                               np.array([[0.001, 0.5], [5.0, 50.0]]), hit_level=0.2)
    fig = plume_figure(mission, SNAPS, 19.0, field)
    ax = fig.axes[0]
    circles = gid(ax, "filaments")
    assert circles.get_offsets().tolist() == [[20, 0], [21, 0.5], [22, 1.0]]
    np.testing.assert_allclose(circles.get_widths(), [0.2, 0.4, 0.6])  # diameters, m
    vehicle = gid(ax, "vehicle")
    assert (vehicle.get_xdata()[0], vehicle.get_ydata()[0]) == pytest.approx(
        tuple(float(v) for v in mission.position_at(20.0)))
    assert len(gid(ax, "track-so-far").get_xdata()) == np.count_nonzero(
        mission.t_s("nav") <= 20.0)
    arrow = gid(ax, "flow-at-vehicle")
    assert (arrow.U[0], arrow.V[0]) == (1.0, 0.0)
    mesh = gid(ax, "concentration")
    assert np.ma.count_masked(mesh.get_array()) == 1  # 0.001 is below hit level / 100
    title = ax.get_title(loc="left")
    assert "plume at t 20.0 s, 3 filaments" in title and "mode reacquire" in title
    assert "does not record its flow field" in title
    x0, x1, y0, y1 = plume_extent(mission, SNAPS)
    assert ax.get_xlim() == (x0, x1) and ax.get_ylim() == (y0, y1)
    assert x0 == 19.5 - 3 and x1 == 60 + 3  # the track reaches 19.5 and 60 m


def test_a_field_maker_is_called_with_the_snapshot(fig_mission):
    seen = []

    def make(frame, t):
        seen.append((len(frame), t))
        return ConcentrationField(np.array([0.0]), np.array([0.0]), np.array([[1.0]]), 0.2)

    plume_figure(fig_mission(), SNAPS, 9.0, make)
    assert seen == [(2, 10.0)]


def test_frame_times():
    assert frame_times(SNAPS).tolist() == [0, 10, 20]
    assert frame_times(SNAPS, 5, 20).tolist() == [10, 20]
    assert frame_times(SNAPS, every_s=15).tolist() == [0, 20]
    with pytest.raises(ReportError, match="no snapshot between 21 and 30 s"):
        frame_times(SNAPS, 21, 30)


def test_animation_is_a_gif_with_one_frame_per_time(fig_mission, tmp_path):
    path = animate_plume(fig_mission(), SNAPS, [0.0, 10.0, 20.0], tmp_path / "p.gif", dpi=20)
    with Image.open(path) as gif:
        assert gif.format == "GIF" and gif.n_frames == 3 and gif.size == (200, 120)
    with pytest.raises(CptlogsError, match="already exists"):
        animate_plume(fig_mission(), SNAPS, [0.0], path, dpi=20)
    assert [p.name for p in tmp_path.iterdir()] == ["p.gif"]


def test_read_snapshots_errors(tmp_path):
    SNAPS.to_parquet(tmp_path / "filaments.parquet")
    pd.testing.assert_frame_equal(read_snapshots(tmp_path / "filaments.parquet"), SNAPS)
    with pytest.raises(ReportError, match=r"has no filament snapshots .* --snapshots"):
        read_snapshots(tmp_path / "m" / "filaments.parquet")
    SNAPS.drop(columns=["r_m"]).to_parquet(tmp_path / "bad.parquet")
    with pytest.raises(ReportError, match="not filament snapshots"):
        read_snapshots(tmp_path / "bad.parquet")
