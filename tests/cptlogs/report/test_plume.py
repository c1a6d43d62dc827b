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
    read_flowfield,
    read_snapshots,
    snapshot_at,
)

# snapshots at 0, 10, 20 s; snapshot k has k + 1 filaments at x = 20 + j, radius 0.1 (j + 1)
SNAPS = pd.DataFrame([(10.0 * k, 20.0 + j, 0.5 * j, 0.1 * (j + 1))
                      for k in range(3) for j in range(k + 1)],
                     columns=["t_s", "x_m", "y_m", "r_m"])

# flow grid on the simulator's default nodes (x 0..100, y -50..50, 5 m) at 0, 10, 20 s;
# every node and time has its own velocity, so a wrong node or snapshot shows
NODES = np.array([(x, y) for x in range(0, 101, 5) for y in range(-50, 51, 5)], dtype=float)
FLOW = pd.DataFrame({
    "t_s": np.repeat([0.0, 10.0, 20.0], len(NODES)), "x_m": np.tile(NODES[:, 0], 3),
    "y_m": np.tile(NODES[:, 1], 3)})
FLOW["east_mps"] = 1.0 + 0.01 * FLOW.x_m + 0.001 * FLOW.y_m + 0.01 * FLOW.t_s
FLOW["north_mps"] = 0.002 * FLOW.y_m - 0.003 * FLOW.x_m - 0.001 * FLOW.t_s


def gid(ax, name):
    found = ax.findobj(lambda a: a.get_gid() == name)
    assert len(found) == 1, name
    return found[0]


def test_nearest_snapshot_and_its_range():
    assert snapshot_at(SNAPS, 14.0)[0] == 10.0 and len(snapshot_at(SNAPS, 16.0)[1]) == 3
    assert snapshot_at(SNAPS, 29.0)[0] == 20.0
    with pytest.raises(ReportError, match=r"^time 31 s is outside the snapshots \(0 \.\. 20 s\)$"):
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
    assert "arrow: only the flow measured at the vehicle, 5 m per m/s (no flow-field " \
        "snapshots in this mission)" in title
    assert not ax.findobj(lambda a: a.get_gid() == "flow-field")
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
    with pytest.raises(ReportError, match=r"has no filament snapshots .* simulated with "
                       r"snapshots$") as err:
        read_snapshots(tmp_path / "m" / "filaments.parquet")
    assert err.value.option == "snapshot_every_s"  # cptlogs.sim.run.run's parameter
    SNAPS.drop(columns=["r_m"]).to_parquet(tmp_path / "bad.parquet")
    with pytest.raises(ReportError, match="not filament snapshots"):
        read_snapshots(tmp_path / "bad.parquet")


def arrows_of(ax):
    """(x, y, east, north) of every flow-field arrow, sorted by position."""
    q = gid(ax, "flow-field")
    rows = np.column_stack([q.X, q.Y, q.U, q.V])
    return rows[np.lexsort((rows[:, 1], rows[:, 0]))], q


def expected_arrows(t_s, extent, step_m):
    """The nodes of FLOW at ``t_s`` on the ``step_m`` lattice inside ``extent``, by hand."""
    x0, x1, y0, y1 = extent
    f = FLOW[(FLOW.t_s == t_s) & (FLOW.x_m % step_m == 0) & (FLOW.y_m % step_m == 0)
             & FLOW.x_m.between(x0, x1) & FLOW.y_m.between(y0, y1)]
    rows = f[["x_m", "y_m", "east_mps", "north_mps"]].to_numpy()
    return rows[np.lexsort((rows[:, 1], rows[:, 0]))]


def test_flow_field_arrows_at_every_node_of_a_small_frame(fig_mission):
    mission = fig_mission()
    fig = plume_figure(mission, SNAPS, 19.0, flow=FLOW)
    ax = fig.axes[0]
    # frame x 16.5..63, y -4..4 m: 46.5 m across, 12 arrows of 5 m fit: every node
    drawn, q = arrows_of(ax)
    want = expected_arrows(20.0, (16.5, 63.0, -4.0, 4.0), 5)
    assert len(want) == 9  # x 20, 25, .., 60 at y 0
    np.testing.assert_allclose(drawn, want)
    median = np.median(np.hypot(FLOW.east_mps, FLOW.north_mps))  # over all snapshots
    assert q.scale == pytest.approx(median / (0.8 * 5.0))  # median-speed arrow: 0.8 x 5 m
    assert gid(ax, "flow-at-vehicle").scale == q.scale  # one scale for every arrow
    key = gid(ax, "flow-field-key")
    assert key.U == 1.0 and key.text.get_text() == "1 m/s"
    title = ax.get_title(loc="left")
    assert "grey arrows: the simulator's flow field at t 20.0 s, every grid node " \
        "(5 m apart)" in title
    assert "blue arrow: flow measured at the vehicle, same scale" in title
    assert "only the flow measured" not in title


def test_flow_field_arrows_are_subsampled_on_a_large_frame(fig_mission):
    extent = (0.0, 100.0, -50.0, 50.0)  # 100 m across: every 2nd node, 10 m apart
    fig = plume_figure(fig_mission(), SNAPS, 4.0, extent=extent, flow=FLOW)
    drawn, _ = arrows_of(fig.axes[0])
    want = expected_arrows(0.0, extent, 10)
    assert len(want) == 11 * 11
    np.testing.assert_allclose(drawn, want)
    assert "flow field at t 0.0 s, every 2nd grid node (10 m apart)" in \
        fig.axes[0].get_title(loc="left")


def test_animation_frames_carry_the_flow_field(fig_mission, tmp_path):
    plain = animate_plume(fig_mission(), SNAPS, [0.0, 20.0], tmp_path / "a.gif", dpi=20)
    arrows = animate_plume(fig_mission(), SNAPS, [0.0, 20.0], tmp_path / "b.gif", dpi=20,
                           flow=FLOW)
    with Image.open(plain) as a, Image.open(arrows) as b:
        assert a.n_frames == b.n_frames == 2
        for k in range(2):
            a.seek(k)
            b.seek(k)
            changed = np.any(np.asarray(a.convert("RGB")) != np.asarray(b.convert("RGB")), axis=2)
            assert changed.mean() > 0.01, k  # the arrows (and the title lines) differ


def test_read_flowfield_round_trip_absent_and_errors(tmp_path):
    FLOW.to_parquet(tmp_path / "flowfield.parquet")
    pd.testing.assert_frame_equal(read_flowfield(tmp_path / "flowfield.parquet"), FLOW)
    assert read_flowfield(tmp_path / "m" / "flowfield.parquet") is None
    FLOW.drop(columns=["north_mps"]).to_parquet(tmp_path / "bad.parquet")
    with pytest.raises(ReportError, match="not flow-field snapshots"):
        read_flowfield(tmp_path / "bad.parquet")
    (tmp_path / "junk.parquet").write_bytes(b"not parquet")
    with pytest.raises(ReportError, match=r"junk\.parquet: cannot read Parquet"):
        read_flowfield(tmp_path / "junk.parquet")
