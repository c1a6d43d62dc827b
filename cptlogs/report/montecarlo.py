"""Monte Carlo figures: the paper's Table II as pictures, the campaign beside the paper.

:func:`montecarlo_figure` takes the per-run table of a campaign (columns ``outcome``
``valid|spurious|overtime``, ``error_m``, ``ident_time_s``: ``docs/montecarlo.md``)
and two Table II summaries (:class:`cptlogs.evaluation.table2.Table2`), the campaign's and the
paper's (``cptlogs.evaluation.table2.PAPER``).
"""

import math
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.markers import MarkerStyle

from cptlogs.evaluation.table2 import OUTCOMES, VALID_RADIUS_M, Table2
from cptlogs.report import style
from cptlogs.report.errors import ReportError
from cptlogs.report.tables import read_table, require_columns

ERROR_BANDS_M = ((0.0, 2.0, "n_within_2_m"), (2.0, 5.0, "n_2_5_m"), (5.0, 10.0, "n_5_10_m"))
"""The paper's error groups [0, 2], (2, 5], (5, 10] m and the Table II field counting each."""
BAND_COLORS = (style.OKABE_ITO["bluish green"], style.OKABE_ITO["sky blue"],
               style.OKABE_ITO["orange"])
MAX_ERROR_SHOWN_M = 30.0
"""Errors beyond this are counted in the last bin of the error histogram."""
MIN_ERROR_SHOWN_M = 2 * VALID_RADIUS_M
"""The error axis reaches at least this far: room right of the 10 m line for the legend
(:func:`cptlogs.report.style.legend_right_of` widens it further when that is too little)."""
RUN_COLUMNS = ("outcome", "error_m", "ident_time_s")
"""The per-run columns the figures read."""
PAPER_MARKER_PT = 6.0
"""The paper's outcome markers (points); the counts are written above them."""
COUNT_GAP_PT = 2.0
"""Space between an outcome count and the bar or marker below it (points)."""


def marker_half_height_pt(line: Line2D) -> float:
    """How far (points) the markers of ``line`` reach above their centre: the marker's own
    shape (a diamond reaches 0.71 of its size) plus half its edge."""
    marker = MarkerStyle(line.get_marker())
    shape = marker.get_path().transformed(marker.get_transform()).get_extents()
    return shape.y1 * line.get_markersize() + line.get_markeredgewidth() / 2


def read_runs(path: Path | str) -> pd.DataFrame:
    """The per-run table of a campaign (its ``runs.parquet``); :class:`ReportError` when
    the file is missing, unreadable or lacks :data:`RUN_COLUMNS`."""
    path = Path(path)
    if not path.is_file():
        raise ReportError(f"{path.parent}: not a Monte Carlo results directory (no {path.name}):"
                          f" make one with cptlogs sim montecarlo -o {path.parent}")
    return read_table(path, RUN_COLUMNS, "a Monte Carlo per-run table")


def montecarlo_figure(runs: pd.DataFrame, campaign: Table2, paper: Table2 | None = None,
                      size_in: tuple[float, float] = (13.0, 4.6)) -> Figure:
    """Three panels: the identification error histogram (declared runs) with the 2/5/10 m
    bands and their shares of valid runs, the identification time histogram (valid runs),
    and the outcome counts; the paper's figures are marked on each when given."""
    require_columns(runs, RUN_COLUMNS, "a Monte Carlo per-run table", "montecarlo_figure")
    fig = style.new_figure(*size_in)
    ax_error, ax_time, ax_outcome = fig.subplots(1, 3, width_ratios=(1.6, 1.1, 0.7))
    error_line = draw_errors(ax_error, runs, campaign, paper)
    time_line = draw_times(ax_time, runs, campaign, paper)
    draw_outcomes(ax_outcome, runs, paper)
    rate = campaign.n_valid / campaign.n_runs if campaign.n_runs else math.nan
    title = f"Monte Carlo campaign: {campaign.n_runs} runs, success rate {100 * rate:.1f} %"
    if paper is not None:
        title += (f" (paper: {paper.n_runs} runs, {100 * paper.n_valid / paper.n_runs:.1f} %;"
                  " paper's figures in black)")
    fig.suptitle(title, fontsize=10, x=0.01, ha="left")
    for ax, line in ((ax_error, error_line), (ax_time, time_line)):
        style.legend_right_of(ax, line, fontsize=8, frameon=False, handlelength=1.2,
                              handletextpad=0.5)
    return fig


def _share(table: Table2, count: int) -> str:
    return f"{100 * count / table.n_valid:.1f} %" if table.n_valid else "n/a"


def draw_errors(ax: Axes, runs: pd.DataFrame, campaign: Table2, paper: Table2 | None) -> float:
    """Histogram (gid ``error-hist``) of the declared runs' errors, 0.5 m bins, the bands
    (gids ``band-0-2``...) with their shares as legend labels; returns the x (m) of the
    rightmost vertical line, the 10 m line (the axis reaches :data:`MIN_ERROR_SHOWN_M` at
    least), right of which :func:`montecarlo_figure` puts the legend."""
    declared = runs["outcome"].isin(("valid", "spurious")).to_numpy()
    error = runs["error_m"].to_numpy(float)[declared]
    upper = min(MAX_ERROR_SHOWN_M,
                max(MIN_ERROR_SHOWN_M, math.ceil(np.nanmax(error, initial=0.0))))
    bins = np.arange(0.0, upper + 0.5, 0.5).tolist()
    ax.hist(np.clip(error, 0, upper - 1e-9), bins=bins, color=style.OKABE_ITO["blue"],
            gid="error-hist", label=f"declared runs ({len(error)})")
    ax.axvline(VALID_RADIUS_M, color="black", lw=1, ls="--",
               label=f"{VALID_RADIUS_M:g} m: valid / spurious")
    for (low, high, field), colour in zip(ERROR_BANDS_M, BAND_COLORS, strict=True):
        label = f"{low:g}-{high:g} m: {_share(campaign, getattr(campaign, field))}"
        if paper is not None:
            label += f" (paper {_share(paper, getattr(paper, field))})"
        ax.axvspan(low, high, color=colour, alpha=0.25, lw=0, zorder=0, label=label,
                   gid=f"band-{low:g}-{high:g}")
    ax.set_xlim(0, upper)
    ax.set_ylim(0, ax.get_ylim()[1] * 1.1)
    ax.set_xlabel(f"distance from the true source (m; > {upper:g} m in the last bin)"
                  if upper >= MAX_ERROR_SHOWN_M else "distance from the true source (m)")
    style.count_axis(ax, "runs")
    title = f"error of valid runs: mean {campaign.error_mean_m:.2f} m, " \
        f"STD {campaign.error_std_m:.2f} m; bands: share of valid runs"
    if paper is not None:
        title += f"\npaper: {paper.error_mean_m:.2f} m, STD {paper.error_std_m:.2f} m"
    ax.set_title(title, fontsize=9, loc="left")
    return VALID_RADIUS_M


def draw_times(ax: Axes, runs: pd.DataFrame, campaign: Table2, paper: Table2 | None) -> float:
    """Histogram (gid ``time-hist``) of the valid runs' identification times, the means;
    returns the x (s) of the rightmost mean line, right of which the legend goes."""
    valid = (runs["outcome"] == "valid").to_numpy()
    t = runs["ident_time_s"].to_numpy(float)[valid]
    t = t[np.isfinite(t)]
    ax.hist(t, bins=min(40, max(5, len(t) // 5)), color=style.OKABE_ITO["vermillion"],
            gid="time-hist", label=f"valid runs ({len(t)})")
    ax.axvline(campaign.ident_mean_s, color=style.OKABE_ITO["blue"], lw=1.5,
               label=f"mean {campaign.ident_mean_s:.1f} s, STD {campaign.ident_std_s:.1f} s")
    if paper is not None:
        ax.axvline(paper.ident_mean_s, color="black", lw=1.2, ls="--",
                   label=f"paper {paper.ident_mean_s:.1f} s, STD {paper.ident_std_s:.1f} s")
        low, high = paper.ident_mean_s - paper.ident_std_s, paper.ident_mean_s + paper.ident_std_s
        ax.axvspan(low, high, color="black", alpha=0.07, lw=0, zorder=0, gid="paper-std",
                   label=f"paper mean ± STD ({low:.1f}-{high:.1f} s)")
    ax.set_xlabel("identification time (s)")
    style.count_axis(ax, "runs")
    ax.set_title("identification time: declaration - first within 10 m", fontsize=9,
                 loc="left")
    ax.set_ylim(0, ax.get_ylim()[1] * 1.35)  # room for the legend above the bars
    means = [campaign.ident_mean_s, *([] if paper is None else [paper.ident_mean_s])]
    return max((m for m in means if math.isfinite(m)), default=ax.get_xlim()[0])


def draw_outcomes(ax: Axes, runs: pd.DataFrame, paper: Table2 | None) -> None:
    """Bars (gid ``outcomes``) of valid, spurious and over-time runs, each with its count
    (gids ``count-valid``...) above both the bar and the paper's marker; the paper's
    shares scaled to this campaign's number of runs as black markers."""
    counts = [int((runs["outcome"] == o).sum()) for o in OUTCOMES]
    colours = [style.OKABE_ITO[c] for c in ("bluish green", "vermillion", "orange")]
    bars = ax.bar(OUTCOMES, counts, color=colours, gid="outcomes")
    scaled = np.zeros(len(OUTCOMES))
    if paper is not None:
        scaled = np.array([paper.n_valid, paper.n_spurious, paper.n_overtime]) \
            * len(runs) / paper.n_runs
        (line,) = ax.plot(OUTCOMES, scaled, ls="none", marker="D", ms=PAPER_MARKER_PT,
                          color="black", gid="paper-outcomes", clip_on=False,
                          label=f"paper, scaled to {len(runs)} runs")
        ax.legend(loc="upper right", fontsize=8, frameon=False)
    # above the higher of bar and marker by the marker's half height: clear of both
    # whichever is higher, even when the two differ by less than the marker
    above = COUNT_GAP_PT + (marker_half_height_pt(line) if paper is not None else 0.0)
    for bar, count, outcome, marker in zip(bars, counts, OUTCOMES, scaled, strict=True):
        ax.annotate(str(count), (bar.get_x() + bar.get_width() / 2, max(count, marker)),
                    ha="center", va="bottom", fontsize=8, xytext=(0, above),
                    textcoords="offset points", gid=f"count-{outcome}")
    ax.set_ylim(0, max(*counts, *scaled, 1) * 1.25)
    ax.tick_params(axis="x", labelsize=8)
    style.count_axis(ax, "runs")
    ax.set_title("outcomes", fontsize=9, loc="left")
