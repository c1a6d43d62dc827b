"""``cptlogs plot map|flow|lcdp|sweep|montecarlo``: one figure each (cptlogs.report), saved as PNG,
SVG or PDF by the output's suffix, atomically and never over a file without --force."""

from pathlib import Path

import click

from cli.sim_results import campaign_section
from cli.siz_options import replay, siz_options
from cptlogs.atomic import check_writable
from cptlogs.dataset import Mission
from cptlogs.report.errors import ReportError
from cptlogs.report.flowplot import flow_figure
from cptlogs.report.lcdpplot import lcdp_figure
from cptlogs.report.mapplot import map_figure
from cptlogs.report.montecarlo import montecarlo_figure
from cptlogs.report.output import DEFAULT_DPI, check_dpi, figure_format, save_figure
from cptlogs.report.sweepplot import AGGREGATES, METRICS, read_sweep, sweep_figure

PATH = click.Path(path_type=Path)
MISSION = click.Path(file_okay=False, path_type=Path)


def output_options(default: str):
    """``-o/--output`` (default ``default``), ``--dpi`` and ``--force``."""
    def decorate(f):
        f = click.option("--force", is_flag=True, help="Replace an existing output.")(f)
        f = click.option("--dpi", default=DEFAULT_DPI, show_default=True, type=float,
                         help="Resolution of PNG output, dots per inch.")(f)
        return click.option("-o", "--output", type=PATH, default=Path(default),
                            show_default=True, help="Figure file: .png, .svg or .pdf.")(f)
    return decorate


def _check_output(output: Path, dpi: float, force: bool) -> None:
    figure_format(output)
    check_dpi(dpi)
    check_writable(output, force)


def _save(fig, output: Path, dpi: float, force: bool) -> None:
    save_figure(fig, output, dpi=dpi, force=force)
    click.echo(f"wrote {output}")


@click.group()
def plot() -> None:
    """Figures of a mission or a sweep (PNG by default, SVG or PDF by the -o suffix)."""


@siz_options
@plot.command("map")
@click.argument("mission", type=MISSION)
@output_options("map.png")
def map_cmd(mission: Path, output: Path, dpi: float, force: bool, **siz) -> None:
    """Map of MISSION: track by behaviour, hits, LCDPs, SIZ box, declared and true source."""
    _check_output(output, dpi, force)
    m = Mission.open(mission)
    _save(map_figure(m, replay(m, **siz)), output, dpi, force)


@plot.command("flow")
@click.argument("mission", type=MISSION)
@output_options("flow.png")
def flow_cmd(mission: Path, output: Path, dpi: float, force: bool) -> None:
    """Flow speed and direction of MISSION against time."""
    _check_output(output, dpi, force)
    _save(flow_figure(Mission.open(mission)), output, dpi, force)


@siz_options
@plot.command("lcdp")
@click.argument("mission", type=MISSION)
@output_options("lcdp.png")
def lcdp_cmd(mission: Path, output: Path, dpi: float, force: bool, **siz) -> None:
    """Odor hits and LCDPs of MISSION, and R of each SIZ_M evaluation against time."""
    _check_output(output, dpi, force)
    m = Mission.open(mission)
    _save(lcdp_figure(m, replay(m, **siz, required=True)), output, dpi, force)


def _fixed(values: tuple[str, ...]) -> dict[str, str]:
    fixed = {}
    for text in values:
        name, sep, value = text.partition("=")
        if not sep or not name.strip() or not value.strip():
            raise ReportError(f"--fix {text!r}: expected NAME=VALUE, e.g. --fix n-m=6")
        fixed[name.strip()] = value.strip()
    return fixed


@plot.command("sweep")
@click.argument("sweep", type=PATH)
@click.option("--x", "x", default="eps", show_default=True, help="Parameter across.")
@click.option("--y", "y", default="n-dec", show_default=True, help="Parameter up.")
@click.option("--metric", type=click.Choice(tuple(METRICS)), default="success",
              show_default=True, help="success rate, mean error (m) or mean time (s).")
@click.option("--fix", multiple=True, metavar="NAME=VALUE",
              help="Keep only this value of another parameter (repeatable).")
@click.option("--agg", type=click.Choice(AGGREGATES), default="mean", show_default=True,
              help="How the combinations left in a cell are combined.")
@click.option("--radius", default=10.0, show_default=True, help="Success radius, m.")
@output_options("sweep.png")
def sweep_cmd(sweep: Path, x: str, y: str, metric: str, fix: tuple[str, ...], agg: str,
              radius: float, output: Path, dpi: float, force: bool) -> None:
    """Heatmap of a sweep metric (cptlogs sweep -o SWEEP) over two parameters."""
    _check_output(output, dpi, force)
    fig = sweep_figure(read_sweep(sweep), x, y, metric, _fixed(fix), agg, radius)
    _save(fig, output, dpi, force)


@plot.command("montecarlo")
@click.argument("results", type=click.Path(file_okay=False, path_type=Path))
@output_options("montecarlo.png")
def montecarlo_cmd(results: Path, output: Path, dpi: float, force: bool) -> None:
    """Error, identification time and outcomes of a Monte Carlo campaign beside Table II."""
    _check_output(output, dpi, force)
    section = campaign_section(results)
    _save(montecarlo_figure(section.runs, section.campaign, section.paper), output, dpi, force)
