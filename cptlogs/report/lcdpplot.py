"""Odor hits and LCDPs (the paper's Fig. 6) and, under them, the SIZ box diagonal R of
each SIZ_M evaluation against time with the ``eps`` line that declares."""

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from cptlogs.dataset import Mission
from cptlogs.humanfmt import count
from cptlogs.replay.declare import Declaration
from cptlogs.report import layers, style
from cptlogs.report.errors import ReportError


def lcdp_figure(mission: Mission, result: Declaration, max_hits: int = layers.MAX_HITS,
                size_in: tuple[float, float] = (10.0, 8.0)) -> Figure:
    """Top: every odor-hit point and the numbered LCDPs (x/y in m, equal axes) with their
    counts; bottom: R (m) of each evaluation against ``t_eval`` (s), the ``eps`` line and
    the first declaration.  ``result`` comes from
    :func:`~cptlogs.replay.declare.declare` on ``mission`` with ``siz_m`` (another
    method has no R: :class:`ReportError`)."""
    if "r_m" not in result.lcdps:
        raise ReportError(f"the LCDP figure shows SIZ_M's R, and method {result.method.name} "
                          "has none: replay with siz_m")
    fig = style.new_figure(*size_in)
    ax_map, ax_r = fig.subplots(2, 1, height_ratios=(1.6, 1))
    _draw_points(ax_map, mission, result, max_hits)
    draw_r(ax_r, result, mission.meta.chem.units)
    ax_r.set_xlabel(style.time_label(mission))
    return fig


def _draw_points(ax: Axes, mission: Mission, result: Declaration, max_hits: int) -> None:
    layers.draw_hits(ax, *layers.hit_positions(mission, result.threshold), max_hits)
    layers.draw_lcdps(ax, result.lcdps, result.n_lcdps_seen if result.declared else None)
    layers.draw_source(ax, mission)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m east)")
    ax.set_ylabel("y (m north)")
    ax.grid(True, lw=0.4, alpha=0.4)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1), fontsize=8, frameon=False)
    ax.set_title(f"mission {mission.meta.mission_id}: {count(result.n_hits, 'odor-hit point')} "
                 f"and {count(result.n_lcdps, 'LCDP')} (lam {result.lam_s:g} s, threshold "
                 f"{result.threshold:g} {mission.meta.chem.units})", fontsize=9, loc="left")


def draw_r(ax: Axes, result: Declaration, units: str = "") -> None:
    """R of each evaluated LCDP (gid ``r``), the ``eps`` line, the evaluations that
    declare (gid ``declaring``) and the first declaration (``units``: the threshold's)."""
    table = result.lcdps
    evaluated = np.isfinite(table["r_m"].to_numpy(float))
    t, r = table["t_eval_s"][evaluated], table["r_m"][evaluated]
    ax.plot(t, r, marker="o", ms=4, lw=1, color=style.OKABE_ITO["blue"], gid="r",
            label=f"R at each evaluation ({int(evaluated.sum())} of "
                  f"{count(len(table), 'LCDP')})")
    ax.axhline(result.params.eps_m, color=style.OKABE_ITO["vermillion"], ls="--", lw=1.2,
               label=f"eps = {result.params.eps_m:g} m (R <= eps declares)")
    declaring = table["declared"].to_numpy(bool)
    ax.scatter(table["t_eval_s"][declaring], table["r_m"][declaring], s=40, marker="D",
               color=style.OKABE_ITO["vermillion"], zorder=3, gid="declaring",
               label=f"R <= eps ({count(int(declaring.sum()), 'evaluation')})")
    if result.t_s is not None:  # declared
        ax.axvline(result.t_s, color="black", lw=0.8, ls=":",
                   label=f"first declaration, t {result.t_s:.1f} s")
    ax.set_yscale("log" if evaluated.any() and r.max() / max(r.min(), 1e-3) > 50 else "linear")
    ax.set_ylabel("SIZ box diagonal R (m)")
    ax.grid(True, lw=0.4, alpha=0.4)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1), fontsize=8, frameon=False)
    ax.set_title(layers.params_text(result, units), fontsize=9, loc="left")
