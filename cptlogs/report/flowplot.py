"""Flow against time (the paper's Fig. 5): speed and direction of the measured current,
with the range of the speed printed, as the paper does ("varying in [0.86, 1.17] m/s")."""

import numpy as np
from matplotlib.dates import AutoDateLocator, ConciseDateFormatter
from matplotlib.figure import Figure

from cptlogs.dataset import Mission
from cptlogs.humanfmt import count
from cptlogs.report import style
from cptlogs.report.choices import TIME_AXES
from cptlogs.report.errors import ReportError
from cptlogs.timefmt import series_ns, utc_span

GAP_INTERVALS = 5.0
"""The speed line breaks where samples are more than this many median sample intervals
apart (a 471 s gap in a 1.5 s record is no straight line)."""


def flow_figure(mission: Mission, size_in: tuple[float, float] = (9.0, 5.5),
                time: str = "s") -> Figure:
    """Two panels over time (``time``: ``"s"`` since t0, or ``"utc"`` clock time): flow
    speed (m/s) with its range, broken at gaps (:data:`GAP_INTERVALS`), and the direction
    the water flows toward (degrees clockwise from north, dots: it wraps at 360).  Needs a
    flow stream (:class:`ReportError`)."""
    if time not in TIME_AXES:
        raise ReportError(f"unknown time axis {time!r}: use one of {', '.join(TIME_AXES)}")
    if mission.table_or_none("flow") is None:
        raise ReportError(f"mission {mission.meta.mission_id!r} has no flow stream: "
                          "nothing to plot against time")
    t = mission.t_s("flow")
    polar = mission.flow_polar()
    speed = polar["speed_mps"].to_numpy(float)
    direction = polar["direction_deg"].to_numpy(float)
    x = t if time == "s" else mission.table("flow")["time"].dt.tz_localize(None).to_numpy()
    fig = style.new_figure(*size_in)
    ax_speed, ax_dir = fig.subplots(2, 1, sharex=True)
    breaks = gap_breaks(t)
    ax_speed.plot(np.insert(x, breaks, x[breaks - 1]), np.insert(speed, breaks, np.nan),
                  color=style.OKABE_ITO["blue"], lw=1.0, gid="speed")  # NaN breaks the line
    lo, hi = np.nanmin(speed), np.nanmax(speed)
    for value in (lo, hi):
        ax_speed.axhline(value, color="0.5", lw=0.7, ls="--")
    ax_speed.set_ylabel("speed (m/s)")
    gaps = f", {count(len(breaks), 'gap')} not joined" if len(breaks) else ""
    span = f"t in [{t[0]:.2f}, {t[-1]:.2f}] s" if time == "s" else \
        utc_span(*series_ns(mission.table("flow")["time"].iloc[[0, -1]]))
    ax_speed.set_title(f"mission {mission.meta.mission_id}: flow speed in "
                       f"[{lo:.2f}, {hi:.2f}] m/s for {span} "
                       f"({count(len(t), 'sample')}{gaps})", fontsize=9, loc="left")
    ax_dir.scatter(x, direction, s=4, color=style.OKABE_ITO["vermillion"], linewidths=0,
                   gid="direction")
    ax_dir.set_ylim(0, 360)
    ax_dir.set_yticks([0, 90, 180, 270, 360], ["0 N", "90 E", "180 S", "270 W", "360 N"])
    ax_dir.set_ylabel("flows toward (deg from north)")
    if time == "s":
        ax_dir.set_xlabel(style.time_label(mission))
    else:
        locator = AutoDateLocator()
        ax_dir.xaxis.set_major_locator(locator)
        ax_dir.xaxis.set_major_formatter(ConciseDateFormatter(locator))
        ax_dir.set_xlabel("time (UTC)")
    for ax in (ax_speed, ax_dir):
        ax.grid(True, lw=0.4, alpha=0.4)
    return fig


def gap_breaks(t_s: np.ndarray, intervals: float = GAP_INTERVALS) -> np.ndarray:
    """Indices ``i`` of the samples that follow a gap: ``t_s[i] - t_s[i - 1]`` more than
    ``intervals`` median sample intervals (the median of the positive ones: samples
    sharing a time are no interval)."""
    dt = np.diff(t_s)
    positive = dt[dt > 0]
    if len(positive) < 2:
        return np.empty(0, dtype=int)
    return np.flatnonzero(dt > intervals * np.median(positive)) + 1
