"""The comparison of declarers as pictures: error CDFs, identification times, outcomes.

:func:`compare_figure` takes the rows of a comparison (:func:`cptlogs.replay.compare.compare`
or :func:`~cptlogs.replay.compare.read_compare`) and draws, per method (labelled as in
:func:`~cptlogs.replay.compare.method_groups`): the distribution of the error over all
its missions (no declaration counts as an infinite error, so the curve at 10 m reads the
success rate) on the paper's 2/5/10 m bands, the identification times of its valid
missions, and its outcome counts.
"""

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from cptlogs.evaluation.table2 import VALID_RADIUS_M
from cptlogs.replay.compare import COLUMNS, OUTCOMES, method_groups
from cptlogs.report import style
from cptlogs.report.montecarlo import BAND_COLORS, ERROR_BANDS_M
from cptlogs.report.tables import require_columns

METHOD_COLORS = tuple(style.OKABE_ITO[c] for c in ("blue", "vermillion", "bluish green",
                                                   "reddish purple", "orange", "sky blue"))
"""One colour per method, in the comparison's order (cycled beyond six)."""
OUTCOME_HATCHES = {"valid": "", "spurious": "//", "none": ".."}
MAX_ERROR_SHOWN_M = 15.0
"""The error axis ends here (the curves go on to it flat)."""


def compare_figure(rows: pd.DataFrame, size_in: tuple[float, float] = (13.0, 4.6)) -> Figure:
    """Three panels: error CDF per method with the bands, identification-time box plots of
    the valid missions with their means, and outcome counts per method."""
    require_columns(rows, COLUMNS, "a comparison of declarers", "compare_figure")
    groups = list(method_groups(rows))
    fig = style.new_figure(*size_in)
    ax_cdf, ax_time, ax_outcome = fig.subplots(1, 3, width_ratios=(1.4, 1.1, 1.0))
    draw_cdf(ax_cdf, groups)
    draw_times(ax_time, groups)
    draw_outcomes(ax_outcome, groups)
    n = rows["mission"].nunique()
    fig.suptitle(f"{len(groups)} declarers on the same {n} missions", fontsize=10, x=0.01,
                 ha="left")
    return fig


def _colour(i: int) -> str:
    return METHOD_COLORS[i % len(METHOD_COLORS)]


def error_cdf(group: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """The sorted finite errors of ``group``'s declarations and, at each, the fraction of
    all its missions declared within that error."""
    error = np.sort(group["error_m"].to_numpy(float)[group["declared"].to_numpy(bool)])
    error = error[np.isfinite(error)]
    return error, np.arange(1, len(error) + 1) / len(group)


def draw_cdf(ax: Axes, groups: list[tuple[str, pd.DataFrame]]) -> None:
    """One step curve per method (gid ``cdf-LABEL``), the 2/5/10 m bands behind them."""
    for (low, high, _), colour in zip(ERROR_BANDS_M, BAND_COLORS, strict=True):
        ax.axvspan(low, high, color=colour, alpha=0.18, lw=0, zorder=0)
        ax.text((low + high) / 2, 0.02, f"{low:g}-{high:g} m", ha="center", va="bottom",
                fontsize=7, transform=ax.get_xaxis_transform())
    for i, (label, group) in enumerate(groups):
        error, share = error_cdf(group)
        valid = (group["outcome"] == "valid").mean()
        last = share[-1] if len(share) else 0.0
        ax.step(np.r_[0.0, error, max([MAX_ERROR_SHOWN_M, *error[-1:]])], np.r_[0.0, share, last],
                where="post", color=_colour(i), lw=1.6, gid=f"cdf-{label}",
                label=f"{label}: {100 * valid:.1f} % valid")
    ax.axvline(VALID_RADIUS_M, color="black", lw=1, ls="--")
    ax.set_xlim(0, MAX_ERROR_SHOWN_M)
    ax.set_ylim(0, 1.02)
    ax.set_xlabel("distance from the true source (m)")
    ax.set_ylabel("fraction of missions declared within")
    ax.set_title("error CDF (no declaration: never within)", fontsize=9, loc="left")
    ax.legend(loc="lower right", fontsize=7, frameon=False)


def draw_times(ax: Axes, groups: list[tuple[str, pd.DataFrame]]) -> None:
    """Box plots (gid ``times``) of each method's valid identification times; the means as
    diamonds (gid ``time-means``) and in the method's tick label with their count."""
    data = [_valid_times(group) for _, group in groups]
    labels = [label for label, _ in groups]
    positions = np.arange(1, len(groups) + 1)
    boxes = ax.boxplot([d if len(d) else [np.nan] for d in data], positions=positions,
                       widths=0.5, patch_artist=True, showfliers=True,
                       medianprops={"color": "black"})
    for i, box in enumerate(boxes["boxes"]):
        box.set(facecolor=_colour(i), alpha=0.6, gid="times")
    means = [float(d.mean()) if len(d) else np.nan for d in data]
    ax.plot(positions, means, ls="none", marker="D", color="black", gid="time-means",
            label="mean")
    ticks = [f"{label}\n{mean:.1f} s (n = {len(d)})" if len(d) else f"{label}\nnone valid"
             for label, mean, d in zip(labels, means, data, strict=True)]
    ax.set_xticks(positions, ticks, fontsize=8)
    ax.set_ylabel("declaration - first within 10 m (s)")
    ax.set_title("identification time of valid missions", fontsize=9, loc="left")
    ax.legend(loc="lower right", fontsize=7, frameon=False)


def _valid_times(group: pd.DataFrame) -> np.ndarray:
    t = group["ident_time_s"].to_numpy(float)[(group["outcome"] == "valid").to_numpy()]
    return t[np.isfinite(t)]


def draw_outcomes(ax: Axes, groups: list[tuple[str, pd.DataFrame]]) -> None:
    """Grouped bars (gid ``outcomes-LABEL``): valid, spurious and no declaration per method."""
    width = 0.8 / max(len(groups), 1)
    x = np.arange(len(OUTCOMES))
    top = 1
    for i, (label, group) in enumerate(groups):
        counts = [int((group["outcome"] == o).sum()) for o in OUTCOMES]
        top = max(top, *counts)
        bars = ax.bar(x + (i - (len(groups) - 1) / 2) * width, counts, width,
                      color=_colour(i), label=label, gid=f"outcomes-{label}")
        for bar, outcome in zip(bars, OUTCOMES, strict=True):
            bar.set_hatch(OUTCOME_HATCHES[outcome])
        ax.bar_label(bars, fontsize=7, padding=1)
    ax.set_xticks(x, ["valid", "spurious", "no declaration"])
    ax.set_ylim(0, top * 1.2)
    style.count_axis(ax, "missions")
    ax.set_title("outcomes", fontsize=9, loc="left")
    ax.legend(loc="upper right", fontsize=7, frameon=False)
