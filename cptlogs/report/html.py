"""The one-file HTML report of a mission: the ``info`` summary, the declaration and its
parameters, the map, flow and LCDP figures, the LCDP table, the provenance of the inputs,
and optionally a sweep section.

Everything is inside the file (figures as base64 PNG, styles inline): it opens without
network access and can be mailed as is.  All text from the mission is escaped.
"""

import base64
import html
import json
import logging
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure

from cptlogs import __version__
from cptlogs.dataset import Mission
from cptlogs.dataset.meta import IngestRecord
from cptlogs.dataset.summary import input_notes, profile_options, summarize
from cptlogs.errors import MissingExtraError
from cptlogs.evaluation.table2 import Table2
from cptlogs.files.atomic import atomic_file
from cptlogs.files.outputs import HTML, HTML_META
from cptlogs.humanfmt import count, offset_s
from cptlogs.replay.compare import NONE_NOTE, side_by_side
from cptlogs.replay.declare import Declaration
from cptlogs.replay.lcdp import REQUIRED_STREAMS
from cptlogs.replay.sweep import summarize as summarize_sweep
from cptlogs.report import layers
from cptlogs.report.compareplot import compare_figure
from cptlogs.report.flowplot import flow_figure
from cptlogs.report.lcdpplot import lcdp_figure
from cptlogs.report.mapplot import map_figure
from cptlogs.report.montecarlo import montecarlo_figure
from cptlogs.report.output import figure_bytes
from cptlogs.report.quantities import cell_text, is_number, quantity_format
from cptlogs.report.replaymodel import declarer_labels, replay_model
from cptlogs.report.sweepplot import sweep_figure

log = logging.getLogger(__name__)

FIGURE_PX_PER_IN = 100
"""CSS pixels per figure inch: an 8 pt legend is 11 px, a 9 pt title 12.5 px, and the
11 in map fills the 1100 px text column."""
REPORT_DPI = 2 * FIGURE_PX_PER_IN
"""PNG resolution of the report's figures: two image pixels per CSS pixel, sharp on the
high-density screens of most laptops."""
COLUMN_PX = 1100
"""The text column (CSS px); every figure and table is kept inside it."""
MONTECARLO_SIZE_IN = (11.0, 4.6)
"""The Monte Carlo figure in the report: as wide as the column (13 in on its own)."""
STYLE = f"""
body {{ font-family: system-ui, sans-serif; max-width: {COLUMN_PX}px; margin: 2em auto;
  padding: 0 1em; color: #222; }}
h1 {{ font-size: 1.5em; }} h2 {{ font-size: 1.2em; margin-top: 2em;
  border-bottom: 1px solid #ccc; }}
pre {{ background: #f6f6f6; padding: 0.8em; overflow-x: auto; }}
div.table {{ max-width: 100%; overflow-x: auto; }}
table {{ border-collapse: collapse; font-size: 0.9em; margin: 0.5em 0; }}
th, td {{ border: 1px solid #ccc; padding: 0.2em 0.6em; text-align: left;
  overflow-wrap: anywhere; }}
th {{ background: #eee; }} td.num {{ text-align: right; font-variant-numeric: tabular-nums;
  overflow-wrap: normal; white-space: nowrap; }}
img {{ max-width: 100%; height: auto; }} .note {{ color: #666; font-style: italic; }}
"""


@dataclass(frozen=True)
class MonteCarloSection:
    """A Monte Carlo campaign to add to the report: its per-run table, the campaign's and
    the paper's Table II (see :mod:`cptlogs.report.montecarlo`) and the table rows
    ``(heading, campaign, paper)`` to print."""

    runs: pd.DataFrame
    campaign: Table2
    paper: Table2 | None
    rows: Sequence[tuple[str, str, str]]
    source: str


@dataclass(frozen=True)
class SweepSection:
    """A sweep to add to the report: its rows and the heatmap's choices
    (see :func:`cptlogs.report.sweepplot.sweep_figure`)."""

    rows: pd.DataFrame
    source: str
    x: str = "eps"
    y: str = "n_dec"
    metric: str = "success"
    agg: str = "best"
    radius_m: float = 10.0
    top: int = 10


@dataclass(frozen=True)
class CompareSection:
    """A comparison of declarers to add to the report: its rows
    (:func:`cptlogs.replay.compare.read_compare`) and where they came from."""

    rows: pd.DataFrame
    source: str
    size_in: tuple[float, float] = (11.0, 4.6)


def report_html(mission: Mission, result: Declaration | None,
                sweep: SweepSection | None = None, montecarlo: MonteCarloSection | None = None,
                dpi: float = REPORT_DPI, compare: CompareSection | None = None,
                replay: bool = True, others: Sequence[Declaration] = ()) -> str:
    """The report of ``mission`` (and of its replay ``result``, ``None`` when it cannot be
    replayed) as one HTML document; ``sweep``, ``montecarlo`` and ``compare`` add their
    sections.  ``replay`` adds the interactive replay of ``result`` when the optional
    package Bokeh is installed (:mod:`cptlogs.report.replayview`; without it one line of
    the report and a log line say how to install it); ``others`` (more replays of
    ``mission``, other declarers) are layers of their own in it and rows of a table of
    the declarers."""
    parts = [f"<h1>cptlogs report: mission {_e(mission.meta.mission_id)}</h1>",
             f"<p>Made by cptlogs {_e(__version__)} from "
             f"<code>{_e(str(mission.path or '(in memory)'))}</code>.</p>",
             "<h2>Summary</h2>",
             f"<pre>{_e(summarize(mission).to_text(provenance=False))}</pre>",
             *_declaration(mission, result),
             *_declarers(result, others),
             *(_replay(mission, result, others) if replay else []),
             *_figures(mission, result, dpi),
             *_provenance(mission)]
    if mission.meta.attributes:
        parts += ["<h2>Producer attributes</h2>",
                  f"<pre>{_e(json.dumps(mission.meta.attributes, indent=2))}</pre>"]
    if sweep is not None:
        parts += _sweep(sweep, dpi)
    if montecarlo is not None:
        parts += _montecarlo(montecarlo, dpi)
    if compare is not None:
        parts += _compare(compare, dpi)
    title = f"cptlogs report: {mission.meta.mission_id}"
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            f"{HTML_META}\n"
            f"<title>{_e(title)}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n"
            + "\n".join(parts) + "\n</body>\n</html>\n")


def write_report(text: str, path: Path | str, force: bool = False) -> Path:
    """Write the HTML ``text`` to ``path`` atomically; an existing file needs ``force``."""
    path = Path(path)
    with atomic_file(path, force=force, kind=HTML) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return path


def _e(text: object) -> str:
    return html.escape(str(text), quote=True)


def _img(fig: Figure, alt: str, dpi: float) -> str:
    """The figure as an embedded PNG of ``dpi``, shown at :data:`FIGURE_PX_PER_IN`."""
    data = base64.b64encode(figure_bytes(fig, "png", dpi)).decode("ascii")
    width, height = (round(v * FIGURE_PX_PER_IN) for v in fig.get_size_inches())
    return (f'<img alt="{_e(alt)}" src="data:image/png;base64,{data}" width="{width}" '
            f'height="{height}">')


def _note(text: str) -> str:
    return f'<p class="note">{_e(text)}</p>'


def table_html(headers: Sequence[str], rows: Iterable[Sequence[object]],
               formats: Sequence[str | None] | None = None) -> str:
    """An HTML table (in a ``div.table`` that scrolls rather than leave the column);
    numbers are right-aligned, floats in their column's format spec (``formats``, else
    :func:`~cptlogs.report.quantities.quantity_format` of the header), booleans
    ``yes``/``no``, NaN ``n/a`` (:func:`~cptlogs.report.quantities.cell_text`), every
    cell escaped."""
    specs = list(formats) if formats is not None else [quantity_format(h) for h in headers]
    head = "".join(f"<th>{_e(h)}</th>" for h in headers)
    body = ["<tr>" + "".join(_cell(v, spec) for v, spec in zip(row, specs, strict=True))
            + "</tr>" for row in rows]
    return f"<div class=\"table\"><table><tr>{head}</tr>{''.join(body)}</table></div>"


def field_table(headers: Sequence[str], fields: Iterable[tuple[str, object]]) -> str:
    """A two-column table of ``(name, value)`` rows, each value in its name's format."""
    head = "".join(f"<th>{_e(h)}</th>" for h in headers)
    body = [f"<tr><td>{_e(name)}</td>{_cell(value, quantity_format(name))}</tr>"
            for name, value in fields]
    return f"<div class=\"table\"><table><tr>{head}</tr>{''.join(body)}</table></div>"


def _cell(value: object, spec: str | None) -> str:
    kind = ' class="num"' if is_number(value) else ""
    return f"<td{kind}>{_e(cell_text(value, spec))}</td>"


def _declaration(mission: Mission, result: Declaration | None) -> list[str]:
    parts = ["<h2>Source declaration (SIZ_M replay)</h2>"]
    if result is None:
        missing = [s for s in REQUIRED_STREAMS if mission.table_or_none(s) is None]
        why = (f": the mission has no {' or '.join(missing)} stream (the replay needs chem, "
               "nav and flow)") if missing else ""
        return [*parts, _note(f"Not replayed{why}.")]
    doc = result.to_json()
    params = doc.pop("params")
    parts.append(f"<p><strong>{_e(layers.outcome_text(result))}</strong></p>")
    parts.append(field_table(("parameter", "value"), params.items()))
    parts.append(field_table(("result", "value"), [(k, v) for k, v in doc.items()
                                                    if k != "mission"]))
    return parts


def _declarers(result: Declaration | None, others: Sequence[Declaration]) -> list[str]:
    """With other declarers, one row per declarer: its outcome as ``declare`` reports it."""
    if result is None or not others:
        return []
    results = [result, *others]
    rows = [(label, r.declared, r.t_s, r.x_m, r.y_m, r.error_m, r.n_lcdps)
            for label, r in zip(declarer_labels(results), results, strict=True)]
    return ["<h2>Declarers replayed</h2>",
            table_html(("declarer", "declared", "t_s", "x_m", "y_m", "error_m",
                        "evaluations"), rows)]


def _replay(mission: Mission, result: Declaration | None,
            others: Sequence[Declaration] = ()) -> list[str]:
    """The interactive replay section; a note when there is nothing to replay, and one
    saying how to get it (and a log line) without Bokeh."""
    from cptlogs.report import replayview

    parts = ["<h2>Replay: the declaration in time</h2>"]
    if result is None:
        return [*parts, _note("No replay: the mission was not replayed.")]
    try:
        replayview.bokeh_version()
    except MissingExtraError as err:
        log.info("report without its interactive replay: %s", err)
        return [*parts, _note(f"No interactive replay: {err}")]
    return [*parts, replayview.replay_html(replay_model(mission, result, others))]


def _figures(mission: Mission, result: Declaration | None, dpi: float) -> list[str]:
    parts = ["<h2>Map</h2>"]
    if mission.table_or_none("nav") is None:
        parts.append(_note("No map: the mission has no nav stream."))
    else:
        parts.append(_img(map_figure(mission, result), "mission map", dpi))
    parts.append("<h2>Flow</h2>")
    if mission.table_or_none("flow") is None:
        parts.append(_note("No flow plot: the mission has no flow stream."))
    else:
        parts.append(_img(flow_figure(mission), "flow speed and direction", dpi))
    parts.append("<h2>Odor hits, LCDPs and SIZ_M evaluations</h2>")
    if result is None:
        parts.append(_note("No LCDP plot: the mission was not replayed."))
    elif "r_m" not in result.lcdps:
        parts.append(_note(f"No LCDP plot: method {result.method.name} has no SIZ box."))
    else:
        parts.append(_img(lcdp_figure(mission, result), "odor hits and LCDPs", dpi))
        parts.append(_lcdp_table(result))
    return parts


def _lcdp_table(result: Declaration) -> str:
    t = result.lcdps
    rows = ((i + 1, r.t_last_s, r.x_m, r.y_m, r.f_dir_deg, r.f_mag_mps, r.t_eval_s, r.r_m,
             bool(r.declared)) for i, r in enumerate(t.itertuples()))
    columns = ("t_last_s", "x_m", "y_m", "f_dir_deg", "f_mag_mps", "t_eval_s", "r_m")
    return table_html(("LCDP", "t_last (s)", "x (m)", "y (m)", "flow toward (deg)",
                       "flow (m/s)", "t_eval (s)", "R (m)", "R <= eps"), rows,
                      [None, *map(quantity_format, columns), None])


def _provenance(mission: Mission) -> list[str]:
    rows = [(p.file, p.format, p.sha256, "yes" if p.complete else "no (damaged or truncated)",
             int(p.messages), ", ".join(p.ignored)) for p in mission.meta.provenance]
    if not rows:
        return ["<h2>Provenance</h2>", _note("No input files recorded (simulated or built).")]
    return ["<h2>Provenance</h2>",
            table_html(("file", "format", "SHA-256", "complete", "records", "ignored"), rows),
            *_ingest(mission.meta.ingest)]


def _ingest(record: IngestRecord | None) -> list[str]:
    """What ingest did: each input's streams, spans and time offsets, its notes, the
    profile's offsets and the notes on the merge (``mission.json`` ``ingest``)."""
    if record is None:
        return []
    rows = [(entry.path, name, stream.rows, stream.start_utc, stream.end_utc,
             offset_s(stream.time_offset_s) if stream.time_offset_s else "")
            for entry in record.inputs for name, stream in entry.streams.items()]
    notes = [(entry.path, note) for entry in record.inputs for note in input_notes(entry)]
    notes += [("merge", note) for note in record.notes]
    options = ", ".join(profile_options(record))
    return [table_html(("input", "stream", "rows", "start (UTC)", "end (UTC)",
                        "time offset"), rows),
            _note(f"Ingest profile {record.profile_name}" + (f": {options}." if options
                                                               else ".")),
            table_html(("input", "note"), notes)]


def _sweep(sweep: SweepSection, dpi: float) -> list[str]:
    fig = sweep_figure(sweep.rows, sweep.x, sweep.y, sweep.metric, agg=sweep.agg,
                       radius_m=sweep.radius_m)
    best = summarize_sweep(sweep.rows, sweep.radius_m).head(sweep.top)
    return [f"<h2>Parameter sweep: <code>{_e(sweep.source)}</code></h2>",
            _img(fig, "sweep heatmap", dpi),
            f"<p>Best {len(best)} combinations over all missions (success within "
            f"{sweep.radius_m:g} m):</p>",
            table_html(best.columns, best.itertuples(index=False))]


def _montecarlo(section: MonteCarloSection, dpi: float) -> list[str]:
    fig = montecarlo_figure(section.runs, section.campaign, section.paper,
                            size_in=MONTECARLO_SIZE_IN)
    return [f"<h2>Monte Carlo campaign: <code>{_e(section.source)}</code></h2>",
            _img(fig, "Monte Carlo error, time and outcomes", dpi),
            table_html(("Table II", "this campaign", "paper"), section.rows)]


def _compare(section: CompareSection, dpi: float) -> list[str]:
    labels, rows = side_by_side(section.rows)
    skipped = section.rows.attrs.get("skipped", [])
    note = [_note(f"{count(len(skipped), 'mission')} without a known source skipped.")
            ] if skipped else []
    return [f"<h2>Declarers compared: <code>{_e(section.source)}</code></h2>",
            _img(compare_figure(section.rows, section.size_in),
                 "declarers: error CDF, identification times, outcomes", dpi),
            table_html(("Table II", *labels), rows),
            _note(NONE_NOTE), *note]
