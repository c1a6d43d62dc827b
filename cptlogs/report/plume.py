"""The plume at one instant of a simulated mission (the paper's Fig. 4): filaments, the
concentration field, the vehicle and its track so far, the flow it measured, the source;
and an animated GIF of those frames over a time range.

The simulator writes the filament snapshots as ``filaments.parquet`` in the mission
directory (``docs/simulator.md``: columns ``t_s``, ``x_m``, ``y_m``, ``r_m``, one row per
live filament per snapshot).  cptlogs does not import the simulator, so the
concentration field is computed by the caller (``cli/sim_results.py`` uses the
simulator's own concentration) and passed in as a :class:`ConcentrationField`.
The simulator does not record its flow field; the arrow is the flow measured at the
vehicle, and the title says so.
"""

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
from matplotlib.axes import Axes
from matplotlib.collections import EllipseCollection
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

from cptlogs.atomic import atomic_file
from cptlogs.dataset import Mission
from cptlogs.report import layers, style
from cptlogs.report.errors import ReportError
from cptlogs.report.mapplot import modes_at_nav

SNAPSHOT_COLUMNS = ("t_s", "x_m", "y_m", "r_m")
MAX_FRAMES = 600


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
        raise ReportError(f"{path.parent} has no filament snapshots ({path.name}): simulate "
                          "it with cptlogs sim run --snapshots EVERY_S")
    try:
        table = pq.read_table(path).to_pandas()
    except (OSError, pa.ArrowException) as err:
        raise ReportError(f"{path}: cannot read Parquet: {err}") from err
    missing = [c for c in SNAPSHOT_COLUMNS if c not in table.columns]
    if missing or table.empty:
        raise ReportError(f"{path}: not filament snapshots (columns {SNAPSHOT_COLUMNS}, "
                          "at least one row)")
    return table


def snapshot_at(filaments: pd.DataFrame, t_s: float) -> tuple[float, pd.DataFrame]:
    """The snapshot nearest ``t_s`` (s): its time and its filaments; :class:`ReportError`
    when ``t_s`` is more than one snapshot interval outside the snapshots."""
    times = np.unique(filaments["t_s"].to_numpy(float))
    step = float(np.median(np.diff(times))) if len(times) > 1 else 0.0
    if not times[0] - step <= t_s <= times[-1] + step:
        raise ReportError(f"--t {t_s:g} s is outside the snapshots "
                          f"({times[0]:g} .. {times[-1]:g} s)")
    nearest = float(times[np.argmin(np.abs(times - t_s))])
    return nearest, filaments[filaments["t_s"] == nearest]


def plume_extent(mission: Mission, filaments: pd.DataFrame, pad_m: float = 3.0
                 ) -> tuple[float, float, float, float]:
    """``(x0, x1, y0, y1)`` (m) holding every snapshot's filaments, the track and the
    source: the same frame for every time of an animation."""
    xs = [filaments["x_m"].to_numpy(float)]
    ys = [filaments["y_m"].to_numpy(float)]
    if mission.table_or_none("nav") is not None:
        xs.append(mission.nav["x_m"].to_numpy(float))
        ys.append(mission.nav["y_m"].to_numpy(float))
    source = layers.source_xy(mission)
    if source is not None:
        xs.append(np.array([source[0]]))
        ys.append(np.array([source[1]]))
    x, y = np.concatenate(xs), np.concatenate(ys)
    return (float(np.nanmin(x)) - pad_m, float(np.nanmax(x)) + pad_m,
            float(np.nanmin(y)) - pad_m, float(np.nanmax(y)) + pad_m)


def plume_figure(mission: Mission, filaments: pd.DataFrame, t_s: float,
                 field: ConcentrationField | FieldMaker | None = None,
                 extent: tuple[float, float, float, float] | None = None,
                 size_in: tuple[float, float] = (10.0, 6.0)) -> Figure:
    """The plume at the snapshot nearest ``t_s``: filaments as circles of their radius
    (gid ``filaments``), the concentration field when given (or made by a
    :data:`FieldMaker`), the track up to then, the vehicle with its measured flow, the
    true source.  ``extent`` defaults to :func:`plume_extent`."""
    t_snap, frame = snapshot_at(filaments, t_s)
    extent = extent or plume_extent(mission, filaments)
    if callable(field):
        field = field(frame, t_snap)
    fig = style.new_figure(*size_in)
    ax = fig.add_subplot()
    if field is not None:
        _draw_field(fig, ax, field)
    ax.add_collection(EllipseCollection(
        2 * frame["r_m"].to_numpy(float), 2 * frame["r_m"].to_numpy(float), 0.0, units="xy",
        offsets=frame[["x_m", "y_m"]].to_numpy(float), offset_transform=ax.transData,
        facecolors="none", edgecolors="black", linewidths=0.5, gid="filaments", zorder=3))
    notes = _draw_vehicle(ax, mission, t_snap)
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


def _draw_vehicle(ax: Axes, mission: Mission, t_s: float) -> list[str]:
    if mission.table_or_none("nav") is None:
        return ["no nav stream: no vehicle"]
    t_nav = mission.t_s("nav")
    before = t_nav <= t_s
    ax.plot(mission.nav["x_m"][before], mission.nav["y_m"][before], color="0.4", lw=0.8,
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
        ax.quiver([x], [y], [east], [north], angles="xy", scale_units="xy", scale=0.2,
                  color=style.OKABE_ITO["blue"], width=0.004, zorder=5,
                  label=f"flow measured at the vehicle ({np.hypot(east, north):.2f} m/s)",
                  gid="flow-at-vehicle")
        notes.append("arrow: flow measured at the vehicle, 5 m per m/s (the simulator does "
                     "not record its flow field)")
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
                          "or pass a larger --every")
    return chosen


def animate_plume(mission: Mission, filaments: pd.DataFrame, times: Sequence[float],
                  path: Path | str, field: FieldMaker | None = None, fps: float = 5.0,
                  dpi: float = 60, force: bool = False) -> Path:
    """An animated GIF of :func:`plume_figure` at ``times`` (s), written atomically with
    Pillow (a matplotlib dependency); an existing ``path`` needs ``force``."""
    from PIL import Image

    path = Path(path)
    extent = plume_extent(mission, filaments)
    frames = []
    for t in times:
        fig = plume_figure(mission, filaments, t, field, extent)
        fig.set_dpi(dpi)
        fig.canvas.draw()
        rgba = Image.frombuffer("RGBA", fig.canvas.get_width_height(),
                                fig.canvas.buffer_rgba(), "raw", "RGBA", 0, 1)
        frames.append(rgba.convert("RGB").quantize(colors=128))
    with atomic_file(path, force=force) as tmp:
        frames[0].save(tmp, format="GIF", save_all=True, append_images=frames[1:],
                       duration=round(1000 / fps), loop=0)
    return path
