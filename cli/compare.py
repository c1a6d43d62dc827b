"""``cptlogs compare MISSION...``: declarers side by side on the same missions (replay.compare).

The library is imported when the command runs, so ``compare --help`` is instant."""

import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import click

from cptlogs.cli.declarer_options import parse_method
from cptlogs.cli.hints import name_flags
from cptlogs.replay.methods import method_names

if TYPE_CHECKING:
    import pandas as pd

    from cptlogs.replay.compare import MethodSpec

PATH = click.Path(path_type=Path)

EXAMPLES = """\b
Examples:
  cptlogs compare out/duck out/sci
  cptlogs compare out/mc300 --method siz_m --method siz_m:eps_m=3 -o out/compare.parquet
  cptlogs compare out/mc300/missions --json
  cptlogs compare --rows out/compare.parquet --seed 1"""


@click.command(epilog=EXAMPLES)
@click.argument("missions", nargs=-1, type=PATH)
@click.option("--method", "methods", multiple=True, metavar="NAME[:KEY=VALUE,...]",
              help="A declarer and its parameters (repeatable; cptlogs declare --help lists "
                   "them)  [default: every declarer with its defaults].")
@click.option("-o", "--output", type=PATH,
              help="Write one row per mission and method (Parquet)  [default: print only].")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@click.option("--force", is_flag=True, help="Replace an existing output cptlogs wrote.")
@click.option("--rows", "rows_file", type=PATH,
              help="Print the tables and the verdict of an earlier --output instead of "
                   "replaying MISSIONs  [default: replay].")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="Seed of the verdict's bootstrap (with two or more methods).")
def compare(missions: tuple[Path, ...], methods: tuple[str, ...], output: Path | None,
            as_json: bool, force: bool, rows_file: Path | None, seed: int) -> None:
    """Replay several declarers on every MISSION (a mission, or a folder of them such as a
    Monte Carlo results directory), or read an earlier output (--rows), and print one
    Table II per declarer, side by side; with two or more, the verdict of each against the
    first (docs/declarers.md)."""
    from cptlogs.humanfmt import count
    from cptlogs.replay.compare import read_compare, to_json, to_markdown
    from cptlogs.replay.verdict import against_first

    if rows_file is not None:
        if missions or methods or output is not None or force:
            raise click.UsageError("--rows reads an earlier output: give no MISSION, "
                                   "--method, --output or --force with it")
        frame = read_compare(rows_file)
    elif not missions:
        raise click.UsageError("give one or more MISSIONs (or --rows FILE)")
    else:
        frame = replay(missions, [parse_method(m) for m in methods or method_names()],
                       output, force)
    skipped = frame.attrs["skipped"]
    verdicts = against_first(frame, seed)
    if as_json:
        doc = to_json(frame)
        if verdicts:
            doc |= {"seed": seed, "verdicts": [v.to_json() for v in verdicts]}
        click.echo(json.dumps(doc, allow_nan=False))
        return
    n = frame["mission"].nunique()
    n_methods = frame.groupby(["method", "params"]).ngroups
    click.echo(f"{count(n, 'mission')} x {count(n_methods, 'method')}"
               + (f"; {count(len(skipped), 'mission')} without a known source skipped"
                  if skipped else ""))
    click.echo(to_markdown(frame), nl=False)
    if verdicts:
        click.echo(f"\nVerdict against {verdicts[0].baseline} (bootstrap seed {seed}):")
    for v in verdicts:
        click.echo("\n".join(v.lines()))
    if output is not None:
        click.echo(f"wrote {output}")


def replay(missions: tuple[Path, ...], specs: list["MethodSpec"], output: Path | None,
           force: bool) -> "pd.DataFrame":
    """The rows of ``specs`` on ``missions`` (a progress bar on stderr), written to
    ``output`` if given; a bad method or output fails before any mission is read."""
    from cptlogs.dataset import Mission
    from cptlogs.files.outputs import PARQUET, check_output
    from cptlogs.replay.compare import compare as run_compare
    from cptlogs.replay.compare import find_missions, prepare_methods, write_compare

    paths = find_missions(missions)
    name_flags({key: "--method" for spec in specs for key in spec.params})
    prepare_methods(specs)
    if output is not None:
        check_output(output, PARQUET, force, inputs=missions)
    from cptlogs.humanfmt import count

    with click.progressbar(paths, label=count(len(paths), "mission"), show_pos=True,
                           file=sys.stderr) as bar:
        frame = run_compare((Mission.open(p) for p in bar), specs)
    if output is not None:
        write_compare(frame, output, force=force)
    return frame
