"""``cptlogs declare`` and ``cptlogs sweep``: offline replay of a declaration method
(cptlogs.replay; the methods are in docs/declarers.md).

The library is imported when a command runs, so their ``--help`` loads no numba, pandas
or pyarrow, and ``declare`` loads only the method it replays."""

import json
from pathlib import Path
from typing import Any

import click

from cptlogs.cli.declarer_options import method_option, param_option
from cptlogs.cli.siz_options import declarer_options, option_values, resolve
from cptlogs.replay.methods import DEFAULT_METHOD, get_method
from cptlogs.replay.sizparams import SizParams

PATH = click.Path(path_type=Path)

DECLARE_EXAMPLES = """\b
Examples:
  cptlogs declare out/duck --json
  cptlogs declare out/duck --eps 3 --lam 8 --all -o out/duck-evaluations.parquet
  cptlogs declare out/duck --method upflow_cluster --param k=4 --param radius_m=3"""

SWEEP_EXAMPLES = """\b
Examples:
  cptlogs sweep out/duck --eps 1:10:0.5 --n-dec 2,3,4 -o out/sweep.parquet
  cptlogs sweep out/duck out/sci --lam 3,5,8.5 --estimate both -o out/sweep.parquet
  cptlogs sweep out/duck --method upflow_cluster --param k=2:5 --param radius_m=1:6:0.5 \\
      -o out/sweep-cluster.parquet"""


@declarer_options
@click.command(epilog=DECLARE_EXAMPLES)
@click.argument("mission", type=PATH)
@click.option("--all", "all_", is_flag=True, help="Report every evaluation.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@click.option("-o", "--output", type=PATH,
              help="Write every evaluation (Parquet)  [default: print only].")
@click.option("--force", is_flag=True, help="Replace an existing output cptlogs wrote.")
def declare(mission: Path, all_: bool, as_json: bool, output: Path | None, force: bool,
            **options: Any) -> None:
    """Replay a declaration method over MISSION and report the first source declaration.

    The method is siz_m (SIZ_M, the paper's rule) unless --method names another; a
    simulated mission is replayed with the declarer and parameters its vehicle flew
    unless options change them."""
    from cptlogs.dataset import Mission
    from cptlogs.files.outputs import PARQUET, check_output
    from cptlogs.replay.declare import declare as run_declare
    from cptlogs.replay.declare import write_evaluations

    if output is not None:
        check_output(output, PARQUET, force, inputs=(mission,))
    m = Mission.open(mission)
    method, params = resolve(m, **options)
    result = run_declare(m, method, params)
    if output is not None:
        write_evaluations(result, output, force=force)
    if as_json:
        click.echo(json.dumps(result.to_json(evaluations=all_), allow_nan=False))
    else:
        click.echo(result.summary(evaluations=all_))


SWEEP_DEFAULTS = SizParams()
"""The sweep options' defaults (one value each): the paper's."""
VALUES = "START:STOP[:STEP]|V1,V2"
"""The metavar of a swept option: an inclusive range or a list of values."""


@click.command("sweep", epilog=SWEEP_EXAMPLES)
@click.argument("missions", nargs=-1, required=True, type=PATH)
@method_option()
@param_option("Values of a parameter of the method, NAME=a:b:step or NAME=v1,v2; "
              "repeatable  [default: the method's defaults].")
@click.option("--eps", metavar=VALUES, help="SIZ box diagonals, m: a range (inclusive) or a "
              f"list  [default: {SWEEP_DEFAULTS.eps_m:g}].")
@click.option("--n-dec", metavar=VALUES, help="Most up-flow LCDPs in the box: a range (step "
              f"1 unless given) or a list  [default: {SWEEP_DEFAULTS.n_dec}].")
@click.option("--n-m", metavar=VALUES, help="Most recent LCDPs kept: a range or a list  "
              f"[default: {SWEEP_DEFAULTS.n_m}].")
@click.option("--n-ini", metavar=VALUES, help="LCDPs needed before evaluating: a range or a "
              f"list  [default: {SWEEP_DEFAULTS.n_ini}].")
@click.option("--lam", metavar=VALUES, help="Plume-loss waits lambda, s: a range or a list  "
              f"[default: {SWEEP_DEFAULTS.lam_s:g}].")
@click.option("--estimate", metavar="NAME[,NAME]|both",
              help="Estimates: mean, upflow, mean,upflow or both  "
              f"[default: {SWEEP_DEFAULTS.estimate}].")
@click.option("--threshold", type=float, help="Hit threshold, V  [default: each mission's].")
@click.option("--radius", default=10, type=float, show_default=True, help="Success radius, m.")
@click.option("--top", default=10, show_default=True, help="Summary rows printed.")
@click.option("-o", "--output", type=PATH, required=True, help="Sweep rows (Parquet).")
@click.option("--force", is_flag=True, help="Replace an existing output cptlogs wrote.")
def sweep_cmd(missions: tuple[Path, ...], method: str | None, param: tuple[str, ...],
              threshold: float | None, radius: float, top: int, output: Path, force: bool,
              **options: str | None) -> None:
    """Replay a declaration method for every parameter combination on every MISSION."""
    from cptlogs.dataset import Mission
    from cptlogs.files.outputs import PARQUET, check_output
    from cptlogs.humanfmt import count
    from cptlogs.replay.sweep import MethodGrid, combination_count, summarize, sweep, write_sweep
    from cptlogs.report.quantities import text_table

    chosen = get_method(method or DEFAULT_METHOD)
    texts = option_values(chosen, param, **options)
    grid = MethodGrid.parse(chosen, texts)
    check_output(output, PARQUET, force, inputs=missions)
    rows = sweep((Mission.open(p) for p in missions), grid, threshold=threshold)
    summary = summarize(rows, radius_m=radius)
    write_sweep(rows, output, force=force)
    click.echo(f"{combination_count(grid, len(summary))} x {count(len(missions), 'mission')}: "
               f"{count(len(rows), 'row')} written to {output}")
    best = summary.head(top)
    click.echo(text_table(list(best.columns), best.itertuples(index=False)))
