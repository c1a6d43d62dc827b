"""Sweep heatmaps: one metric of a parameter sweep (``cptlogs sweep -o``) over two of its
parameters, with the others fixed at given values or aggregated (mean or best).

The metric is computed per parameter combination over all missions by
:func:`cptlogs.replay.sweep.summarize` (``success``: the rate of declarations within
``radius_m`` of the truth; ``error``: the mean error of the declarations, m; ``time``:
their mean time, s), then each cell aggregates the combinations left in it.
"""

from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib import colormaps
from matplotlib.collections import PatchCollection
from matplotlib.colors import Colormap
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from cptlogs.replay.sweep import OPTION_NAMES, PARAM_COLUMNS, RESULT_COLUMNS, summarize
from cptlogs.report import style
from cptlogs.report.choices import AGGREGATES, METRICS, Metric
from cptlogs.report.errors import ReportError
from cptlogs.report.tables import read_table

NOT_RUN_HATCH = "////"
"""Cells of combinations the sweep never ran: hatched, unlike the grey cells of
combinations run without a value."""
MAX_ANNOTATED_CELLS = 250


def read_sweep(path: Path | str) -> pd.DataFrame:
    """The rows of a ``cptlogs sweep -o`` Parquet file; :class:`ReportError` if it is not one."""
    return read_table(path, ("mission", *PARAM_COLUMNS, *RESULT_COLUMNS),
                      "a cptlogs sweep output")


def param_column(name: str) -> str:
    """The sweep column of a parameter given as ``eps``, ``eps_m``, ``n-dec``, ``n_dec``..."""
    by_option = {option: column for column, option in OPTION_NAMES.items()}
    column = by_option.get(name, name.replace("-", "_"))
    if column not in PARAM_COLUMNS:
        raise ReportError(f"unknown sweep parameter {name!r}: use one of "
                          f"{', '.join(OPTION_NAMES.values())}, estimate")
    return column


def metric_grid(rows: pd.DataFrame, x: str, y: str, metric: str = "success",
                fixed: Mapping[str, str | float] | None = None, agg: str = "mean",
                radius_m: float = 10.0) -> pd.DataFrame:
    """The heatmap values: index the values of ``y``, columns those of ``x``; each cell the
    ``agg`` (``mean`` or ``best``) of ``metric`` over the combinations in it, after keeping
    only the rows whose parameters equal ``fixed`` (``{name: value}``).  NaN: no value."""
    return _cells(rows, x, y, metric, fixed, agg, radius_m)[0]


def _cells(rows: pd.DataFrame, x: str, y: str, metric: str, fixed: Mapping[str, str | float] | None,
           agg: str, radius_m: float) -> tuple[pd.DataFrame, pd.DataFrame]:
    """:func:`metric_grid` and, on the same grid, whether the sweep ran any combination in
    each cell (bool)."""
    x, y = param_column(x), param_column(y)
    if x == y:
        raise ReportError(f"the x and y axes are both {x}: choose two different parameters")
    if metric not in METRICS:
        raise ReportError(f"unknown metric {metric!r}: use one of {', '.join(METRICS)}")
    if agg not in AGGREGATES:
        raise ReportError(f"unknown aggregate {agg!r}: use one of {', '.join(AGGREGATES)}")
    summary = _keep(summarize(rows, radius_m), fixed or {})
    m = METRICS[metric]
    cells = summary.groupby([y, x])[m.column]
    values = cells.mean() if agg == "mean" else (cells.max() if m.higher_is_better
                                                 else cells.min())
    grid = values.unstack(x).sort_index().sort_index(axis=1)
    ran = cells.size().unstack(x).reindex_like(grid).notna()
    return grid, ran


def _keep(summary: pd.DataFrame, fixed: Mapping[str, str | float]) -> pd.DataFrame:
    for name, value in fixed.items():
        column = param_column(name)
        values = summary[column]
        if column == "estimate":
            keep = values == str(value)
        else:
            try:
                keep = np.isclose(values.to_numpy(float), float(value))
            except (TypeError, ValueError) as err:
                raise ReportError(f"fixed parameter {name}={value!r}: not a number",
                                  option="fix") from err
        if not keep.any():
            raise ReportError(f"fixed parameter {name}={value}: the sweep has {column} values "
                              f"{', '.join(map(str, sorted(values.unique())))} only",
                              option="fix")
        summary = summary[keep]
    return summary


def sweep_figure(rows: pd.DataFrame, x: str = "eps", y: str = "n_dec",
                 metric: str = "success", fixed: Mapping[str, str | float] | None = None,
                 agg: str = "mean", radius_m: float = 10.0,
                 size_in: tuple[float, float] = (9.0, 6.0)) -> Figure:
    """A heatmap of :func:`metric_grid` (gid ``heatmap``), cells annotated when there are at
    most 250, combinations never run hatched (gid ``not-run``); the title names the
    missions, the fixed and the aggregated parameters."""
    grid, ran = _cells(rows, x, y, metric, fixed, agg, radius_m)
    m = METRICS[metric]
    fig = style.new_figure(*size_in)
    ax = fig.add_subplot()
    values = np.ma.masked_invalid(grid.to_numpy(float))
    cmap = _cmap(m.cmap)
    image = ax.pcolormesh(values, cmap=cmap, gid="heatmap", edgecolors="white", linewidth=0.3,
                          vmin=0 if metric == "success" else None,
                          vmax=1 if metric == "success" else None)
    fig.colorbar(image, ax=ax, label=m.label.format(radius=radius_m) +
                 ("" if agg == "mean" else f" (best: {'max' if m.higher_is_better else 'min'})"))
    not_run = ~ran.to_numpy(bool)
    if not_run.any():
        ax.add_collection(PatchCollection(
            [Rectangle((j, i), 1, 1) for i, j in np.argwhere(not_run)], facecolor="white",
            edgecolor="0.55", hatch=NOT_RUN_HATCH, linewidth=0.3, gid="not-run"))
    _ticks(ax, grid)
    if values.size <= MAX_ANNOTATED_CELLS:
        _annotate(ax, values, ran.to_numpy(bool), m)
    ax.set_title(_title(rows, grid, fixed or {}, agg, metric, not_run.any()), fontsize=9,
                 loc="left")
    return fig



def _cmap(name: str) -> Colormap:
    return colormaps[name].with_extremes(bad="0.88")


def _ticks(ax, grid: pd.DataFrame) -> None:
    for axis, labels, name in ((ax.xaxis, grid.columns, grid.columns.name),
                               (ax.yaxis, grid.index, grid.index.name)):
        step = max(1, len(labels) // 20)
        axis.set_ticks(np.arange(len(labels))[::step] + 0.5, [f"{v:g}" if not isinstance(v, str)
                       else v for v in labels[::step]])
        axis.set_label_text(_axis_label(name))


def _axis_label(column: str) -> str:
    return {"eps_m": "eps (m)", "lam_s": "lam (s)"}.get(column, column)


def _annotate(ax, values: np.ma.MaskedArray, ran: np.ndarray, metric: Metric) -> None:
    size = 8 if values.size <= 60 else 6
    for (i, j), value in np.ndenumerate(values.filled(np.nan)):
        if not ran[i, j]:
            continue
        text = "-" if np.isnan(value) else metric.cell_format.format(value)
        ax.text(j + 0.5, i + 0.5, text, ha="center", va="center", fontsize=size, color="0.15",
                gid=f"cell-{i}-{j}", bbox={"boxstyle": "round,pad=0.1", "fc": "white", "ec": "none",
                                  "alpha": 0.55})


def _title(rows: pd.DataFrame, grid: pd.DataFrame, fixed: Mapping[str, str | float], agg: str,
           metric: str, not_run: bool) -> str:
    shown = {grid.index.name, grid.columns.name, *(param_column(n) for n in fixed)}
    others = [f"{c} ({_span(rows[c])})" for c in PARAM_COLUMNS
              if c not in shown and rows[c].nunique() > 1]
    empty = "no mission with a known source" if metric == "success" else "no declaration"
    lines = [f"sweep over {rows['mission'].nunique()} missions: {metric} by "
             f"{grid.columns.name} and {grid.index.name}; grey: {empty}"
             + ("; hatched: not run" if not_run else "")]
    if fixed:
        lines.append("fixed: " + ", ".join(f"{param_column(k)} = {v}" for k, v in fixed.items()))
    if others:
        lines.append(f"{agg} over " + ", ".join(others))
    return "\n".join(lines)


def _span(values: pd.Series) -> str:
    unique = sorted(values.unique())
    if isinstance(unique[0], str):
        return ", ".join(unique)
    return f"{unique[0]:g}..{unique[-1]:g}, {len(unique)} values"
