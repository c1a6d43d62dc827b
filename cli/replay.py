"""``cptlogs declare`` and ``cptlogs sweep``: offline SIZ_M replay (cptlogs.replay)."""

import json
from pathlib import Path

import click

from cptlogs.dataset import Mission
from cptlogs.outputs import PARQUET, check_output
from cptlogs.replay.declare import declare as run_declare
from cptlogs.replay.declare import write_evaluations
from cptlogs.replay.siz import ESTIMATES, SizParams
from cptlogs.replay.sweep import SweepGrid, summarize, sweep, write_sweep

PATH = click.Path(path_type=Path)

DECLARE_EXAMPLES = """\b
Examples:
  cptlogs declare out/duck --json
  cptlogs declare out/duck --eps 3 --lam 8 --all -o out/duck-evaluations.parquet"""

SWEEP_EXAMPLES = """\b
Examples:
  cptlogs sweep out/duck --eps 1:10:0.5 --n-dec 2,3,4 -o out/sweep.parquet
  cptlogs sweep out/duck out/sci --lam 3,5,8.5 --estimate both -o out/sweep.parquet"""


@click.command(epilog=DECLARE_EXAMPLES)
@click.argument("mission", type=PATH)
@click.option("--eps", default=4.0, show_default=True, help="SIZ box diagonal to declare, m.")
@click.option("--n-dec", default=3, show_default=True, help="Most up-flow LCDPs in the box.")
@click.option("--n-m", default=6, show_default=True, help="Most recent LCDPs kept.")
@click.option("--n-ini", default=3, show_default=True, help="LCDPs needed before evaluating.")
@click.option("--lam", default=5.0, show_default=True, help="Plume-loss wait lambda, s.")
@click.option("--threshold", type=float,
              help="Hit threshold, V  [default: the mission's, 0.2 V in the samples].")
@click.option("--estimate", type=click.Choice(ESTIMATES), default="mean", show_default=True,
              help="Declared position: the mean of the n-dec LCDPs in the SIZ box, or the "
                   "most up-flow of them.")
@click.option("--all", "all_", is_flag=True, help="Report every evaluation.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@click.option("-o", "--output", type=PATH,
              help="Write LCDPs and evaluations (Parquet)  [default: print only].")
@click.option("--force", is_flag=True, help="Replace an existing output cptlogs wrote.")
def declare(mission: Path, eps: float, n_dec: int, n_m: int, n_ini: int, lam: float,
            threshold: float | None, estimate: str, all_: bool, as_json: bool,
            output: Path | None, force: bool) -> None:
    """Replay SIZ_M over MISSION and report the first source declaration."""
    params = SizParams(eps_m=eps, n_dec=n_dec, n_m=n_m, n_ini=n_ini, estimate=estimate)
    if output is not None:
        check_output(output, PARQUET, force, inputs=(mission,))
    result = run_declare(Mission.open(mission), params, lam_s=lam, threshold=threshold)
    if output is not None:
        write_evaluations(result, output, force=force)
    if as_json:
        click.echo(json.dumps(result.to_json(evaluations=all_), allow_nan=False))
    else:
        click.echo(result.summary(evaluations=all_))


@click.command("sweep", epilog=SWEEP_EXAMPLES)
@click.argument("missions", nargs=-1, required=True, type=PATH)
@click.option("--eps", default="4", show_default=True, help="Values, m: a:b:step or v1,v2.")
@click.option("--n-dec", default="3", show_default=True, help="Values: a:b[:step] or v1,v2.")
@click.option("--n-m", default="6", show_default=True, help="Values: a:b[:step] or v1,v2.")
@click.option("--n-ini", default="3", show_default=True, help="Values: a:b[:step] or v1,v2.")
@click.option("--lam", default="5", show_default=True, help="Values, s: a:b:step or v1,v2.")
@click.option("--estimate", default="mean", show_default=True,
              help="Estimates: mean, upflow, mean,upflow or both.")
@click.option("--threshold", type=float, help="Hit threshold, V  [default: each mission's].")
@click.option("--radius", default=10.0, show_default=True, help="Success radius, m.")
@click.option("--top", default=10, show_default=True, help="Summary rows printed.")
@click.option("-o", "--output", type=PATH, required=True, help="Sweep rows (Parquet).")
@click.option("--force", is_flag=True, help="Replace an existing output cptlogs wrote.")
def sweep_cmd(missions: tuple[Path, ...], eps: str, n_dec: str, n_m: str, n_ini: str, lam: str,
              estimate: str, threshold: float | None, radius: float, top: int, output: Path,
              force: bool) -> None:
    """Replay SIZ_M for every parameter combination on every MISSION."""
    grid = SweepGrid.parse(eps_m=eps, n_dec=n_dec, n_m=n_m, n_ini=n_ini, lam_s=lam,
                           estimate=estimate)
    check_output(output, PARQUET, force, inputs=missions)
    rows = sweep((Mission.open(p) for p in missions), grid, threshold=threshold)
    summary = summarize(rows, radius_m=radius)
    write_sweep(rows, output, force=force)
    click.echo(f"{len(summary)} combinations x {len(missions)} missions: "
               f"{len(rows)} rows written to {output}")
    click.echo(summary.head(top).to_string(index=False))
