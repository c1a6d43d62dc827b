"""The mission map (the paper's Fig. 1 and 4): the track coloured by behaviour, odor hits,
numbered LCDPs, the SIZ box and the declared source, the true source with its 10 m
validity circle, measured flow arrows along the track, start and end, a scale bar.

:func:`map_figure` draws it from a mission and, optionally, a
:class:`~cptlogs.replay.declare.Declaration`; a layer whose data the mission lacks
(behaviour, chem, flow, source) is left out and the title says so.
"""

import math
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Polygon, Rectangle
from matplotlib.ticker import ScalarFormatter

from cptlogs.dataset import Mission
from cptlogs.evaluation.table2 import VALID_RADIUS_M
from cptlogs.geo import LocalFrame
from cptlogs.humanfmt import count
from cptlogs.replay.declare import Declaration, shown_box, siz_box_corners
from cptlogs.replay.lcdp import REQUIRED_STREAMS
from cptlogs.report import layers, style
from cptlogs.report.errors import ReportError

N_ARROWS = 30
"""Flow arrows drawn along the track, evenly spaced in time."""
MIN_RUN_S = 1.0
"""Behaviour-mode runs shorter than this (s) are drawn in the mode of the run before them
(a vehicle switching track_in/track_out every 10 ms would draw no visible line)."""
BOX_MIN_STARS, BOX_STARS = 1.5, 4.0
"""A SIZ box under ``BOX_MIN_STARS`` declared-source stars across in the zoom (hidden by
the markers on it) is zoomed in on, to ``BOX_STARS`` stars across."""
STAR_PT = 15.0
"""The declared source's star (points)."""
ARROW_SHARE = 0.05
"""A flow arrow of the median speed is this fraction of the map's larger side."""
UNKNOWN_MODE = "(before the first mode)"


def map_figure(mission: Mission, result: Declaration | None = None, *,
               max_hits: int = layers.MAX_HITS, n_arrows: int = N_ARROWS,
               size_in: tuple[float, float] = (11.0, 7.0)) -> Figure:
    """The map of ``mission`` in local x/y metres, equal axes; ``result`` adds the LCDPs,
    the SIZ box and the declared source.  Needs a nav stream (:class:`ReportError`).

    The map is the first axes; the legend sits to its right, above a zoom on the LCDPs
    around the declaration when they cover a small part of the map.
    """
    if mission.table_or_none("nav") is None:
        raise ReportError(f"mission {mission.meta.mission_id!r} has no nav stream: "
                          "a map needs the vehicle's positions")
    fig = style.new_figure(*size_in)
    grid = fig.add_gridspec(2, 2, width_ratios=(2.3, 1))
    ax = fig.add_subplot(grid[:, 0])
    x, y = (mission.table("nav")[c].to_numpy(float) for c in ("x_m", "y_m"))
    notes = draw_layers(ax, mission, result, max_hits)
    notes += draw_flow_arrows(ax, mission, n_arrows)
    _finish(ax, mission, max(np.ptp(x), np.ptp(y)))
    add_latlon_axes(ax, mission)
    region = zoom_region(mission, result)
    legend_ax = fig.add_subplot(grid[:, 1] if region is None else grid[0, 1])
    legend_ax.axis("off")
    legend_ax.legend(*ax.get_legend_handles_labels(), loc="upper left", fontsize=8,
                     frameon=False, borderaxespad=0)
    ax.set_title(_title(mission, result, notes), fontsize=9, loc="left")
    if region is not None and result is not None:
        _draw_zoom(fig.add_subplot(grid[1, 1]), ax, mission, result, region, max_hits)
    return fig


def draw_layers(ax: Axes, mission: Mission, result: Declaration | None,
                max_hits: int = layers.MAX_HITS) -> list[str]:
    """Track, hits, the declaration's layers and the true source on ``ax``; returns notes
    naming the layers the mission cannot give."""
    notes = draw_track(ax, mission)
    if mission.table_or_none("chem") is not None:
        threshold = mission.meta.chem.threshold if result is None else result.threshold
        layers.draw_hits(ax, *layers.hit_positions(mission, threshold), max_hits)
    else:
        notes.append("no chem stream: no hits")
    if result is not None:
        _draw_declaration(ax, result)
    elif all(mission.table_or_none(s) is not None for s in REQUIRED_STREAMS):
        notes.append("not replayed")
    else:
        notes.append("no declaration (needs chem, nav and flow)")
    if not layers.draw_source(ax, mission):
        notes.append("true source unknown")
    return notes


def zoom_region(mission: Mission, result: Declaration | None) -> tuple[float, ...] | None:
    """``(x0, x1, y0, y1)`` (m) around the declaration: the SIZ box, the declared source,
    the true source and the LCDPs within 10 m of the box; ``None`` when that covers a
    third of the map or more (the map shows it well enough)."""
    if result is None or (box := shown_box(result)) is None:
        return None
    corners = siz_box_corners(result.lcdps.iloc[box])
    centre = corners.mean(axis=0)
    lcdps = result.lcdps[["x_m", "y_m"]].to_numpy(float)
    near = np.hypot(*(lcdps - centre).T) < VALID_RADIUS_M
    points = [corners, lcdps[near]]
    if result.declared:
        points.append(np.array([[result.x_m, result.y_m]]))
    source = layers.source_xy(mission)
    if source is not None and math.dist(source, centre) < VALID_RADIUS_M:
        points.append(np.array([source]))
    xy = np.vstack(points)
    half = max(np.ptp(xy[:, 0]), np.ptp(xy[:, 1]), 4.0) / 2 + 1.5
    cx, cy = (xy.max(axis=0) + xy.min(axis=0)) / 2
    span = max(np.ptp(mission.table("nav")["x_m"]), np.ptp(mission.table("nav")["y_m"]))
    if 2 * half >= span / 3:
        return None
    return cx - half, cx + half, cy - half, cy + half


def box_region(region: tuple[float, ...], corners: np.ndarray,
               side_pt: float) -> tuple[float, ...]:
    """``region`` (a zoom of ``side_pt`` points across), or, when the SIZ box (``corners``)
    would be under :data:`BOX_MIN_STARS` stars across in it, a square around the box
    that shows it :data:`BOX_STARS` stars across (LCDPs and sources farther out are then
    outside the zoom)."""
    x0, x1 = region[:2]
    box_m = max(np.ptp(corners[:, 0]), np.ptp(corners[:, 1]))
    if box_m * side_pt / (x1 - x0) >= BOX_MIN_STARS * STAR_PT or not box_m > 0:
        return region
    half = box_m * side_pt / (BOX_STARS * STAR_PT) / 2
    cx, cy = corners.mean(axis=0)
    return cx - half, cx + half, cy - half, cy + half


def _draw_zoom(zax: Axes, ax: Axes, mission: Mission, result: Declaration,
               region: tuple[float, ...], max_hits: int) -> None:
    draw_layers(zax, mission, result, max_hits)
    for artist in zax.findobj(lambda a: a.get_gid() is not None):
        artist.set_gid(f"zoom-{artist.get_gid()}")  # ids stay unique in an SVG
    zax.set_aspect("equal", adjustable="box")
    zax.tick_params(labelsize=7)
    zax.set_xlabel("x (m)", fontsize=8)
    zax.set_ylabel("y (m)", fontsize=8)
    zax.grid(True, lw=0.4, alpha=0.4)
    zax.set_xlim(*region[:2])
    zax.set_ylim(*region[2:])
    fig, engine = zax.figure, zax.figure.get_layout_engine()
    if not isinstance(fig, Figure) or engine is None:
        raise ValueError("the zoom's axes are not on a laid-out figure of their own")
    engine.execute(fig)
    position = zax.get_position()  # a square: the region is one, the aspect equal
    side_pt = 72 * min(position.width * fig.get_figwidth(),
                       position.height * fig.get_figheight())
    shown = box_region(region, siz_box_corners(result.lcdps.iloc[shown_box(result)]), side_pt)
    zax.set_title(f"zoom on the {'declaration' if shown == region else 'SIZ box'} "
                  "(dotted frame)", fontsize=8, loc="left")
    x0, x1, y0, y1 = shown
    zax.set_xlim(x0, x1)
    zax.set_ylim(y0, y1)
    layers.add_scale_bar(zax, x1 - x0)
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ls=":", lw=1, ec="0.3",
                           gid="zoom-frame", zorder=layers.Z_LABELS + 1))


def draw_track(ax: Axes, mission: Mission) -> list[str]:
    """The track as one :class:`LineCollection` (gid ``track``), one polyline per run of
    the same behaviour mode (runs under :data:`MIN_RUN_S` drawn in the mode before them),
    with start and end markers; returns notes for the title."""
    x, y = (mission.table("nav")[c].to_numpy(float) for c in ("x_m", "y_m"))
    modes = modes_at_nav(mission)
    styles = style.mode_styles(modes) if modes is not None else {}
    keys = modes if modes is not None else np.zeros(len(x), dtype=object)
    runs, merged = drawn_runs(keys, mission.t_s("nav"))
    segments = [np.column_stack([x[a:b + 1], y[a:b + 1]]) for a, b, _ in runs]
    drawn = [k for _, _, k in runs] if modes is not None else [None] * len(runs)
    colors = [styles[k][0] if k is not None else style.NO_MODE_COLOR for k in drawn]
    lines = [styles[k][1] if k is not None else "solid" for k in drawn]
    ax.add_collection(LineCollection(segments, colors=colors, linestyles=lines, linewidths=1.3,
                                     gid="track", zorder=layers.Z_TRACK), autolim=True)
    handles = [Line2D([], [], color=c, ls=s, lw=1.6, label=f"track: {m}")
               for m, (c, s) in styles.items() if m in drawn] or \
        [Line2D([], [], color=style.NO_MODE_COLOR, lw=1.6, label="track")]
    for handle in handles:
        ax.add_line(handle)
    ax.plot(x[0], y[0], marker="^", ms=12, color="white", mec="black", ls="none",
            label="start", gid="start", zorder=layers.Z_MARKERS)
    ax.plot(x[-1], y[-1], marker="s", ms=6, color="black", ls="none", label="end", gid="end",
            zorder=layers.Z_MARKERS)
    if modes is None:
        return ["no behaviour log"]
    return [f"{count(merged, 'behaviour')} that lasted under {MIN_RUN_S:g} s drawn as the "
            "behaviour before"] if merged else []


def modes_at_nav(mission: Mission) -> np.ndarray | None:
    """The behaviour mode in force at each nav sample (``None`` without a behaviour log)."""
    if mission.table_or_none("behavior") is None:
        return None
    index = np.searchsorted(mission.t_s("behavior"), mission.t_s("nav"), side="right") - 1
    names = mission.table("behavior")["mode"].to_numpy(dtype=object)
    return np.where(index >= 0, names[np.maximum(index, 0)], UNKNOWN_MODE)


def drawn_runs(keys: np.ndarray, t_s: np.ndarray,
               min_s: float = MIN_RUN_S) -> tuple[list[tuple[int, int, Any]], int]:
    """``(first, last, key)`` of each run of equal ``keys`` as the track draws them
    (sample indices, sharing the boundary sample with the next run so the polylines
    join); a run lasting under ``min_s`` seconds (``t_s``) joins the run before it (the
    first run joins the one after), and runs of one key that then meet become one.  Also
    returns how many runs were joined into another key's run."""
    if len(keys) < 2:
        return [], 0
    starts = np.flatnonzero(np.r_[True, keys[1:] != keys[:-1]])
    ends = np.r_[starts[1:], len(keys) - 1]
    runs: list[list] = []
    merged = 0
    for a, b in zip(starts.tolist(), ends.tolist(), strict=True):
        if b <= a:
            continue
        short = t_s[b] - t_s[a] < min_s
        if len(runs) == 1 and not short and t_s[runs[0][1]] - t_s[0] < min_s:
            merged += runs[0][2] != keys[a]
            runs[0][1:] = [b, keys[a]]
        elif runs and (short or runs[-1][2] == keys[a]):
            merged += runs[-1][2] != keys[a]
            runs[-1][1] = b
        else:
            runs.append([a, b, keys[a]])
    return [(a, b, k) for a, b, k in runs], merged


def draw_flow_arrows(ax: Axes, mission: Mission, n_arrows: int = N_ARROWS) -> list[str]:
    """Measured flow as ``n_arrows`` arrows (gid ``flow-arrows``) at the vehicle's position,
    evenly spaced over the time nav and flow overlap, their tips inside the map; returns
    notes for the title."""
    if mission.table_or_none("flow") is None:
        return ["no flow stream: no arrows"]
    t_nav, t_flow = mission.t_s("nav"), mission.t_s("flow")
    start, end = max(t_nav[0], t_flow[0]), min(t_nav[-1], t_flow[-1])
    if end < start or n_arrows < 1:
        return ["flow and nav do not overlap: no arrows"]
    t = np.linspace(start, end, n_arrows)
    px, py = mission.position_at(t)
    east, north = mission.flow_at(t)
    median = float(np.median(np.hypot(east, north)))
    span = max(np.ptp(mission.table("nav")["x_m"]), np.ptp(mission.table("nav")["y_m"]), 1.0)
    ref = style.nice_length(5 * median * (1 + 1e-6)) if median > 0 else 1.0
    scale = (median or 1.0) / (ARROW_SHARE * span)
    arrows = ax.quiver(px, py, east, north, angles="xy", scale_units="xy", scale=scale,
                       color=style.FLOW_COLOR, width=0.003, zorder=layers.Z_ARROWS)
    tips = np.column_stack([px + east / scale, py + north / scale])
    ax.update_datalim(tips[np.isfinite(tips).all(axis=1)])
    key = ax.quiverkey(arrows, 0.02, 0.03, ref, f"flow {ref:g} m/s", labelpos="E",
                       coordinates="axes", fontproperties={"size": 8})
    arrows.set_gid("flow-arrows")
    key.set_gid("flow-key")
    return []


def box_members(result: Declaration, k: int) -> list[int]:
    """Indices of the LCDPs forming the SIZ box of evaluation ``k``, in time order, as the
    evaluation gives them (``box_members``)."""
    return sorted(int(i) for i in result.lcdps["box_members"].iloc[k])


def _draw_declaration(ax: Axes, result: Declaration) -> None:
    box = shown_box(result)
    first = box_members(result, box) if box is not None else []
    if result.method.per_lcdp:  # a method without LCDPs (likelihood) draws none
        layers.draw_lcdps(ax, result.lcdps, result.n_lcdps_seen if result.declared else None,
                          first)
    if box is not None:
        row = result.lcdps.iloc[box]
        label = (f"SIZ box at LCDP {box + 1} (R {row['r_m']:.1f} m)" if result.declared else
                 f"smallest SIZ box, LCDP {box + 1} (R {row['r_m']:.1f} m > eps)")
        ax.add_patch(Polygon(siz_box_corners(row), closed=True, fill=False, lw=1.8,
                             ec=style.BOX_COLOR, ls="solid" if result.declared else "--",
                             label=label, gid="siz-box", zorder=layers.Z_BOX))
    if result.x_m is not None and result.y_m is not None:  # declared
        ax.plot(result.x_m, result.y_m, marker="*", ms=STAR_PT, color=style.DECLARED_COLOR,
                mec="black", mew=0.6, ls="none", label="declared source", gid="declared",
                zorder=layers.Z_DECLARED)


def _finish(ax: Axes, mission: Mission, span_m: float) -> None:
    if span_m < 1.0:  # a track of one spot: show 10 m around it
        nav = mission.table("nav")
        x, y = float(nav["x_m"].iloc[0]), float(nav["y_m"].iloc[0])
        ax.update_datalim([(x - 5, y - 5), (x + 5, y + 5)])
        span_m = 10.0
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    frame = "of the origin" if mission.meta.origin is not None else "in the local frame"
    ax.set_xlabel(f"x (m east {frame})")
    ax.set_ylabel(f"y (m north {frame})")
    ax.grid(True, lw=0.4, alpha=0.4)
    layers.add_scale_bar(ax, span_m)


def add_latlon_axes(ax: Axes, mission: Mission) -> None:
    """Longitude above and latitude right of the map (secondary axes, gids ``lon-axis``
    and ``lat-axis``) when the mission has an origin: the projection of the map's centre
    line (docs/dataset.md), linear over the map (exact at its centre)."""
    origin = mission.meta.origin
    if origin is None:
        return
    frame = LocalFrame(origin.lat, origin.lon)
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    step = max(x1 - x0, y1 - y0, 1.0)
    lat, lon = frame.to_latlon([cx, cx + step, cx], [cy, cy, cy + step])
    per_x = ((lon[1] - lon[0] + 180) % 360 - 180) / step  # across the antimeridian too
    per_y = (lat[2] - lat[0]) / step
    if not all(np.isfinite([per_x, per_y, lat[0], lon[0]])) or 0 in (per_x, per_y):
        return  # e.g. an origin at a pole: no east-west direction to label
    for which, slope, value, centre in (("x", per_x, lon[0], cx), ("y", per_y, lat[0], cy)):
        axis = (ax.secondary_xaxis("top", functions=_linear(centre, value, slope))
                if which == "x" else
                ax.secondary_yaxis("right", functions=_linear(centre, value, slope)))
        axis.set_gid("lon-axis" if which == "x" else "lat-axis")
        formatter = ScalarFormatter(useOffset=False)
        (axis.xaxis if which == "x" else axis.yaxis).set_major_formatter(formatter)
        axis.tick_params(labelsize=7)
        if which == "x":
            axis.set_xlabel("longitude (deg)", fontsize=8)
        else:
            axis.set_ylabel("latitude (deg)", fontsize=8)


def _linear(centre: float, value: float, slope: float):
    return (lambda m: value + (np.asarray(m) - centre) * slope,
            lambda deg: centre + (np.asarray(deg) - value) / slope)


def _title(mission: Mission, result: Declaration | None, notes: list[str]) -> str:
    lines = [f"mission {mission.meta.mission_id}"]
    if result is not None:
        lines[0] += f": {layers.outcome_text(result)}"
        lines.append(layers.params_text(result, mission.meta.chem.units))
    if notes:
        lines.append("; ".join(notes))
    return "\n".join(lines)
