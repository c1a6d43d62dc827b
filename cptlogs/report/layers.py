"""Drawing pieces shared by the map and the LCDP figure: hits, numbered LCDPs (numbers
placed so they overlap neither each other nor the markers, arrows, track and SIZ box),
the true source with its validity circle, the scale bar, and the title lines of a declaration."""

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection, PathCollection
from matplotlib.colors import to_rgba
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Polygon
from matplotlib.quiver import Quiver
from matplotlib.text import Text
from matplotlib.transforms import Bbox, IdentityTransform
from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

from cptlogs.dataset import Mission
from cptlogs.evaluation.table2 import VALID_RADIUS_M
from cptlogs.humanfmt import count, whole
from cptlogs.replay.declare import Declaration
from cptlogs.report import style

MAX_HITS = 20_000
"""Odor-hit points drawn at most; more are thinned to every k-th (the count stays exact)."""
Z_HITS, Z_TRACK, Z_CIRCLE, Z_ARROWS, Z_LCDPS, Z_MARKERS, Z_DECLARED, Z_BOX, Z_LABELS = range(1, 10)
"""Drawing order of the map's layers (higher on top): the track above the hits (which lie
on it), the SIZ box above every marker, the LCDP numbers (which avoid the markers) on top."""


def hit_positions(mission: Mission, threshold: float) -> tuple[np.ndarray, np.ndarray]:
    """x, y (m) of the vehicle at every hit (chem value > ``threshold``, docs/algorithm.md)."""
    hits = mission.t_s("chem")[mission.table("chem")["value"].to_numpy(float) > threshold]
    return mission.position_at(hits)


def thinning_step(n: int, max_points: int) -> int:
    """The stride k so that every k-th of ``n`` points leaves at most ``max_points``."""
    return max(1, math.ceil(n / max_points))


def draw_hits(ax: Axes, x: np.ndarray, y: np.ndarray, max_points: int = MAX_HITS) -> None:
    """The odor-hit points as small grey dots (gid ``hits``), thinned beyond ``max_points``."""
    step = thinning_step(len(x), max_points)
    label = f"odor hits ({whole(len(x))})" if step == 1 else \
        f"odor hits ({whole(len(x))}; 1 in {step} drawn)"
    ax.scatter(x[::step], y[::step], s=7, c=style.HIT_COLOR, marker="o", linewidths=0,
               alpha=0.7, label=label, gid="hits", zorder=Z_HITS, rasterized=len(x) > 2000)


class LcdpLabels(Artist):
    """The LCDP numbers (1 = first), placed when the figure is drawn, in display space:
    each takes the first of sixteen spots around its dot (eight close, then eight further
    out) whose box stays inside the axes and overlaps no number already placed, no marker
    (the LCDP dots, the sources, start and end: :func:`marker_boxes`) and no stroke: flow
    arrow, track or SIZ box outline (:func:`stroke_boxes`).  A number with no such spot
    takes the first that only the track crosses (a number on the line beats no number);
    with none either it is left out, so numbers never hide or are hidden.  ``first``
    (e.g. the SIZ box's LCDPs) are placed before the others, which go in order.  After a
    draw, ``placed`` lists the indices drawn (gids ``lcdp-1``...) and ``extents`` their
    boxes in display pixels (one ``x0, y0, x1, y1`` row each).
    """

    OFFSETS_PT = tuple((k * dx, k * dy, ha, va) for k in (1, 2.6) for dx, dy, ha, va in (
        (3, 3, "left", "bottom"), (-3, 3, "right", "bottom"),
        (3, -3, "left", "top"), (-3, -3, "right", "top"),
        (5, 0, "left", "center"), (-5, 0, "right", "center"),
        (0, 5, "center", "bottom"), (0, -5, "center", "top")))

    def __init__(self, x: np.ndarray, y: np.ndarray, first: Sequence[int] = (),
                 fontsize: float = 7.0) -> None:
        super().__init__()
        self.xy = np.column_stack([x, y]).astype(float)
        self.order = list(dict.fromkeys([*first, *range(len(self.xy))]))
        self.fontsize = fontsize
        self.placed: list[int] = []
        self.extents = np.empty((0, 4))
        self.set_zorder(Z_LABELS)

    def draw(self, renderer) -> None:
        ax = self.axes
        if not isinstance(ax, Axes) or not self.get_visible() or not len(self.xy):
            return
        box = ax.bbox
        points = ax.transData.transform(self.xy)
        scale = renderer.points_to_pixels(1.0)
        firm = np.vstack([marker_boxes(ax, renderer),
                          stroke_boxes(ax, renderer, tracks=False)])
        track = stroke_boxes(ax, renderer, arrows=False, outlines=False)
        furthest = max(max(abs(dx), abs(dy)) for dx, dy, _, _ in self.OFFSETS_PT) * scale
        taken = np.empty((0, 4))
        self.placed = []
        for i in self.order:
            px, py = points[i]
            if not (box.x0 <= px <= box.x1 and box.y0 <= py <= box.y1):
                continue
            text = self._text(i)
            size = text.get_window_extent(renderer)  # the same at every spot
            reach = furthest + max(size.width, size.height)  # no spot's box goes further
            near = [_near(b, px, py, reach) for b in (taken, firm, track)]
            tiers = (np.vstack(near), np.vstack(near[:2]))
            spot = next((s for blocked in tiers if (s := self._spot(
                ax, px, py, size, scale, blocked)) is not None), None)
            if spot is None:
                continue
            (dx, dy, ha, va), e = spot
            text.set_position((px + dx * scale, py + dy * scale))
            text.set_horizontalalignment(ha)
            text.set_verticalalignment(va)
            text.draw(renderer)
            taken = np.vstack([taken, (e.x0, e.y0, e.x1, e.y1)])
            self.placed.append(i)
        self.extents = taken

    def _spot(self, ax: Axes, px: float, py: float, size: Bbox, scale: float,
              blocked: np.ndarray) -> tuple[tuple, Bbox] | None:
        """The first of :attr:`OFFSETS_PT` around ``(px, py)`` where a box of ``size`` stays
        inside the axes and overlaps none of ``blocked``, with that box; ``None`` if none."""
        box = ax.bbox
        for offset in self.OFFSETS_PT:
            dx, dy, ha, va = offset
            x0 = px + dx * scale - size.width * _SHARE[ha]
            y0 = py + dy * scale - size.height * _SHARE[va]
            e = Bbox.from_bounds(x0, y0, size.width, size.height)
            inside = box.x0 <= e.x0 and e.x1 <= box.x1 and box.y0 <= e.y0 and e.y1 <= box.y1
            if inside and not _overlaps(blocked, e):
                return offset, e
        return None

    def _text(self, i: int) -> Text:
        """LCDP ``i``'s number in display pixels, not yet placed."""
        text = Text(0, 0, str(i + 1), ha="left", va="bottom", fontsize=self.fontsize,
                    color=style.LCDP_COLOR, transform=IdentityTransform(), gid=f"lcdp-{i + 1}")
        text.set_figure(self.figure)
        return text


_SHARE = {"left": 0.0, "bottom": 0.0, "center": 0.5, "right": 1.0, "top": 1.0}
"""Where a text's anchor sits along its box, by alignment."""


def _near(boxes: np.ndarray, px: float, py: float, reach: float) -> np.ndarray:
    """The ``boxes`` that reach within ``reach`` pixels (in x and in y) of ``(px, py)``:
    the only ones a label box around that point can overlap."""
    return boxes[(boxes[:, 0] <= px + reach) & (px - reach <= boxes[:, 2]) &
                 (boxes[:, 1] <= py + reach) & (py - reach <= boxes[:, 3])]


def _overlaps(taken: np.ndarray, e) -> bool:
    return bool(np.any((taken[:, 0] < e.x1) & (e.x0 < taken[:, 2]) &
                       (taken[:, 1] < e.y1) & (e.y0 < taken[:, 3])))


def marker_boxes(ax: Axes, renderer) -> np.ndarray:
    """Display boxes (``x0, y0, x1, y1`` rows, pixels) of the markers drawn on ``ax``: the
    points of every marker line (sources, start, end) and of the LCDP dots."""
    boxes = []
    for artist in ax.get_children():
        if not artist.get_visible():
            continue
        if isinstance(artist, Line2D) and artist.get_marker() not in ("None", "none", None, ""):
            xy, size_pt = np.asarray(artist.get_xydata()), artist.get_markersize()
        elif isinstance(artist, PathCollection) and (artist.get_gid() or "").endswith("lcdps"):
            xy, size_pt = np.asarray(artist.get_offsets()), math.sqrt(artist.get_sizes()[0])
        else:
            continue
        if len(xy):
            boxes.append(_point_boxes(ax.transData.transform(xy),
                                      renderer.points_to_pixels(size_pt / 2)))
    return np.vstack(boxes) if boxes else np.empty((0, 4))


STROKE_STEP_PX = 1.0
"""Spacing of the points :func:`stroke_boxes` puts along a stroke (display pixels)."""


def stroke_boxes(ax: Axes, renderer, *, arrows: bool = True, tracks: bool = True,
                 outlines: bool = True) -> np.ndarray:
    """Display boxes (``x0, y0, x1, y1`` rows, pixels) covering the strokes drawn on ``ax``:
    the flow ``arrows`` (a :class:`Quiver` drawn with ``angles="xy"``, ``scale_units="xy"``,
    tail to tip, as wide as its head), the ``tracks`` (line collections) and the polygon
    ``outlines`` (the SIZ box), as wide as their lines; one box per :data:`STROKE_STEP_PX`."""
    boxes = []
    for artist in ax.get_children():
        if not artist.get_visible():
            continue
        if isinstance(artist, Quiver) and arrows:
            tail = np.column_stack([artist.X, artist.Y])
            tip = tail + np.column_stack([artist.U, artist.V]) / artist.scale
            lines = list(np.stack([tail, tip], axis=1))
            if artist.width is None:
                raise ValueError("a quiver has no width before it is drawn")
            half = artist.width * ax.bbox.width * artist.headwidth / 2
        elif isinstance(artist, LineCollection) and tracks:
            lines = artist.get_segments()
            widths = artist.get_linewidths()  # type: ignore[attr-defined]  # not in mpl's stubs
            half = renderer.points_to_pixels(max(widths, default=0) / 2)
        elif isinstance(artist, Polygon) and outlines and to_rgba(artist.get_edgecolor())[3] > 0:
            xy = artist.get_xy()
            lines = [np.vstack([xy, xy[:1]])]
            half = renderer.points_to_pixels(artist.get_linewidth() / 2)
        else:
            continue
        for line in lines:
            points = _along(ax.transData.transform(np.asarray(line, float)), STROKE_STEP_PX)
            boxes.append(_point_boxes(points, half))
    return np.vstack(boxes) if boxes else np.empty((0, 4))


def _along(points: np.ndarray, step: float) -> np.ndarray:
    """Points no more than ``step`` apart along the polyline ``points`` (non-finite
    vertices dropped), its vertices included."""
    points = points[np.isfinite(points).all(axis=1)]
    if len(points) < 2:
        return points
    d = np.diff(points, axis=0)
    n = np.maximum(1, np.ceil(np.hypot(d[:, 0], d[:, 1]) / step).astype(int))
    segment = np.repeat(np.arange(len(n)), n)
    share = (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)) / n[segment]
    return np.vstack([points[segment] + share[:, None] * d[segment], points[-1:]])


def _point_boxes(points: np.ndarray, half: float) -> np.ndarray:
    return np.column_stack([points - half, points + half]) if len(points) else \
        np.empty((0, 4))


def draw_lcdps(ax: Axes, lcdps: pd.DataFrame, n_seen: int | None = None,
               first: Sequence[int] = ()) -> LcdpLabels:
    """The LCDPs as dots (gid ``lcdps``) and their numbers (:class:`LcdpLabels`, gid
    ``lcdp-labels``; ``first``: indices numbered before the others).  ``n_seen``: LCDPs
    known at the declaration; later ones are hollow."""
    n_seen = len(lcdps) if n_seen is None else n_seen
    x, y = lcdps["x_m"].to_numpy(float), lcdps["y_m"].to_numpy(float)
    faces = [style.LCDP_COLOR if i < n_seen else "white" for i in range(len(x))]
    label = f"LCDPs ({len(x)}, numbered in order where they fit" + \
        (";\nhollow: after the declaration)" if n_seen < len(x) else ")")
    ax.scatter(x, y, s=26, c=faces, edgecolors=style.LCDP_COLOR, linewidths=0.9, zorder=Z_LCDPS,
               gid="lcdps", label=label if len(x) else None)
    labels = LcdpLabels(x, y, first)
    labels.set_gid("lcdp-labels")
    ax.add_artist(labels)
    return labels


def source_xy(mission: Mission) -> tuple[float, float] | None:
    """The true source's x, y (m), or ``None`` when the mission does not know them."""
    source = mission.meta.source
    if source is None or source.x_m is None or source.y_m is None:
        return None
    return source.x_m, source.y_m


def draw_source(ax: Axes, mission: Mission) -> bool:
    """The true source (gid ``source``) and its 10 m validity circle; False when unknown."""
    source = source_xy(mission)
    if source is None:
        return False
    ax.plot(*source, marker="X", ms=10, color=style.SOURCE_COLOR, mec="white",
            ls="none", label="true source", gid="source", zorder=Z_MARKERS)
    ax.add_patch(Circle(source, VALID_RADIUS_M, fill=False, lw=1,
                        ls="--", ec=style.SOURCE_COLOR, gid="validity-circle",
                        label=f"{VALID_RADIUS_M:g} m validity circle", zorder=Z_CIRCLE))
    return True


def add_scale_bar(ax: Axes, span_m: float) -> float:
    """A scale bar in the lower right corner (gid ``scale-bar``); returns its length (m)."""
    length = style.nice_length(span_m)
    text = f"{length:g} m" if length < 1000 else f"{length / 1000:g} km"
    bar = AnchoredSizeBar(ax.transData, length, text, "lower right", pad=0.4, sep=3,
                          frameon=True, size_vertical=0, fontproperties={"size": 8})
    bar.set_gid("scale-bar")
    bar.patch.set_alpha(0.8)
    ax.add_artist(bar)
    return length


def params_text(result: Declaration, units: str = "") -> str:
    """The method's parameters of ``result`` on one line (``units``: the threshold's)."""
    p = result.params
    if result.method.name != "siz_m":
        values = ", ".join(f"{k} {v:g}" if isinstance(v, float) else f"{k} {v}"
                           for k, v in result.params_json().items() if k != "threshold")
        text = f"{result.method.name} {values}; threshold {result.threshold:g}"
        return f"{text} {units}".rstrip()
    text = (f"SIZ_M eps {p.eps_m:g} m, n_dec {p.n_dec}, n_m {p.n_m}, n_ini {p.n_ini}, "
            f"{p.estimate} estimate; lam {result.lam_s:g} s, threshold {result.threshold:g}")
    return f"{text} {units}".rstrip()


def outcome_text(result: Declaration) -> str:
    """Where and when SIZ_M declared, and the error to the true source, on one line."""
    if not result.declared:
        return (f"no declaration ({count(result.n_lcdps, 'LCDP')}, "
                f"{count(result.n_hits, 'hit')})")
    text = (f"declared ({result.x_m:.1f}, {result.y_m:.1f}) m at t {result.t_s:.1f} s "
            f"after {count(result.n_lcdps_seen, 'LCDP')}")
    if result.error_m is not None:
        text += f", error {result.error_m:.1f} m"
    return text
