"""``cptlogs plot map|flow|lcdp|sweep|montecarlo|compare|plume``: one figure each (cptlogs.report),
saved as PNG, SVG or PDF by the output's suffix (plume --animate: GIF), atomically and never
over a file without --force.

The figures (matplotlib), the dataset and the simulator are imported when a command
runs, so the help shows the choices of cptlogs.report.choices and loads none of them."""

from pathlib import Path

import click

from cptlogs.cli.hints import HintGroup, name_flags
from cptlogs.cli.sim import SNAPSHOTS_FLAG
from cptlogs.cli.siz_options import replay, siz_options
from cptlogs.report.choices import AGGREGATES, DEFAULT_DPI, METRICS, TIME_AXES
from cptlogs.report.errors import ReportError

GIF_DPI = 60

PATH = click.Path(path_type=Path)
MISSION = click.Path(file_okay=False, path_type=Path)


def _examples(*commands: str) -> str:
    """A help epilog listing ``cptlogs plot COMMAND`` examples (unwrapped)."""
    return "\b\nExamples:\n" + "\n".join(f"  cptlogs plot {c}" for c in commands)


def output_options(default: str, dpi: float | None = DEFAULT_DPI,
                   dpi_help: str = "Resolution of PNG output, dots per inch."):
    """``-o/--output`` (default ``default``), ``--dpi`` and ``--force``."""
    def decorate(f):
        f = click.option("--force", is_flag=True,
                         help="Replace an existing output cptlogs wrote.")(f)
        f = click.option("--dpi", default=dpi, show_default=dpi is not None, type=float,
                         help=dpi_help)(f)
        return click.option("-o", "--output", type=PATH, default=Path(default),
                            show_default=True, help="Figure file: .png, .svg or .pdf.")(f)
    return decorate


def _check_output(output: Path, dpi: float, force: bool, source: Path) -> None:
    """Check the figure file ``output`` (it may not be inside ``source``, the input) and dpi."""
    from cptlogs.report.output import check_dpi, check_figure_output

    check_figure_output(output, force, inputs=(source,))
    check_dpi(dpi)


def _save(fig, output: Path, dpi: float, force: bool) -> None:
    from cptlogs.report.output import save_figure

    save_figure(fig, output, dpi=dpi, force=force)
    click.echo(f"wrote {output}")


@click.group(cls=HintGroup,
             epilog=_examples("map out/duck -o map.png", "flow out/duck -o flow.svg"))
def plot() -> None:
    """Figures of a mission, a sweep or a Monte Carlo campaign (PNG, SVG or PDF by -o)."""


@siz_options
@plot.command("map", short_help="Map: track, hits, LCDPs, SIZ box, sources.",
              epilog=_examples("map out/duck -o map.png", "map out/duck --eps 3 -o map.pdf"))
@click.argument("mission", type=MISSION)
@output_options("map.png")
def map_cmd(mission: Path, output: Path, dpi: float, force: bool, **siz) -> None:
    """Map of MISSION: track by behaviour, hits, LCDPs, SIZ box, declared and true source."""
    from cptlogs.dataset import Mission
    from cptlogs.report.mapplot import map_figure

    _check_output(output, dpi, force, mission)
    m = Mission.open(mission)
    _save(map_figure(m, replay(m, **siz)), output, dpi, force)


@plot.command("flow", short_help="Flow speed and direction against time.",
              epilog=_examples("flow out/duck -o flow.png", "flow out/duck --time utc -o flow.svg"))
@click.argument("mission", type=MISSION)
@click.option("--time", "time_axis", type=click.Choice(TIME_AXES), default="s",
              show_default=True, help="Time axis: s since t0, or UTC clock time.")
@output_options("flow.png")
def flow_cmd(mission: Path, time_axis: str, output: Path, dpi: float, force: bool) -> None:
    """Flow speed and direction of MISSION against time."""
    from cptlogs.dataset import Mission
    from cptlogs.report.flowplot import flow_figure

    _check_output(output, dpi, force, mission)
    _save(flow_figure(Mission.open(mission), time=time_axis), output, dpi, force)


@siz_options
@plot.command("lcdp", short_help="Hits, LCDPs and SIZ_M's R against time.",
              epilog=_examples("lcdp out/duck -o lcdp.png", "lcdp out/duck --lam 8 -o lcdp.svg"))
@click.argument("mission", type=MISSION)
@output_options("lcdp.png")
def lcdp_cmd(mission: Path, output: Path, dpi: float, force: bool, **siz) -> None:
    """Odor hits and LCDPs of MISSION, and R of each SIZ_M evaluation against time."""
    from cptlogs.dataset import Mission
    from cptlogs.report.lcdpplot import lcdp_figure

    _check_output(output, dpi, force, mission)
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


@plot.command("sweep", short_help="Heatmap of a sweep metric over two parameters.",
              epilog=_examples("sweep out/sweep.parquet -o sweep.png",
                               "sweep out/sweep.parquet --x eps --y lam --fix n-m=6 -o s.png"))
@click.argument("sweep", type=PATH)
@click.option("--x", "x", default="eps", show_default=True, metavar="NAME",
              help="Parameter across.")
@click.option("--y", "y", default="n-dec", show_default=True, metavar="NAME",
              help="Parameter up.")
@click.option("--metric", type=click.Choice(tuple(METRICS)), default="success",
              show_default=True, help="success rate, mean error (m) or mean time (s).")
@click.option("--fix", multiple=True, metavar="NAME=VALUE",
              help="Keep only this value of another parameter (repeatable)  [default: none].")
@click.option("--agg", type=click.Choice(AGGREGATES), default="mean", show_default=True,
              help="How the combinations left in a cell are combined.")
@click.option("--radius", default=10, type=float, show_default=True, help="Success radius, m.")
@output_options("sweep.png")
def sweep_cmd(sweep: Path, x: str, y: str, metric: str, fix: tuple[str, ...], agg: str,
              radius: float, output: Path, dpi: float, force: bool) -> None:
    """Heatmap of a sweep metric (cptlogs sweep -o SWEEP) over two parameters."""
    from cptlogs.report.sweepplot import read_sweep, sweep_figure

    _check_output(output, dpi, force, sweep)
    fig = sweep_figure(read_sweep(sweep), x, y, metric, _fixed(fix), agg, radius)
    _save(fig, output, dpi, force)


@plot.command("montecarlo", short_help="Monte Carlo errors, times, outcomes.",
              epilog=_examples("montecarlo out/mc1000 -o montecarlo.png"))
@click.argument("results", type=click.Path(file_okay=False, path_type=Path))
@output_options("montecarlo.png")
def montecarlo_cmd(results: Path, output: Path, dpi: float, force: bool) -> None:
    """Error, identification time and outcomes of a Monte Carlo campaign beside Table II."""
    from cptlogs.report.montecarlo import montecarlo_figure
    from cptlogs.sim.report import campaign_section

    _check_output(output, dpi, force, results)
    section = campaign_section(results)
    _save(montecarlo_figure(section.runs, section.campaign, section.paper), output, dpi, force)


PLUME_EXAMPLES = f"""\b
Examples:
  cptlogs sim run --seed 7 {SNAPSHOTS_FLAG} 1 -o out/sim7-plume
  cptlogs plot plume out/sim7-plume --t 60 -o plume.png
  cptlogs plot plume out/sim7-plume --animate plume.gif --from 0 --to 120 --every 10"""
"""The plume examples: a sequence that runs as written (the mission simulated with
snapshots first)."""


@plot.command("compare", short_help="Declarers compared: error CDF, times, outcomes.",
              epilog=_examples("compare out/compare.parquet -o compare.png"))
@click.argument("comparison", type=PATH)
@output_options("compare.png")
def compare_cmd(comparison: Path, output: Path, dpi: float, force: bool) -> None:
    """Error CDF, identification times and outcomes per declarer of a comparison
    (cptlogs compare -o COMPARISON)."""
    from cptlogs.replay.compare import read_compare
    from cptlogs.report.compareplot import compare_figure

    _check_output(output, dpi, force, comparison)
    _save(compare_figure(read_compare(comparison)), output, dpi, force)


@plot.command("plume", short_help="Filaments and concentration of a simulated mission.",
              epilog=PLUME_EXAMPLES)
@click.argument("mission", type=MISSION)
@click.option("--t", "t_s", type=float,
              help="Time, s since t0 (the nearest snapshot is drawn)  [default: none].")
@click.option("--animate", type=PATH,
              help="Write an animated GIF of the snapshots instead  [default: none].")
@click.option("--from", "start_s", type=float,
              help="First time of the animation, s  [default: the first snapshot].")
@click.option("--to", "end_s", type=float,
              help="Last time of the animation, s  [default: the last snapshot].")
@click.option("--every", "every_s", type=float,
              help="Seconds between animation frames  [default: every snapshot].")
@click.option("--fps", default=5, type=float, show_default=True,
              help="Animation frames per second.")
@click.option("--no-field", is_flag=True, help="Filaments only, no concentration field.")
@output_options("plume.png", dpi=None,
                dpi_help=f"Dots per inch  [default: {DEFAULT_DPI:g}, {GIF_DPI} for --animate].")
def plume_cmd(mission: Path, t_s: float | None, animate: Path | None, start_s: float | None,
              end_s: float | None, every_s: float | None, fps: float, no_field: bool,
              output: Path, dpi: float | None, force: bool) -> None:
    """Filaments, concentration field, flow field and vehicle of a simulated MISSION at --t,
    or an animated GIF (--animate OUT.gif) over --from .. --to."""
    from cptlogs.dataset import Mission
    from cptlogs.report.output import STILL_FORMATS, check_dpi, check_figure_output
    from cptlogs.report.plume import (
        SNAPSHOT_OPTION,
        animate_plume,
        frame_times,
        plume_extent,
        plume_figure,
        read_flowfield,
        read_snapshots,
    )
    from cptlogs.sim.mission import FLOWFIELD_FILE, SNAPSHOT_FILE
    from cptlogs.sim.report import ANIMATION_CELLS, FIELD_CELLS, field_maker

    name_flags({SNAPSHOT_OPTION: f"cptlogs sim run {SNAPSHOTS_FLAG} EVERY_S"})
    if (t_s is None) == (animate is None):
        raise ReportError("give --t SECONDS for one figure or --animate OUT.gif for a GIF")
    check_figure_output(animate or output, force, inputs=(mission,),
                        allowed=(".gif",) if animate else STILL_FORMATS)
    dpi = check_dpi(dpi or (GIF_DPI if animate else DEFAULT_DPI))
    m = Mission.open(mission)
    filaments = read_snapshots(mission / SNAPSHOT_FILE)
    flow = read_flowfield(mission / FLOWFIELD_FILE)
    cells = ANIMATION_CELLS if animate else FIELD_CELLS
    field = None if no_field else field_maker(m, plume_extent(m, filaments), cells)
    if animate is None:
        if t_s is not None:  # one of the two is given (checked above)
            _save(plume_figure(m, filaments, t_s, field, flow=flow), output, dpi, force)
        return
    times = frame_times(filaments, start_s, end_s, every_s)
    animate_plume(m, filaments, times, animate, field, fps=fps, dpi=dpi, force=force,
                  flow=flow)
    click.echo(f"wrote {animate} ({len(times)} frames)")
