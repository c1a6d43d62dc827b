"""``cptlogs report MISSION -o report.html``: the one-file HTML report (cptlogs.report.html).

The report's library is imported when the command runs: its help loads none of it."""

from pathlib import Path

import click

from cptlogs.cli.siz_options import replays, report_options

PATH = click.Path(path_type=Path)

EXAMPLES = """\b
Examples:
  cptlogs report out/duck -o out/report.html
  cptlogs report out/duck --sweep out/sweep.parquet --montecarlo out/mc1000 -o out/all.html
  cptlogs report out/duck --compare out/compare.parquet -o out/compare.html
  cptlogs report out/duck --method siz_m --method likelihood --method upflow_cluster:k=2"""


@report_options
@click.command(epilog=EXAMPLES)
@click.argument("mission", type=click.Path(file_okay=False, path_type=Path))
@click.option("-o", "--output", type=PATH, default=Path("report.html"), show_default=True,
              help="The HTML file.")
@click.option("--sweep", "sweep_file", type=PATH,
              help="Add a section on this sweep (cptlogs sweep -o)  [default: none].")
@click.option("--montecarlo", "results", type=click.Path(file_okay=False, path_type=Path),
              help="Add a section on this Monte Carlo campaign (cptlogs sim montecarlo -o)  "
                   "[default: none].")
@click.option("--compare", "comparison", type=PATH,
              help="Add a section on this comparison of declarers (cptlogs compare -o)  "
                   "[default: none].")
@click.option("--force", is_flag=True, help="Replace an existing output cptlogs wrote.")
def report(mission: Path, output: Path, sweep_file: Path | None, results: Path | None,
           comparison: Path | None, force: bool, **siz) -> None:
    """Write one self-contained HTML report of MISSION (figures embedded, no network)."""
    from cptlogs.dataset import Mission
    from cptlogs.files.outputs import HTML, check_output
    from cptlogs.replay.compare import read_compare
    from cptlogs.report.html import CompareSection, SweepSection, report_html, write_report
    from cptlogs.report.sweepplot import read_sweep
    from cptlogs.sim.report import campaign_section

    inputs = [p for p in (mission, sweep_file, results, comparison) if p is not None]
    check_output(output, HTML, force, inputs)
    m = Mission.open(mission)
    sweep = SweepSection(read_sweep(sweep_file), str(sweep_file)) if sweep_file else None
    campaign = campaign_section(results) if results else None
    compared = CompareSection(read_compare(comparison), str(comparison)) if comparison else None
    replayed = replays(m, **siz)
    first, others = (replayed[0], replayed[1:]) if replayed else (None, [])
    write_report(report_html(m, first, sweep, campaign, compare=compared, others=others),
                 output, force=force)
    click.echo(f"wrote {output}")
