"""The plume at one instant of a simulated mission (the paper's Fig. 4): filaments, the
concentration field, the flow field, the vehicle and its track so far, the flow it
measured, the source; and an animated GIF of those frames over a time range.

The simulator writes the filament snapshots as ``filaments.parquet`` in the mission
directory (``docs/simulator.md``: columns ``t_s``, ``x_m``, ``y_m``, ``r_m``, one row per
live filament per snapshot) and its flow grid at the same times as ``flowfield.parquet``
(:data:`FLOW_COLUMNS`, one row per grid node per snapshot).  cptlogs does not import the
simulator, so the concentration field is computed by the caller (``sim/report.py`` uses
the simulator's own concentration) and passed in as a :class:`ConcentrationField`.
Missions simulated before the flow grid was recorded have no ``flowfield.parquet``: their
only arrow is the flow measured at the vehicle, and the title says so.
"""

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import EllipseCollection
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

from cptlogs.dataset import Mission
from cptlogs.files.atomic import atomic_file
from cptlogs.files.outputs import GENERATOR, GIF
from cptlogs.report import layers, style
from cptlogs.report.errors import ReportError
from cptlogs.report.mapplot import modes_at_nav
from cptlogs.report.tables import read_table

SNAPSHOT_COLUMNS = ("t_s", "x_m", "y_m", "r_m")
FLOW_COLUMNS = ("t_s", "x_m", "y_m", "east_mps", "north_mps")
"""The columns of ``flowfield.parquet``: time (s), node position (m), velocity (m/s)."""
SNAPSHOT_OPTION = "snapshot_every_s"
"""The parameter of a simulated run that writes the snapshots (``cptlogs.sim.run.run``'s): the
``option`` of the error for a mission without them."""
MAX_FRAMES = 600
"""The most frames an animation takes."""
MAX_ARROWS_ACROSS = 12
"""Flow-field arrows along the frame's longer side at most: every k-th grid node is drawn."""
ARROW_SHARE = 0.8
"""An arrow of the median flow speed is this share of the spacing of the drawn nodes."""
FIELD_ARROW_COLOR = "#8a8a8a"
"""Lighter than the track, so the plume and the vehicle stay in front."""
VEHICLE_SCALE_MPS_PER_M = 0.2
"""Without a flow field, the vehicle's flow arrow is 5 m long per m/s."""


@dataclass(frozen=True)
class ConcentrationField:
    """Concentration ``c`` (``units``, shape ``len(y_m) x len(x_m)``) on a grid of cell
    centres ``x_m``, ``y_m`` (m); ``hit_level`` is the concentration that reads as the
    hit threshold."""

    x_m: np.ndarray
    y_m: np.ndarray
    c: np.ndarray
    hit_level: float
    units: str = "units/m³"


FieldMaker = Callable[[pd.DataFrame, float], ConcentrationField]
"""``(filaments of one snapshot, its time s) -> ConcentrationField``."""


def read_snapshots(path: Path | str) -> pd.DataFrame:
    """The filament snapshots of a simulated mission (``MISSION/filaments.parquet``)."""
    path = Path(path)
    if not path.is_file():
        raise ReportError(f"{path.parent} has no filament snapshots ({path.name}): plume "
                          "figures need a mission simulated with snapshots",
                          option=SNAPSHOT_OPTION)
    return read_table(path, SNAPSHOT_COLUMNS, "filament snapshots", min_rows=1)


def read_flowfield(path: Path | str) -> pd.DataFrame | None:
    """The flow-grid snapshots of a simulated mission (``MISSION/flowfield.parquet``), or
    ``None`` when there is no such file (missions simulated before it was recorded)."""
    path = Path(path)
    if not path.exists():
        return None
    return read_table(path, FLOW_COLUMNS, "flow-field snapshots", min_rows=1)


def snapshot_at(filaments: pd.DataFrame, t_s: float) -> tuple[float, pd.DataFrame]:
    """The snapshot nearest ``t_s`` (s): its time and its filaments; :class:`ReportError`
    when ``t_s`` is more than one snapshot interval outside the snapshots."""
    times = np.unique(filaments["t_s"].to_numpy(float))
    step = float(np.median(np.diff(times))) if len(times) > 1 else 0.0
    if not times[0] - step <= t_s <= times[-1] + step:
        raise ReportError(f"time {t_s:g} s is outside the snapshots "
                          f"({times[0]:g} .. {times[-1]:g} s)", option="t")
    nearest = float(times[np.argmin(np.abs(times - t_s))])
    return nearest, filaments[filaments["t_s"] == nearest]


def plume_extent(mission: Mission, filaments: pd.DataFrame, pad_m: float = 3.0
                 ) -> tuple[float, float, float, float]:
    """``(x0, x1, y0, y1)`` (m) holding every snapshot's filaments, the track and the
    source: the same frame for every time of an animation."""
    xs = [filaments["x_m"].to_numpy(float)]
    ys = [filaments["y_m"].to_numpy(float)]
    if mission.table_or_none("nav") is not None:
        xs.append(mission.table("nav")["x_m"].to_numpy(float))
        ys.append(mission.table("nav")["y_m"].to_numpy(float))
    source = layers.source_xy(mission)
    if source is not None:
        xs.append(np.array([source[0]]))
        ys.append(np.array([source[1]]))
    x, y = np.concatenate(xs), np.concatenate(ys)
    return (float(np.nanmin(x)) - pad_m, float(np.nanmax(x)) + pad_m,
            float(np.nanmin(y)) - pad_m, float(np.nanmax(y)) + pad_m)


@dataclass(frozen=True)
class ArrowLayout:
    """How the flow field is drawn in a frame: an arrow at every ``stride``-th grid node
    along x and y (counted from the grid's first node ``x0_m``, ``y0_m``; nodes ``dx_m``,
    ``dy_m`` apart), ``scale`` m/s per metre of arrow, a key arrow of ``key_mps``."""

    stride: int
    x0_m: float
    y0_m: float
    dx_m: float
    dy_m: float
    scale: float
    key_mps: float


def arrow_layout(flow: pd.DataFrame, extent: tuple[float, float, float, float]
                 ) -> ArrowLayout:
    """The :class:`ArrowLayout` of the flow snapshots ``flow`` in the frame ``extent`` (m):
    at most :data:`MAX_ARROWS_ACROSS` arrows along its longer side; an arrow of the median
    speed (over all snapshots, so every frame of an animation has the same scale) is
    :data:`ARROW_SHARE` of the spacing of the drawn nodes."""
    xs, ys = (np.unique(flow[c].to_numpy(float)) for c in ("x_m", "y_m"))
    dx = float(np.diff(xs).min()) if len(xs) > 1 else 1.0
    dy = float(np.diff(ys).min()) if len(ys) > 1 else 1.0
    longer = max(extent[1] - extent[0], extent[3] - extent[2])
    stride = max(1, math.ceil(longer / (MAX_ARROWS_ACROSS * max(dx, dy)) - 1e-9))
    median = float(np.median(np.hypot(flow["east_mps"], flow["north_mps"])))
    median = median if median > 0 else 1.0
    return ArrowLayout(stride, float(xs[0]), float(ys[0]), dx, dy,
                       scale=median / (ARROW_SHARE * stride * min(dx, dy)),
                       key_mps=style.nice_length(5 * median * (1 + 1e-6)))


def flow_nodes(flow: pd.DataFrame, t_s: float, layout: ArrowLayout,
               extent: tuple[float, float, float, float]) -> tuple[float, pd.DataFrame]:
    """The flow snapshot nearest ``t_s`` (s): its time and the nodes of ``layout`` (every
    ``stride``-th) inside ``extent``."""
    times = np.unique(flow["t_s"].to_numpy(float))
    t_flow = float(times[np.argmin(np.abs(times - t_s))])
    nodes = flow[flow["t_s"] == t_flow]
    x, y = nodes["x_m"].to_numpy(float), nodes["y_m"].to_numpy(float)
    ix = np.rint((x - layout.x0_m) / layout.dx_m).astype(int)
    iy = np.rint((y - layout.y0_m) / layout.dy_m).astype(int)
    keep = ((ix % layout.stride == 0) & (iy % layout.stride == 0) & (x >= extent[0])
            & (x <= extent[1]) & (y >= extent[2]) & (y <= extent[3]))
    return t_flow, nodes[keep]


def plume_figure(mission: Mission, filaments: pd.DataFrame, t_s: float,
                 field: ConcentrationField | FieldMaker | None = None,
                 extent: tuple[float, float, float, float] | None = None,
                 size_in: tuple[float, float] = (10.0, 6.0),
                 flow: pd.DataFrame | None = None) -> Figure:
    """The plume at the snapshot nearest ``t_s``: filaments as circles of their radius
    (gid ``filaments``), the concentration field when given (or made by a
    :data:`FieldMaker`), the flow field at the flow snapshot nearest then when ``flow``
    (:func:`read_flowfield`) is given (arrows, gid ``flow-field``, key ``flow-field-key``),
    the track up to then, the vehicle with its measured flow, the true source.
    ``extent`` defaults to :func:`plume_extent`."""
    t_snap, frame = snapshot_at(filaments, t_s)
    extent = extent or plume_extent(mission, filaments)
    if callable(field):
        field = field(frame, t_snap)
    fig = style.new_figure(*size_in)
    # constrained layout lets the title of an equal-aspect axes with a colour bar run off
    # the top; the compressed variant (made for fixed-aspect axes) with a margin does not
    fig.set_layout_engine("compressed", h_pad=0.08)
    ax = fig.add_subplot()
    if field is not None:
        _draw_field(fig, ax, field)
    layout = None if flow is None else arrow_layout(flow, extent)
    notes = [] if layout is None else [_draw_flow_field(ax, flow, t_snap, layout, extent)]
    ax.add_collection(EllipseCollection(
        2 * frame["r_m"].to_numpy(float), 2 * frame["r_m"].to_numpy(float), 0.0, units="xy",
        offsets=frame[["x_m", "y_m"]].to_numpy(float), offset_transform=ax.transData,
        facecolors="none", edgecolors="black", linewidths=0.5, gid="filaments", zorder=3))
    notes += _draw_vehicle(ax, mission, t_snap, layout)
    layers.draw_source(ax, mission)
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (m east)")
    ax.set_ylabel("y (m north)")
    layers.add_scale_bar(ax, extent[1] - extent[0])
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3, fontsize=8,
              frameon=False)
    title = (f"mission {mission.meta.mission_id}: plume at t {t_snap:.1f} s, "
             f"{len(frame)} filaments (circles: their radius)")
    ax.set_title("\n".join([title, *notes]), fontsize=9, loc="left")
    return fig


def _draw_flow_field(ax: Axes, flow: pd.DataFrame, t_s: float, layout: ArrowLayout,
                     extent: tuple[float, float, float, float]) -> str:
    t_flow, nodes = flow_nodes(flow, t_s, layout, extent)
    spacing = f"{layout.stride * layout.dx_m:g} m"
    if layout.dy_m != layout.dx_m:
        spacing += f" x {layout.stride * layout.dy_m:g} m"
    which = "every grid node" if layout.stride == 1 else \
        f"every {_ordinal(layout.stride)} grid node"
    arrows = ax.quiver(nodes["x_m"].to_numpy(float), nodes["y_m"].to_numpy(float),
                       nodes["east_mps"].to_numpy(float), nodes["north_mps"].to_numpy(float),
                       angles="xy", scale_units="xy", scale=layout.scale,
                       color=FIELD_ARROW_COLOR, width=0.002, zorder=2,
                       label=f"flow field at t {t_flow:.1f} s")
    arrows.set_gid("flow-field")  # not a quiver keyword: the key's arrow would share it
    key_share = layout.key_mps / layout.scale / (extent[1] - extent[0])
    key = ax.quiverkey(arrows, 0.995 - key_share, 1.015, layout.key_mps,
                       f"{layout.key_mps:g} m/s", labelpos="W", coordinates="axes",
                       fontproperties={"size": 8})
    key.set_gid("flow-field-key")
    return (f"grey arrows: the simulator's flow field at t {t_flow:.1f} s, {which} "
            f"({spacing} apart)")


def _ordinal(n: int) -> str:
    suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


def _draw_field(fig: Figure, ax: Axes, field: ConcentrationField) -> None:
    c = np.ma.masked_less_equal(field.c, field.hit_level / 100)
    top = float(c.max()) if c.count() else field.hit_level
    mesh = ax.pcolormesh(field.x_m, field.y_m, c, shading="nearest", cmap="viridis",
                         norm=LogNorm(vmin=field.hit_level / 100,
                                      vmax=max(top, field.hit_level)),
                         gid="concentration", zorder=1, rasterized=True)
    bar = fig.colorbar(mesh, ax=ax, shrink=0.75, pad=0.01,
                       label=f"concentration ({field.units}); white line: hit level")
    bar.ax.axhline(field.hit_level, color="white", lw=1.5)


def _draw_vehicle(ax: Axes, mission: Mission, t_s: float, layout: ArrowLayout | None
                  ) -> list[str]:
    if mission.table_or_none("nav") is None:
        return ["no nav stream: no vehicle"]
    t_nav = mission.t_s("nav")
    before = t_nav <= t_s
    nav = mission.table("nav")
    ax.plot(nav["x_m"][before], nav["y_m"][before], color="0.4", lw=0.8,
            label="track so far", gid="track-so-far", zorder=2)
    x, y = (float(v) for v in mission.position_at(t_s))
    ax.plot(x, y, marker="o", ms=8, color=style.OKABE_ITO["vermillion"], mec="black",
            ls="none", label="vehicle", gid="vehicle", zorder=6)
    notes = []
    modes = modes_at_nav(mission)
    if modes is not None and before.any():
        notes.append(f"mode {modes[np.flatnonzero(before)[-1]]}")
    if mission.table_or_none("flow") is not None:
        east, north = (float(v) for v in mission.flow_at(t_s))
        ax.quiver([x], [y], [east], [north], angles="xy", scale_units="xy",
                  scale=VEHICLE_SCALE_MPS_PER_M if layout is None else layout.scale,
                  color=style.OKABE_ITO["blue"], width=0.004, zorder=5,
                  label=f"flow measured at the vehicle ({np.hypot(east, north):.2f} m/s)",
                  gid="flow-at-vehicle")
        notes.append("blue arrow: flow measured at the vehicle, same scale" if layout else
                     "arrow: only the flow measured at the vehicle, 5 m per m/s (no "
                     "flow-field snapshots in this mission)")
    return ["; ".join(notes)] if notes else []


def frame_times(filaments: pd.DataFrame, start_s: float | None = None,
                end_s: float | None = None, every_s: float | None = None) -> np.ndarray:
    """The snapshot times in ``[start_s, end_s]`` (default: all), at least ``every_s``
    apart; :class:`ReportError` when none or more than :data:`MAX_FRAMES`."""
    times = np.unique(filaments["t_s"].to_numpy(float))
    lo = times[0] if start_s is None else start_s
    hi = times[-1] if end_s is None else end_s
    chosen = times[(times >= lo) & (times <= hi)]
    if every_s is not None and len(chosen):
        kept, last = [], -np.inf
        for t in chosen:
            if t - last >= every_s - 1e-9:
                kept.append(t)
                last = t
        chosen = np.array(kept)
    if not len(chosen):
        raise ReportError(f"no snapshot between {lo:g} and {hi:g} s "
                          f"(snapshots {times[0]:g} .. {times[-1]:g} s)")
    if len(chosen) > MAX_FRAMES:
        raise ReportError(f"{len(chosen)} frames: more than {MAX_FRAMES}; narrow the range "
                          "or take frames less often", option="every")
    return chosen


def animate_plume(mission: Mission, filaments: pd.DataFrame, times: Sequence[float] | np.ndarray,
                  path: Path | str, field: FieldMaker | None = None, fps: float = 5.0,
                  dpi: float = 60, force: bool = False,
                  flow: pd.DataFrame | None = None) -> Path:
    """An animated GIF of :func:`plume_figure` at ``times`` (s) (with the flow field of
    ``flow``, when given, in every frame), written atomically with Pillow (a matplotlib
    dependency); an existing ``path`` needs ``force``."""
    from PIL import Image

    path = Path(path)
    extent = plume_extent(mission, filaments)
    frames = []
    for t in times:
        fig = plume_figure(mission, filaments, t, field, extent, flow=flow)
        fig.set_dpi(dpi)
        canvas = fig.canvas
        if not isinstance(canvas, FigureCanvasAgg):
            raise TypeError("a plume frame is drawn on the Agg canvas (style.new_figure)")
        canvas.draw()
        rgba = Image.frombuffer("RGBA", canvas.get_width_height(),
                                canvas.buffer_rgba(), "raw", "RGBA", 0, 1)
        frames.append(rgba.convert("RGB").quantize(colors=128))
    with atomic_file(path, force=force, kind=GIF) as tmp:
        frames[0].save(tmp, format="GIF", save_all=True, append_images=frames[1:],
                       duration=round(1000 / fps), loop=0, comment=GENERATOR.encode())
    return path
