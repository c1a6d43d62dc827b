"""The map: every layer matches the mission and the declaration it was drawn from."""

import itertools
import math
import warnings
from pathlib import Path

import matplotlib.path as mpath
import numpy as np
import pandas as pd
import pytest
from matplotlib.collections import LineCollection
from matplotlib.colors import to_rgba

from cptlogs.dataset import Mission
from cptlogs.geo import LocalFrame
from cptlogs.ingest import ingest
from cptlogs.replay.declare import declare, declare_if_possible, siz_box_corners
from cptlogs.replay.siz import SizParams
from cptlogs.report import layers, style
from cptlogs.report.errors import ReportError
from cptlogs.report.layers import draw_hits
from cptlogs.report.mapplot import N_ARROWS, drawn_runs, map_figure, zoom_region

MEAN = ((20 + 21 + 19.5) / 3, (1 - 1 + 0.5) / 3)


def gid(ax, name):
    return ax.findobj(lambda a: a.get_gid() == name)


def lcdp_labels(ax):
    """The LCDP numbers artist of ``ax``, after drawing the figure (numbers are placed then)."""
    ax.figure.canvas.draw()
    return one(ax, "lcdp-labels")


def one(ax, name):
    found = gid(ax, name)
    assert len(found) == 1, f"{len(found)} artists with gid {name!r}"
    return found[0]


@pytest.fixture
def drawn(fig_mission):
    mission = fig_mission()
    result = declare(mission)
    return mission, result, map_figure(mission, result).axes[0]


def test_track_is_one_line_collection_with_one_polyline_per_mode_run(drawn):
    mission, _, ax = drawn
    track = one(ax, "track")
    assert isinstance(track, LineCollection)
    segments = track.get_segments()
    assert sum(len(s) - 1 for s in segments) == len(mission.nav) - 1
    assert len(segments) == 5  # find, track, reacquire, track, return
    assert segments[0][0].tolist() == [50, 0] and segments[-1][-1].tolist() == [60, 0]
    assert segments[1][0].tolist() == [30, 0]  # the track run starts at t = 4 s
    blue, vermillion = style.OKABE_ITO["blue"], style.OKABE_ITO["vermillion"]
    colours = [tuple(c) for c in track.get_colors()]
    assert colours[0] == to_rgba(blue) and colours[1] == colours[3] == to_rgba(vermillion)
    legend = [t for t in ax.get_legend_handles_labels()[1] if t.startswith("track")]
    assert legend == ["track: find", "track: track", "track: reacquire", "track: return"]


def test_numbered_lcdps_in_order_at_their_positions(drawn):
    _, result, ax = drawn
    labels = lcdp_labels(ax)
    assert sorted(labels.placed) == list(range(result.n_lcdps)) and result.n_lcdps == 5
    assert labels.placed[:3] == [1, 2, 3]  # the SIZ box's LCDPs are numbered first
    assert labels.xy.tolist() == [[30, 0], [20, 1], [21, -1], [19.5, 0.5], [40, 0]]
    assert np.asarray(one(ax, "lcdps").get_offsets()).tolist() == labels.xy.tolist()
    dots = ax.transData.transform(labels.xy[labels.placed])
    centres = (labels.extents[:, :2] + labels.extents[:, 2:]) / 2
    assert (np.hypot(*(centres - dots).T) < 20).all()  # each number beside its dot (px)


def test_crowded_lcdp_numbers_never_overlap(fig_mission):
    mission = fig_mission()
    result = declare(mission)
    crowd = result.lcdps.loc[[1] * 40].reset_index(drop=True)  # 40 LCDPs on one spot
    ax = style.new_figure(4, 4).add_subplot()
    layers.draw_lcdps(ax, crowd)
    ax.set_xlim(0, 40)
    ax.set_ylim(-20, 20)
    labels = lcdp_labels(ax)
    assert 1 <= len(labels.placed) <= len(layers.LcdpLabels.OFFSETS_PT) < 40
    e = labels.extents
    for i in range(len(e)):
        for j in range(i):
            assert e[i, 2] <= e[j, 0] or e[j, 2] <= e[i, 0] or \
                e[i, 3] <= e[j, 1] or e[j, 3] <= e[i, 1]


def test_siz_box_declared_source_true_source_and_circle(drawn):
    ax = drawn[2]
    box = one(ax, "siz-box").get_xy()[:4]
    assert box.tolist() == [[19.5, -1], [21, -1], [21, 1], [19.5, 1]]
    star = one(ax, "declared")
    assert (star.get_xdata()[0], star.get_ydata()[0]) == pytest.approx(MEAN)
    assert (one(ax, "source").get_xdata()[0], one(ax, "source").get_ydata()[0]) == (20, 0)
    circle = one(ax, "validity-circle")
    assert circle.get_radius() == 10 and tuple(circle.get_center()) == (20, 0)


def test_hits_arrows_markers_axes_and_title(drawn):
    _, result, ax = drawn
    hits = one(ax, "hits").get_offsets()
    x = np.interp([2, 3, 4, 10, 11, 20, 30, 33, 45], [0, 4, 11, 20, 33, 45, 60],
                  [50, 30, 20, 21, 19.5, 40, 60])
    assert np.asarray(hits)[:, 0].tolist() == pytest.approx(x.tolist())
    arrows = one(ax, "flow-arrows")
    assert arrows.N == N_ARROWS and set(arrows.U) == {1.0} and set(arrows.V) == {0.0}
    assert one(ax, "start").get_xydata().tolist() == [[50, 0]]
    assert one(ax, "end").get_xydata().tolist() == [[60, 0]]
    assert len(gid(ax, "scale-bar")) == 1
    assert ax.get_aspect() == 1.0
    assert "east" in ax.get_xlabel() and "(m" in ax.get_xlabel() and "north" in ax.get_ylabel()
    title = ax.get_title(loc="left")
    assert "mission fig-m: declared (20.2, 0.2) m at t 38.0 s after 4 LCDPs" in title
    assert f"error {result.error_m:.1f} m" in title
    assert "eps 4 m, n_dec 3, n_m 6, n_ini 3, mean estimate; lam 5 s, threshold 0.2 V" in title


def test_the_legend_is_outside_the_map(drawn):
    _, _, ax = drawn
    assert ax.get_legend() is None
    legend_ax = ax.figure.axes[1]
    assert legend_ax.get_legend() is not None and not legend_ax.axison


def test_box_corners_in_a_rotated_flow_contain_the_most_up_flow_lcdps(fig_mission):
    flow = (math.cos(math.radians(30)), math.sin(math.radians(30)))
    result = declare(fig_mission(flow=flow), SizParams(eps_m=100))
    table = result.lcdps
    xy = table[["x_m", "y_m"]].to_numpy()
    unit = np.array(flow)
    for k in np.flatnonzero(np.isfinite(table["r_m"].to_numpy())):
        corners = siz_box_corners(table.iloc[k])
        window = xy[max(0, k - 5):k + 1]
        along = window @ unit  # x_flow, computed here independently of the kernel
        across = window @ np.array([-unit[1], unit[0]])
        used = np.argsort(along, kind="stable")[:3]
        assert mpath.Path(corners).contains_points(window[used], radius=1e-9).all() or \
            mpath.Path(corners[::-1]).contains_points(window[used], radius=1e-9).all()
        sides = np.hypot(*np.diff(np.vstack([corners, corners[:1]]), axis=0).T)
        assert sides[0] == pytest.approx(np.ptp(along[used]), abs=1e-9)
        assert sides[1] == pytest.approx(np.ptp(across[used]), abs=1e-9)
        assert np.dot(corners[1] - corners[0], unit) == pytest.approx(sides[0], abs=1e-9)
        assert math.dist(corners[0], corners[2]) == pytest.approx(table["r_m"].iloc[k])


def test_no_declaration_draws_the_smallest_box_dashed(fig_mission):
    mission = fig_mission()
    ax = map_figure(mission, declare(mission, SizParams(eps_m=1))).axes[0]
    box = one(ax, "siz-box")
    assert box.get_linestyle() == "--" and "smallest SIZ box, LCDP 4 (R 2.5 m > eps)" in \
        box.get_label()
    assert not gid(ax, "declared")
    assert "no declaration (5 LCDPs, 9 hits)" in ax.get_title(loc="left")


@pytest.mark.parametrize(("streams", "absent", "note"), [
    (("nav", "flow", "chem"), [], "no behaviour log"),
    (("nav", "chem", "behavior"), ["flow-arrows", "siz-box", "lcdps"], "no flow stream"),
    (("nav", "flow", "behavior"), ["hits", "siz-box"], "no chem stream: no hits"),
])
def test_missing_streams_leave_their_layer_out_and_say_so(fig_mission, streams, absent, note):
    mission = fig_mission(streams=streams)
    ax = map_figure(mission, declare_if_possible(mission)).axes[0]
    for name in absent:
        assert not gid(ax, name)
    assert note in ax.get_title(loc="left")
    assert sum(len(s) - 1 for s in one(ax, "track").get_segments()) == len(mission.nav) - 1


def test_without_behaviour_the_track_is_one_polyline(fig_mission):
    mission = fig_mission(streams=("nav", "flow", "chem"))
    segments = one(map_figure(mission).axes[0], "track").get_segments()
    assert len(segments) == 1 and len(segments[0]) == len(mission.nav)


def test_unknown_source_and_no_replay_are_said(fig_mission):
    ax = map_figure(fig_mission(source=False)).axes[0]
    assert not gid(ax, "source") and not gid(ax, "validity-circle")
    title = ax.get_title(loc="left")
    assert "true source unknown" in title and "not replayed" in title


def test_a_map_needs_nav(fig_mission):
    with pytest.raises(ReportError, match="mission 'fig-m' has no nav stream: a map needs"):
        map_figure(fig_mission(streams=("flow", "chem")))


def test_many_hits_are_thinned_but_counted():
    ax = style.new_figure(3, 3).add_subplot()
    draw_hits(ax, np.arange(50_000.0), np.zeros(50_000), max_points=20_000)
    scatter = one(ax, "hits")
    assert len(scatter.get_offsets()) == 16_667  # every 3rd of 50,000
    assert scatter.get_label() == "odor hits (50,000; 1 in 3 drawn)"


def test_zoom_on_the_declaration_when_the_track_is_long(fig_mission):
    mission = fig_mission(end_x_m=200.0)
    result = declare(mission)
    fig = map_figure(mission, result)
    assert len(fig.axes) == 3
    zoom = fig.axes[2]
    x0, x1 = zoom.get_xlim()
    y0, y1 = zoom.get_ylim()
    for x, y in [(20, 1), (21, -1), (19.5, 0.5), MEAN, (20, 0)]:
        assert x0 < x < x1 and y0 < y < y1
    assert zoom_region(mission, result) == pytest.approx((x0, x1, y0, y1))
    fig.canvas.draw()
    in_zoom = one(zoom, "zoom-lcdp-labels").placed
    assert sorted(in_zoom) == [0, 1, 2, 3]  # LCDP 5 at (40, 0) is outside the zoom
    assert len(gid(fig.axes[0], "zoom-frame")) == 1
    assert zoom_region(fig_mission(), declare(fig_mission())) is None


def test_a_track_of_one_fix_shows_ten_metres_around_it():
    t0 = pd.Timestamp("2026-01-01T00:00:00Z")
    mission = Mission.build("one", nav=pd.DataFrame({"time": [t0], "x_m": [1.0], "y_m": [2.0]}),
                            flow=pd.DataFrame({"time": [t0], "east_mps": [0.0],
                                               "north_mps": [0.0]}))
    fig = map_figure(mission)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # e.g. "constrained_layout not applied"
        fig.canvas.draw()
    ax = fig.axes[0]
    assert not one(ax, "track").get_segments()
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    assert x0 <= -4 and x1 >= 6 and y0 <= -3 and y1 >= 7


# LCDPs 2-4 within 0.3 m of each other: SIZ_M declares a box 0.3 m x 0.15 m across, under
# the 15 pt star at the scale of a zoom that also shows LCDP 1 (30, 0) m
CLUSTER = np.array([(30, 0), (20.1, 0.1), (20.3, -0.05), (20.0, 0.05), (40, 0)], dtype=float)


@pytest.fixture
def cluster(fig_mission):
    mission = fig_mission(lcdps=CLUSTER, end_x_m=200.0)
    result = declare(mission)
    fig = map_figure(mission, result)
    fig.canvas.draw()
    return mission, result, fig


def z(ax, name):
    return one(ax, name).get_zorder()


@pytest.mark.parametrize("prefix", ["", "zoom-"])
def test_the_siz_box_is_drawn_above_every_marker(cluster, prefix):
    fig = cluster[2]
    ax = fig.axes[2] if prefix else fig.axes[0]
    box = z(ax, f"{prefix}siz-box")
    for name in ("hits", "lcdps", "declared", "source", "start", "end"):
        assert box > z(ax, f"{prefix}{name}"), name


def display_size_pt(ax, xy):
    """Width and height (points) of the extent of the data points ``xy`` drawn on ``ax``."""
    px = ax.transData.transform(xy)
    return np.ptp(px, axis=0) * 72 / ax.figure.dpi


def test_a_box_smaller_than_the_star_is_zoomed_on(cluster):
    _, result, fig = cluster
    zoom = fig.axes[2]
    box = one(zoom, "zoom-siz-box").get_xy()[:4]
    assert np.ptp(box[:, 0]) == pytest.approx(0.3) and np.ptp(box[:, 1]) == pytest.approx(0.15)
    star_pt = one(zoom, "zoom-declared").get_markersize()
    assert max(display_size_pt(zoom, box)) >= 3 * star_pt  # the box is seen around the star
    x0, x1 = zoom.get_xlim()
    y0, y1 = zoom.get_ylim()
    assert x0 < box[:, 0].min() and box[:, 0].max() < x1
    assert y0 < box[:, 1].min() and box[:, 1].max() < y1
    assert x0 < result.x_m < x1 and y0 < result.y_m < y1
    assert zoom.get_title(loc="left") == "zoom on the SIZ box (dotted frame)"
    frame = one(fig.axes[0], "zoom-frame")
    assert (frame.get_x(), frame.get_width()) == pytest.approx((x0, x1 - x0))


def marker_extents(ax, prefix=""):
    """Display boxes of the markers (dots, stars, crosses, start, end) on ``ax``, from the
    artists' positions and marker sizes (points)."""
    boxes = []
    for name in ("lcdps", "declared", "source", "start", "end"):
        for artist in gid(ax, prefix + name):
            if hasattr(artist, "get_markersize"):
                xy, size = artist.get_xydata(), artist.get_markersize()
            else:
                xy, size = np.asarray(artist.get_offsets()), math.sqrt(artist.get_sizes()[0])
            half = size / 2 * ax.figure.dpi / 72
            for px, py in ax.transData.transform(xy):
                boxes.append((px - half, py - half, px + half, py + half))
    return np.array(boxes)


def arrow_pixels(ax, prefix=""):
    """Display points along each flow arrow, tail to tip (U, V in data units / scale)."""
    out = []
    for q in gid(ax, prefix + "flow-arrows"):
        tail = np.column_stack([q.X, q.Y])
        tip = tail + np.column_stack([q.U, q.V]) / q.scale
        for share in np.linspace(0, 1, 25):
            out.append(ax.transData.transform(tail + share * (tip - tail)))
    return np.vstack(out) if out else np.empty((0, 2))


def hits_box(extent, boxes):
    x0, y0, x1, y1 = extent
    return bool(len(boxes)) and bool(np.any((boxes[:, 0] < x1) & (x0 < boxes[:, 2]) &
                                            (boxes[:, 1] < y1) & (y0 < boxes[:, 3])))


def covers_point(extent, points):
    x0, y0, x1, y1 = extent
    return bool(np.any((x0 < points[:, 0]) & (points[:, 0] < x1) &
                       (y0 < points[:, 1]) & (points[:, 1] < y1)))


@pytest.mark.parametrize("prefix", ["", "zoom-"])
def test_every_lcdp_number_is_placed_clear_of_markers_and_arrows(cluster, prefix):
    fig = cluster[2]
    ax = fig.axes[2] if prefix else fig.axes[0]
    labels = one(ax, f"{prefix}lcdp-labels")
    inside = [1, 2, 3] if prefix else [0, 1, 2, 3, 4]  # the zoom shows the cluster only
    assert sorted(labels.placed) == inside
    markers, arrows = marker_extents(ax, prefix), arrow_pixels(ax, prefix)
    assert len(arrows) or prefix  # the zoom draws no arrows
    for extent in labels.extents:
        assert not hits_box(extent, markers)
        assert not covers_point(extent, arrows)


def test_the_numbers_of_the_plain_map_are_clear_of_markers_and_arrows(drawn):
    ax = drawn[2]
    labels = lcdp_labels(ax)
    assert sorted(labels.placed) == [0, 1, 2, 3, 4]
    for extent in labels.extents:
        assert not hits_box(extent, marker_extents(ax))
        assert not covers_point(extent, arrow_pixels(ax))


def luminance(colour):
    """WCAG relative luminance of an sRGB colour."""
    channels = np.array(to_rgba(colour)[:3])
    linear = np.where(channels <= 0.04045, channels / 12.92, ((channels + 0.055) / 1.055) ** 2.4)
    return float(linear @ [0.2126, 0.7152, 0.0722])


def test_arrows_and_a_track_without_modes_differ_in_lightness(fig_mission):
    ax = map_figure(fig_mission(streams=("nav", "flow", "chem"))).axes[0]
    track = luminance(one(ax, "track").get_colors()[0])
    arrows = luminance(one(ax, "flow-arrows").get_facecolor()[0])
    assert (max(track, arrows) + 0.05) / (min(track, arrows) + 0.05) >= 3  # WCAG contrast


@pytest.mark.parametrize("flow", [(1.0, 0.0), (0.0, -1.0), (-0.7, 0.7)])
def test_every_arrow_tip_is_inside_the_frame(fig_mission, flow):
    plain = fig_mission(flow=flow)
    current = plain.flow.copy()
    current.loc[current.index[-10:], ["east_mps", "north_mps"]] *= 3  # the last arrows long
    ax = map_figure(Mission.build("m", nav=plain.nav, flow=current)).axes[0]
    ax.figure.canvas.draw()
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    q = one(ax, "flow-arrows")
    tips = np.column_stack([q.X, q.Y]) + np.column_stack([q.U, q.V]) / q.scale
    assert (x0 < tips[:, 0]).all() and (tips[:, 0] < x1).all()
    assert (y0 < tips[:, 1]).all() and (tips[:, 1] < y1).all()


# track_in and track_out alternating at every nav fix (2 Hz) from 4 s to 6 s, as they do
# every 10 ms on the duck sample, then a 2 s track_in run, and a 0.4 s track_out at 30 s
FLICKER = [(0, "find"), (4, "track_in"), (4.5, "track_out"), (5, "track_in"), (5.5, "track_out"),
           (6, "track_in"), (8, "track_out"), (12, "reacquire"), (30, "track_out"),
           (30.4, "reacquire"), (40, "return")]


def test_mode_runs_under_a_second_are_drawn_in_the_mode_before(fig_mission):
    mission = fig_mission(modes=FLICKER)
    ax = map_figure(mission).axes[0]
    track = one(ax, "track")
    t = mission.t_s("nav")
    x = mission.nav["x_m"].to_numpy()
    segments = track.get_segments()
    assert sum(len(s) - 1 for s in segments) == len(mission.nav) - 1  # every fix drawn once
    starts = [float(t[np.flatnonzero(x == s[0, 0])[0]]) for s in segments]
    colours = [tuple(c) for c in track.get_colors()]
    palette = {m: to_rgba(c) for m, (c, _) in style.mode_styles(
        ["find", "track_in", "track_out", "reacquire", "return"]).items()}
    by_colour = {v: k for k, v in palette.items()}
    drawn = [by_colour[c] for c in colours]
    assert drawn == ["find", "track_in", "track_out", "reacquire", "return"]
    assert starts == [0.0, 6.0, 8.0, 12.0, 40.0]
    # by hand: track_in/out at 4, 4.5, 5 and 5.5 s (0.5 s each) and track_out at 30 s
    # (0.4 s) lasted under 1 s
    notes = ax.get_title(loc="left").splitlines()[-1].split("; ")
    assert "5 behaviours that lasted under 1 s drawn as the behaviour before" in notes
    one_short = fig_mission(modes=[(0, "find"), (4, "track_in"), (4.5, "track_out")])
    assert "1 behaviour that lasted under 1 s drawn as the behaviour before" in \
        map_figure(one_short).axes[0].get_title(loc="left")


def test_lat_lon_tick_labels_when_the_mission_has_an_origin(drawn, fig_mission):
    mission, _, ax = drawn
    ax.figure.canvas.draw()
    lon_axis, lat_axis = one(ax, "lon-axis"), one(ax, "lat-axis")
    frame = LocalFrame(mission.meta.origin.lat, mission.meta.origin.lon)
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    for secondary, along in ((lon_axis, "x"), (lat_axis, "y")):
        axis = secondary.xaxis if along == "x" else secondary.yaxis
        ticks = [float(t.get_text().replace("\N{MINUS SIGN}", "-"))
                 for t in axis.get_ticklabels() if t.get_text()]
        assert len(ticks) >= 2
        for value, position in zip(ticks, axis.get_ticklocs(), strict=False):
            assert value == pytest.approx(position, abs=1e-12)
        metres = secondary._functions[1](np.array(ticks))  # where each label sits on the map
        lat, lon = frame.to_latlon(metres if along == "x" else np.full(len(ticks), cx),
                                   np.full(len(ticks), cy) if along == "x" else metres)
        assert (lon if along == "x" else lat) == pytest.approx(ticks, abs=1e-7)  # < 1 cm
    assert "longitude" in lon_axis.get_xlabel() and "latitude" in lat_axis.get_ylabel()
    local = Mission.build("local", nav=mission.nav)
    assert not gid(map_figure(local).axes[0], "lon-axis")


def test_a_short_first_run_joins_the_run_after_it():
    t = np.arange(0.0, 4.0, 0.1)
    keys = np.array(["a"] * 3 + ["b"] * 20 + ["c"] * 5 + ["b"] * 12, dtype=object)
    runs, merged = drawn_runs(keys, t)
    assert runs == [(0, 39, "b")] and merged == 2  # a (0.3 s) and c (0.5 s) drawn as b


def stroke_pixels(ax, prefix=""):
    """Display points every half pixel along the track's polylines and the SIZ box outline
    (closed), from their data vertices."""
    lines = [*one(ax, prefix + "track").get_segments()]
    lines += [np.vstack([p.get_xy(), p.get_xy()[:1]]) for p in gid(ax, prefix + "siz-box")]
    out = []
    for vertices in lines:
        px = ax.transData.transform(np.asarray(vertices, float))
        for a, b in itertools.pairwise(px):
            n = max(2, int(np.hypot(*(b - a)) * 2) + 1)
            out.append(a + np.linspace(0, 1, n)[:, None] * (b - a))
    return np.vstack(out) if out else np.empty((0, 2))


# LCDPs beside a track that turns between them and a box whose corners lie next to them
# (as the loops of a real mission put them), on the plain map and on the cluster's map
@pytest.mark.parametrize("prefix", ["", "zoom-"])
def test_no_lcdp_number_is_crossed_by_the_track_or_the_box(cluster, prefix):
    fig = cluster[2]
    ax = fig.axes[2] if prefix else fig.axes[0]
    labels = one(ax, f"{prefix}lcdp-labels")
    strokes = stroke_pixels(ax, prefix)
    assert len(labels.extents)
    for extent in labels.extents:
        assert not covers_point(extent, strokes), extent


def test_no_lcdp_number_of_the_plain_map_is_crossed_by_the_track_or_the_box(drawn):
    ax = drawn[2]
    labels = lcdp_labels(ax)
    strokes = stroke_pixels(ax)
    for extent in labels.extents:
        assert not covers_point(extent, strokes), extent


SCI = Path(__file__).resolve().parents[3] / "data_samples" / "sci_mission"


def test_the_numbers_of_the_sci_sample_are_clear_of_the_arrows_heads_track_and_box():
    mission = ingest(SCI, None).mission
    ax = map_figure(mission, declare(mission)).axes[0]
    labels = lcdp_labels(ax)
    assert len(labels.placed) == 8
    strokes = stroke_pixels(ax)
    for extent in labels.extents:
        assert not covers_point(extent, strokes), extent  # numbers 5, 7 and 8 were
    q = one(ax, "flow-arrows")
    half = q.width * ax.bbox.width * q.headwidth / 2  # the head's half width, pixels
    tails, tips = np.column_stack([q.X, q.Y]), np.column_stack([q.X, q.Y]) + np.column_stack(
        [q.U, q.V]) / q.scale
    for extent in labels.extents:
        x0, y0, x1, y1 = extent
        for tail, tip in zip(tails, tips, strict=True):
            a, b = ax.transData.transform([tail, tip])
            points = a + np.linspace(0, 1, 200)[:, None] * (b - a)
            near = (x0 - half < points[:, 0]) & (points[:, 0] < x1 + half) & \
                (y0 - half < points[:, 1]) & (points[:, 1] < y1 + half)
            assert not near.any(), (extent, tail)


def test_a_number_with_no_free_spot_may_lie_on_the_track_rather_than_be_left_out():
    mission = ingest(SCI.parent / "duck_mission.mcap", None).mission
    ax = map_figure(mission, declare(mission)).axes[0]
    labels = lcdp_labels(ax)
    assert sorted(labels.placed) == list(range(7))  # 6 crosses the track, no marker or arrow
    markers = marker_extents(ax)
    for extent in labels.extents:
        assert not hits_box(extent, markers)
        assert not covers_point(extent, arrow_pixels(ax))
