"""The look shared by every figure: headless Agg figures, the mode palette, labels.

Figures are made with :func:`new_figure`: a :class:`matplotlib.figure.Figure` on
the Agg canvas, never through ``pyplot``, so they need no display, open no window
and leave a notebook's pyplot state alone (Jupyter still shows a returned figure).
Behaviour modes get colours from the Okabe-Ito palette (distinct for the common
forms of colour blindness) and a line style each, so they also survive
grey-scale printing.
"""

import math
from collections.abc import Iterable

from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.legend import Legend
from matplotlib.ticker import MaxNLocator

from cptlogs.dataset import Mission
from cptlogs.timefmt import iso_utc_short

OKABE_ITO = {
    "blue": "#0072B2", "vermillion": "#D55E00", "bluish green": "#009E73",
    "orange": "#E69F00", "reddish purple": "#CC79A7", "sky blue": "#56B4E9",
    "yellow": "#F0E442", "black": "#000000",
}
KNOWN_MODES = {
    "find": "blue", "track": "vermillion", "track_in": "vermillion", "track_out": "orange",
    "reacquire": "bluish green", "declare": "reddish purple", "return": "sky blue",
}
"""Fixed colours for the modes of the paper and the simulator; others take the rest in turn."""
LINE_STYLES = ("solid", (0, (5, 1.5)), (0, (1.2, 1.2)), (0, (5, 1.5, 1.2, 1.5)))
NO_MODE_COLOR = "#1f1f1f"
HIT_COLOR = "#9a9a9a"
LCDP_COLOR = "#222222"
SOURCE_COLOR = "#000000"
DECLARED_COLOR = OKABE_ITO["yellow"]
BOX_COLOR = "#000000"
FLOW_COLOR = "#8c8c8c"
"""Flow arrows: a light grey, never one of the track's colours (arrows are no branches)."""


def new_figure(width_in: float, height_in: float) -> Figure:
    """An empty figure of that size (inches) with constrained layout on the Agg canvas."""
    fig = Figure(figsize=(width_in, height_in), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def mode_styles(modes: Iterable[str]) -> dict[str, tuple[str, object]]:
    """``mode -> (colour, line style)`` for the modes in order of first appearance.

    The paper's and the simulator's modes keep one colour across missions; any other
    mode takes the next unused Okabe-Ito colour.  Line styles cycle in the same order.
    """
    ordered = list(dict.fromkeys(modes))
    taken = {KNOWN_MODES[m] for m in ordered if m in KNOWN_MODES}
    spare = iter([c for c in OKABE_ITO if c not in taken] + list(OKABE_ITO) * len(ordered))
    styles: dict[str, tuple[str, object]] = {}
    for i, mode in enumerate(ordered):
        name = KNOWN_MODES.get(mode) or next(spare)
        styles[mode] = (OKABE_ITO[name], LINE_STYLES[i % len(LINE_STYLES)])
    return styles


def count_axis(ax: Axes, label: str) -> None:
    """Label the y axis of counts (``runs``, ``missions``) and tick it at whole numbers
    only (a count has no 0.5)."""
    ax.set_ylabel(label)
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))


def time_label(mission: Mission) -> str:
    """The x-axis label of a time axis in seconds since the mission's t0."""
    return f"time since t0 = {iso_utc_short(mission.meta.t0_ns)} (s)"


def nice_length(span: float) -> float:
    """A round length (1, 2 or 5 x 10^k) no longer than a fifth of ``span``, for a scale bar."""
    if not (span > 0 and math.isfinite(span)):
        return 1.0
    target = span / 5
    power = 10.0 ** math.floor(math.log10(target))
    return max(m * power for m in (1, 2, 5) if m * power <= target * (1 + 1e-9))


LEGEND_GAP = 0.01
"""Space between a vertical line and a legend placed right of it, and between the legend
and the axes' right edge (fractions of the axes' width)."""
LEGEND_FITS = 4
"""Widenings of the axis :func:`legend_right_of` tries before it leaves the legend as is."""


def legend_right_of(ax: Axes, x: float, **kwargs) -> Legend:
    """A legend at the top of ``ax`` starting just right of the data position ``x`` (the
    rightmost vertical line), so no such line crosses it; the x axis is widened to the right
    when the legend would not fit.  Call it once the figure is complete: the legend's width
    is measured against the axes as laid out (again after each widening, which moves the
    layout)."""
    legend = ax.legend(loc="upper left", borderaxespad=0.3, **kwargs)
    legend.set_bbox_to_anchor((_fraction(ax, x) + LEGEND_GAP, 1.0), ax.transAxes)
    figure = ax.get_figure()
    if not isinstance(figure, Figure):
        raise ValueError("the legend's axes are not on a figure of their own")
    for _ in range(LEGEND_FITS):
        figure.draw_without_rendering()
        room = 1.0 - 2 * LEGEND_GAP - legend.get_window_extent().width / ax.bbox.width
        if _fraction(ax, x) <= room or room <= 0:
            break
        low = ax.get_xlim()[0]
        ax.set_xlim(low, low + (x - low) / room)
        legend.set_bbox_to_anchor((_fraction(ax, x) + LEGEND_GAP, 1.0), ax.transAxes)
    return legend


def _fraction(ax: Axes, x: float) -> float:
    low, high = ax.get_xlim()
    return (x - low) / (high - low)
