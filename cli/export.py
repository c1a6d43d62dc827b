"""``cptlogs export MISSION --to FORMAT -o PATH``: a mission for other tools (cptlogs.export).

The declare options choose the declaration whose LCDPs, SIZ box and declared source
the export carries (none when the mission lacks chem, nav or flow).  The formats'
table is light; the dataset and the writers are imported when the command runs.
"""

from pathlib import Path

import click

from cptlogs.cli.siz_options import replay, siz_options
from cptlogs.cli.writers import WriterChoice, summaries
from cptlogs.export.registry import EXPORT, lookup

EXAMPLES = """\b
Examples:
  cptlogs export out/duck --to netcdf -o out/duck.nc
  cptlogs export out/duck --to geojson -o out/duck.geojson --eps 3
  cptlogs export out/duck --to kml -o out/duck.kml
  cptlogs export out/sci --to csv -o out/sci-csv
  cptlogs export out/duck --to foxglove -o out/duck-foxglove.mcap"""


@siz_options
@click.command("export", epilog=EXAMPLES)
@click.argument("mission", type=click.Path(file_okay=False, path_type=Path))
@click.option("--to", "to", required=True, type=WriterChoice(EXPORT),
              help=f"Output format ({summaries(EXPORT)}).")
@click.option("-o", "--output", type=click.Path(path_type=Path), required=True,
              help="Output file (a folder for csv).")
@click.option("--force", is_flag=True, help="Replace an existing output cptlogs wrote.")
def export_cmd(mission: Path, to: str, output: Path, force: bool, **siz) -> None:
    """Export MISSION as NetCDF-CF, GeoJSON, KML, CSV or Foxglove MCAP (docs/export.md)."""
    from cptlogs.dataset import Mission
    from cptlogs.export import export
    from cptlogs.files.outputs import check_output

    check_output(output, lookup(to, EXPORT).output_kind(), force, inputs=(mission,))
    m = Mission.open(mission)
    export(m, to, output, declaration=replay(m, **siz), force=force)
    click.echo(f"wrote {output}")
