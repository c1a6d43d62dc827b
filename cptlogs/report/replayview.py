"""The report's interactive replay section: Bokeh plots of a :class:`ReplayModel` and the
page controls, in one piece of HTML with Bokeh's JavaScript inlined (no network), gzipped
and base64-encoded (0.47 MB instead of 1.27 MB; the page inflates it with the browser's
``DecompressionStream``).

:func:`replay_html` needs the optional package ``bokeh`` (``pip install
'cptlogs[report]'``), imported when it runs (:class:`~cptlogs.errors.MissingExtraError`
without it).  The map and the time series are Bokeh figures whose sources start empty;
``replay.js`` fills them for the slider's time from the model's JSON
(``docs/report.md``, *Interactive replay*).  Each declarer's layers (the primary's LCDPs,
box and declared source; another's LCDPs, estimate and declared source; a
``likelihood`` posterior map) are named in its checkbox, which shows and hides them.
"""

import base64
import gzip
import html
import json
from importlib.resources import files
from typing import Any

import numpy as np

from cptlogs.imports import optional_module
from cptlogs.report import style
from cptlogs.report.replaymodel import ReplayModel

EXTRA = "report"
MAP_SIZE_PX = (1100, 620)
SERIES_SIZE_PX = (1100, 130)
SPEEDS = (1, 2, 5, 10, 20, 50, 100)
"""Playback speeds offered (times real time)."""
HELD_COLOR = style.OKABE_ITO["blue"]
MEMBER_COLOR = style.OKABE_ITO["reddish purple"]
POSTERIOR_PALETTE = "Cividis256"
POSTERIOR_ALPHA = 0.6
LAYER = """<label class="replay-layer"><input type="checkbox" checked data-declarer="{k}"
data-names="{names}"> <span style="color: {color}">&#9632;</span> {label}:
<span id="replay-layer-{k}"></span></label>"""
CONTROLS = """
<div class="replay-controls">
<button id="replay-play" type="button">Play</button>
<label>speed <select id="replay-speed">{speeds}</select></label>
<button id="replay-prev" type="button" title="previous event (left arrow)">&#9664; event</button>
<input id="replay-slider" type="range" step="any" aria-label="time">
<button id="replay-next" type="button" title="next event (right arrow)">event &#9654;</button>
<span id="replay-time"></span>
<button id="replay-zoom" type="button" title="zoom the map on the SIZ box (reset tool: all)">
zoom on the box</button>
</div>
<p id="replay-status"></p>
<p id="replay-readout"><span id="replay-flow"></span> <span id="replay-cursor"></span></p>
"""
STYLE = """
.replay-controls { display: flex; gap: 0.5em; align-items: center; flex-wrap: wrap; }
#replay-slider { flex: 1 1 20em; }
#replay-time { display: inline-block; width: 24em; height: 1.4em; contain: strict;
  font-variant-numeric: tabular-nums; }
#replay-status, #replay-readout { font-size: 0.9em; margin: 0.3em 0; height: 1.4em;
  white-space: nowrap; overflow: hidden; text-overflow: ellipsis; contain: strict; }
#replay-layers { font-size: 0.9em; margin: 0.3em 0; contain: strict; }
.replay-layer { display: block; height: 1.4em; white-space: nowrap; overflow: hidden;
  text-overflow: ellipsis; }
"""


def bokeh_version() -> str:
    """The installed Bokeh's version (:class:`~cptlogs.errors.MissingExtraError` without it)."""
    return _bokeh("bokeh").__version__


def _bokeh(name: str) -> Any:
    return optional_module(name, "bokeh", EXTRA, "the report's interactive replay")


def replay_html(model: ReplayModel) -> str:
    """The replay section's HTML (controls, plots, model, Bokeh's and the page's scripts)."""
    embed = _bokeh("bokeh.embed")
    resources = _bokeh("bokeh.resources")
    plot, groups = _map(model)
    layout = _bokeh("bokeh.layouts").column(plot, *_series(model))
    item = _stable_ids(embed.json_item(layout, "cptlogs-replay-plot"))
    bokeh_js = resources.Resources(mode="inline", components=["bokeh"]).js_raw[0]
    packed = base64.b64encode(gzip.compress(bokeh_js.encode("utf-8"), 9, mtime=0))
    speeds = "".join(f'<option value="{s}">x{s}</option>' for s in SPEEDS)
    script = files("cptlogs.report").joinpath("replay.js").read_text(encoding="utf-8")
    return "\n".join([
        f"<style>{STYLE}</style>",
        '<div id="cptlogs-replay">', CONTROLS.format(speeds=speeds), _layers(model, groups),
        '<div id="cptlogs-replay-plot"></div>', "</div>",
        _json_script("cptlogs-replay-model", model.to_json()),
        _json_script("cptlogs-replay-item", item),
        f'<script type="application/octet-stream" id="cptlogs-bokeh">{packed.decode()}</script>',
        f"<script>{script}</script>"])


def _layers(model: ReplayModel, groups: list[list[str]]) -> str:
    """One checkbox per declarer when there are several: it shows and hides the models
    named in ``data-names``; its line gives the declarer's state at t."""
    if not model.others:
        return ""
    colors = [style.DECLARED_COLOR, *(o.color for o in model.others)]
    labels = [model.meta["label"], *(o.label for o in model.others)]
    rows = [LAYER.format(k=k, names=html.escape(json.dumps(names)), color=color,
                         label=html.escape(label))
            for k, (names, color, label) in enumerate(zip(groups, colors, labels, strict=True))]
    return (f'<div id="replay-layers" style="height: {1.4 * len(rows):.1f}em">'
            + "".join(rows) + "</div>")


def _stable_ids(item: dict[str, Any]) -> dict[str, Any]:
    """``item`` with Bokeh's model ids renumbered in order of appearance, so the same
    mission gives the same bytes in any process (Bokeh counts ids per process)."""
    ids: dict[str, str] = {}

    def new(old: str) -> str:
        return ids.setdefault(old, f"m{len(ids) + 1}")

    def walk(node: Any) -> Any:
        if isinstance(node, dict):
            return {k: new(v) if k in ("id", "root_id") and isinstance(v, str) else walk(v)
                    for k, v in node.items()}
        if isinstance(node, list | tuple):
            return [walk(v) for v in node]
        return node

    return walk(item)


def _json_script(element_id: str, doc: Any) -> str:
    text = json.dumps(doc, allow_nan=False, separators=(",", ":")).replace("<", "\\u003c")
    return (f'<script type="application/json" id="{html.escape(element_id)}">'
            f"{text}</script>")


def _empty(*columns: str) -> Any:
    return _bokeh("bokeh.models").ColumnDataSource({c: [] for c in columns})


def _map(model: ReplayModel) -> Any:
    bm = _bokeh("bokeh.models")
    plotting = _bokeh("bokeh.plotting")
    meta = model.meta
    frame = "of the origin" if meta["latlon"] is not None else "in the local frame"
    p = plotting.figure(name="map", width=MAP_SIZE_PX[0], height=MAP_SIZE_PX[1],
                        match_aspect=True, tools="pan,wheel_zoom,box_zoom,reset",
                        active_scroll="wheel_zoom", x_axis_label=f"x (m east {frame})",
                        y_axis_label=f"y (m north {frame})",
                        title=f"mission {meta['mission']}: replay of {meta['method']}")
    whole = [p.line(*(np.concatenate([getattr(t, c) for t in model.track.values()])
                      for c in ("x_m", "y_m")),
                    color="#dddddd", line_width=1, legend_label="whole track")]
    source = meta["source"]
    if source is not None:
        p.circle([source["x_m"]], [source["y_m"]], radius=meta["valid_radius_m"],
                 fill_color=None, line_color="#555555", line_dash="dashed",
                 legend_label=f"{meta['valid_radius_m']:g} m of the true source")
        whole.append(p.scatter([source["x_m"]], [source["y_m"]], marker="x", size=14,
                               line_width=2.5, color=style.SOURCE_COLOR,
                               legend_label="true source"))
    p.x_range = bm.DataRange1d(renderers=whole, range_padding=0.05)
    p.y_range = bm.DataRange1d(renderers=whole, range_padding=0.05)
    posteriors = [model.posterior, *(o.posterior for o in model.others)]
    groups: list[list[str]] = [[] for _ in posteriors]
    mapper = bm.LinearColorMapper(palette=POSTERIOR_PALETTE, nan_color="rgba(0, 0, 0, 0)",
                                  low=-6.0, high=0.0)
    for k, layer in enumerate(posteriors):
        if layer is not None:
            mapper.low = -layer["decades"]
            groups[k].append(_posterior(p, k, mapper).name)
    if any(layer is not None for layer in posteriors):
        p.add_layout(bm.ColorBar(color_mapper=mapper, height=8, title_text_font_size="10px",
                                 title="posterior per cell, decades below the map's maximum"),
                     "below")
    _layer(p, "line", "hits", "odor hits (runs)", color=style.HIT_COLOR, line_width=7,
           line_alpha=0.55, line_cap="round")
    for mode, color in _track_colors(model).items():
        _layer(p, "line", f"track-{mode}", f"track: {mode}", color=color, line_width=2)
    p.add_layout(bm.Arrow(end=bm.VeeHead(size=9, line_color=style.FLOW_COLOR),
                          x_start="x0", y_start="y0", x_end="x1", y_end="y1",
                          line_color=style.FLOW_COLOR, line_width=2,
                          source=_named(_empty("x0", "y0", "x1", "y1"), "flow-arrow")))
    mine = groups[0]
    mine.append(_layer(p, "patch", "box", "SIZ box", fill_color=None,
                       line_color=style.BOX_COLOR, line_width=2).name)
    mine.append(_label_set(p, "box-labels", x="x", y="y", text="text", y_offset=6,
                           source=_named(_empty("x", "y", "text"), "box-label")))
    mine.append(_layer(p, "scatter", "held", "held (last n_m)", size=15, fill_color=None,
                       line_color=HELD_COLOR, line_width=2).name)
    mine.append(_layer(p, "scatter", "members", "n_dec most up-flow", size=11,
                       color=MEMBER_COLOR).name)
    lcdps = _named(_empty("x", "y", "n", "t_last", "utc", "f_dir", "rank", "in_box"), "lcdps")
    dots = _layer(p, "scatter", lcdps, "LCDPs formed", size=7, color=style.LCDP_COLOR)
    mine.append(dots.name)
    mine.append(_label_set(p, "lcdp-labels", x="x", y="y", text="n", x_offset=5, y_offset=4,
                           source=lcdps))
    mine.append(_layer(p, "scatter", "estimate", "estimate at t", marker="cross", size=14,
                       line_width=2, color="black").name)
    mine.append(_layer(p, "scatter", "declared", "declared source", marker="star", size=20,
                       color=style.DECLARED_COLOR, line_color="black").name)
    for k, other in enumerate(model.others, start=1):
        groups[k] += [
            _layer(p, "scatter", f"d{k}-lcdps", None, size=9, fill_color=None,
                   line_color=other.color, line_width=2).name,
            _layer(p, "scatter", f"d{k}-estimate", None, marker="cross", size=14,
                   line_width=2, color=other.color).name,
            _layer(p, "scatter", f"d{k}-declared", f"declared: {other.label}", marker="star",
                   size=20, color=other.color, line_color="black").name]
    _layer(p, "scatter", "vehicle", "vehicle", marker="circle", size=9, fill_color="white",
           line_color="black", line_width=2)
    p.add_tools(bm.HoverTool(renderers=[dots], tooltips=[
        ("LCDP", "@n"), ("T_last", "@t_last{0.00} s (@utc)"), ("flow toward", "@f_dir{0.0} deg"),
        ("up-flow rank", "@rank"), ("in the box", "@in_box")]))
    p.js_on_event("mousemove", _call("pointer(cb_obj.x, cb_obj.y)"))
    p.add_layout(p.legend[0], "right")
    p.legend.click_policy = "hide"
    p.legend.label_text_font_size = "10px"
    p.legend.background_fill_alpha = 0.7
    return p, groups


def _layer(p: Any, glyph: str, source: Any, label: str | None, **style_: Any) -> Any:
    """A glyph of ``p`` drawing ``source`` (a source, or the name of a new empty x/y one)
    with a legend entry of its own (none without ``label``): an empty copy of the glyph
    that never changes and shows and hides the drawn one by its name, so the legend
    refers to nothing that changes (Bokeh redraws a legend, a canvas per entry, whenever
    a model it refers to changes: it was most of a redraw's time)."""
    if isinstance(source, str):
        source = _named(_empty("x", "y"), source)
    name = f"layer-{source.name}"
    drawn = getattr(p, glyph)("x", "y", source=source, name=name, **style_)
    if label is not None:
        entry = getattr(p, glyph)([np.nan], [np.nan], legend_label=label,
                                  name=f"entry-{source.name}", **style_)
        entry.js_on_change("visible", _bokeh("bokeh.models").CustomJS(
            code=f"cb_obj.document.get_model_by_name({json.dumps(name)}).visible = "
                 "cb_obj.visible;"))
    return drawn


def _label_set(p: Any, name: str, **kwargs: Any) -> str:
    """A label set of ``p`` named ``name`` (11 px text); returns its name."""
    p.add_layout(_bokeh("bokeh.models").LabelSet(name=name, text_font_size="11px", **kwargs))
    return name


def _posterior(p: Any, k: int, mapper: Any) -> Any:
    """The image of declarer ``k``'s posterior map (``replay.js`` fills it)."""
    source = _named(_empty("image", "x", "y", "dw", "dh"), f"posterior-{k}")
    return p.image(image="image", x="x", y="y", dw="dw", dh="dh", source=source,
                   color_mapper=mapper, global_alpha=POSTERIOR_ALPHA,
                   name=f"layer-posterior-{k}")


def _track_colors(model: ReplayModel) -> dict[str, str]:
    colors = model.meta["mode_colors"]
    return {mode: colors.get(mode, style.NO_MODE_COLOR) for mode in model.track}


def _named(source: Any, name: str) -> Any:
    source.name = name
    return source


def _call(code: str) -> Any:
    return _bokeh("bokeh.models").CustomJS(
        code=f"if (window.cptlogsReplay) window.cptlogsReplay.{code};")


def _series(model: ReplayModel) -> list[Any]:
    bm = _bokeh("bokeh.models")
    meta = model.meta
    t_range = bm.Range1d(meta["t_start_s"], meta["t_end_s"],
                         bounds=(meta["t_start_s"], meta["t_end_s"]))
    plots = []
    chem = _series_plot("chem", t_range, f"chem ({meta['chem_units']})",
                        (min(model.chem["value"].min(), meta["threshold"]),
                         max(model.chem["value"].max(), meta["threshold"])))
    chem.line(model.chem["t_s"], model.chem["value"], color="#444444", line_width=1)
    chem.add_layout(bm.Span(location=meta["threshold"], dimension="width", line_dash="dashed",
                            line_color=style.OKABE_ITO["vermillion"]))
    plots.append(chem)
    flow = _series_plot("flow", t_range, "flow speed (m/s)",
                        (0.0, max(float(model.flow["speed_mps"].max()), 0.1) * 1.1))
    flow.line(model.flow["t_s"], model.flow["speed_mps"], color=style.OKABE_ITO["blue"])
    flow.yaxis.axis_label_text_color = style.OKABE_ITO["blue"]
    flow.extra_y_ranges = {"dir": bm.Range1d(0, 360, bounds=(0, 360))}
    flow.add_layout(bm.LinearAxis(y_range_name="dir", axis_label="toward (deg)",
                                  axis_label_text_color=style.OKABE_ITO["orange"]), "right")
    flow.scatter(model.flow["t_s"], model.flow["dir_deg"], y_range_name="dir", size=2,
                 color=style.OKABE_ITO["orange"])
    plots.append(flow)
    modes = _series_plot("mode", t_range, "behaviour", (0.0, 1.0))
    colors = _track_colors(model)
    # one named colour column: ``color=[...]`` would give Bokeh several, in an order
    # that changes from process to process, and the report must be the same bytes
    bars = bm.ColumnDataSource({
        "left": model.modes["t0_s"], "right": model.modes["t1_s"],
        "color": [colors.get(m, style.NO_MODE_COLOR) for m in model.modes["mode"]]})
    modes.quad(left="left", right="right", bottom=0, top=1, source=bars,
               fill_color="color", line_color="color")
    modes.yaxis.visible = False
    plots.append(modes)
    if "r_m" in model.evaluations:
        plots.append(_r_plot(model, t_range))
    plots[-1].xaxis.axis_label = meta["time_label"]
    return plots


def _series_plot(name: str, t_range: Any, label: str, y: tuple[float, float],
                 y_axis_type: str = "linear") -> Any:
    bm = _bokeh("bokeh.models")
    low, high = float(y[0]), float(y[1])
    if y_axis_type == "linear":
        pad = (high - low) * 0.05 or 1.0
        low, high = low - pad, high + pad
    p = _bokeh("bokeh.plotting").figure(
        name=f"series-{name}", width=SERIES_SIZE_PX[0], height=SERIES_SIZE_PX[1], x_range=t_range,
        y_range=bm.Range1d(low, high, bounds=(low, high)), y_axis_type=y_axis_type,
        tools="ypan,xwheel_zoom,reset", active_drag="ypan", active_scroll="xwheel_zoom",
        y_axis_label=label, toolbar_location=None)
    p.add_layout(bm.Span(name=f"cursor-{name}", location=t_range.start, dimension="height",
                         line_color="black", line_width=1.5, level="overlay"))
    p.js_on_event("tap", _call("setTime(cb_obj.x)"))
    p.js_on_event("pan", _call("setTime(cb_obj.x)"))
    return p


def _r_plot(model: ReplayModel, t_range: Any) -> Any:
    bm = _bokeh("bokeh.models")
    meta = model.meta
    rows = model.evaluations[model.evaluations["r_m"].notna()]
    eps = meta["params"]["eps_m"]
    r = rows["r_m"].to_numpy(float)
    values = [*r, eps]
    low, high = min(values), max(values)
    log = high > 50 * max(low, 1e-9)
    span = (low / 1.5, high * 1.5) if log else (0.0, high)
    p = _series_plot("r", t_range, "R (m)", span, "log" if log else "linear")
    source = bm.ColumnDataSource({
        "t": rows["t_eval_s"], "r": r, "k": rows.index.to_numpy() + 1,
        "decision": ["declares (R <= eps)" if d else "no declaration (R > eps)"
                     for d in rows["declared"]],
        "color": [style.OKABE_ITO["reddish purple"] if d else "#444444"
                  for d in rows["declared"]]})
    dots = p.scatter("t", "r", source=source, size=7, color="color")
    p.add_layout(bm.Span(location=eps, dimension="width", line_dash="dashed",
                         line_color=style.OKABE_ITO["vermillion"]))
    p.add_tools(bm.HoverTool(renderers=[dots], tooltips=[
        ("evaluation", "@k"), ("t_eval", "@t{0.00} s"), ("R", "@r{0.00} m"),
        ("decision", "@decision")]))
    return p
