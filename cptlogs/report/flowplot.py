"""Flow against time (the paper's Fig. 5): speed and direction of the measured current,
with the range of the speed printed, as the paper does ("varying in [0.86, 1.17] m/s")."""

import numpy as np
from matplotlib.figure import Figure

from cptlogs.dataset import Mission
from cptlogs.report import style
from cptlogs.report.errors import ReportError


def flow_figure(mission: Mission, size_in: tuple[float, float] = (9.0, 5.5)) -> Figure:
    """Two panels over time (s since t0): flow speed (m/s) with its range, and the
    direction the water flows toward (degrees clockwise from north, dots: it wraps at
    360).  Needs a flow stream (:class:`ReportError`)."""
    if mission.table_or_none("flow") is None:
        raise ReportError(f"mission {mission.meta.mission_id!r} has no flow stream: "
                          "nothing to plot against time")
    t = mission.t_s("flow")
    polar = mission.flow_polar()
    speed = polar["speed_mps"].to_numpy(float)
    direction = polar["direction_deg"].to_numpy(float)
    fig = style.new_figure(*size_in)
    ax_speed, ax_dir = fig.subplots(2, 1, sharex=True)
    ax_speed.plot(t, speed, color=style.OKABE_ITO["blue"], lw=1.0, gid="speed")
    lo, hi = np.nanmin(speed), np.nanmax(speed)
    for value in (lo, hi):
        ax_speed.axhline(value, color="0.5", lw=0.7, ls="--")
    ax_speed.set_ylabel("speed (m/s)")
    ax_speed.set_title(f"mission {mission.meta.mission_id}: flow speed in "
                       f"[{lo:.2f}, {hi:.2f}] m/s for t in [{t[0]:.2f}, {t[-1]:.2f}] s "
                       f"({len(t)} samples)", fontsize=9, loc="left")
    ax_dir.scatter(t, direction, s=4, color=style.OKABE_ITO["vermillion"], linewidths=0,
                   gid="direction")
    ax_dir.set_ylim(0, 360)
    ax_dir.set_yticks([0, 90, 180, 270, 360], ["0 N", "90 E", "180 S", "270 W", "360 N"])
    ax_dir.set_ylabel("flows toward (deg from north)")
    ax_dir.set_xlabel(style.time_label(mission))
    for ax in (ax_speed, ax_dir):
        ax.grid(True, lw=0.4, alpha=0.4)
    return fig
