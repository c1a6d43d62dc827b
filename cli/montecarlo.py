"""``cptlogs sim montecarlo``: resumable Monte Carlo campaign and its Table II
(cptlogs.sim.montecarlo)."""

import sys
from pathlib import Path

import click

from cptlogs.cli.declarer_options import sim_declarer_options, sim_params
from cptlogs.cli.spelling import SpellingCommand

PATH = click.Path(path_type=Path)

EXAMPLES = """\b
Examples:
  cptlogs sim montecarlo --runs 1000 -o out/mc1000
  cptlogs sim montecarlo --runs 100 --observe --workers 2 -o out/mc100
  cptlogs sim montecarlo --runs 100 --method upflow_cluster -o out/mc100-cluster"""


@click.command("montecarlo", cls=SpellingCommand, epilog=EXAMPLES,
               short_help="Run a Monte Carlo campaign; print Table II.")
@click.option("--runs", default=1000, show_default=True, type=click.IntRange(min=1),
              help="Number of runs (seeds seed0 .. seed0 + runs - 1).")
@click.option("--seed0", default=0, show_default=True, type=click.IntRange(min=0),
              help="First seed.")
@click.option("--params", "params_file", type=PATH,
              help="Simulation parameters (TOML)  [default: docs/simulator.md's].")
@click.option("--t-max", type=float, help="Mission time limit, s  [default: params', 1000 s].")
@click.option("--workers", type=click.IntRange(min=1),
              help="Parallel processes  [default: one per core].")
@click.option("--scheduler", metavar="ADDRESS", help="Run on the Dask cluster at ADDRESS "
              "(tcp://host:8786); needs cptlogs[dask]  [default: none, local processes].")
@click.option("--dask", "local_dask", is_flag=True,
              help="Run on a local Dask cluster of --workers processes.")
@click.option("--keep-missions", is_flag=True, help="Also write each run's mission dataset.")
@click.option("--observe", is_flag=True,
              help="Runs never end on a declaration; implies --keep-missions.")
@sim_declarer_options
@click.option("-o", "--output", type=PATH, required=True, help="Results directory.")
@click.option("--force", is_flag=True, help="Discard a different campaign in the directory.")
@click.pass_context
def montecarlo(ctx: click.Context, runs: int, seed0: int, params_file: Path | None,
               t_max: float | None, workers: int | None, scheduler: str | None,
               local_dask: bool, keep_missions: bool, observe: bool, method: str | None,
               param: tuple[str, ...], output: Path, force: bool) -> None:
    """Simulate RUNS missions into OUTPUT; print Table II and the fidelity table.

    Rerunning the same command resumes an interrupted campaign.
    """
    from cptlogs.evaluation.summary import to_markdown
    from cptlogs.sim.montecarlo import DaskExecutor, Executor, LocalExecutor, open_campaign

    if scheduler and local_dask:
        raise click.UsageError("use either --scheduler ADDRESS or --dask, not both")
    params = sim_params(params_file, t_max, method, param)
    executor: Executor
    if scheduler or local_dask:
        executor = DaskExecutor(scheduler, workers)
    else:
        executor = LocalExecutor(workers)
    campaign = open_campaign(output, params, runs, seed0, observe, keep_missions, force)
    missing = len(campaign.missing_seeds())
    try:
        with click.progressbar(length=missing, label=f"{missing} runs", show_eta=True,
                               show_pos=True, file=sys.stderr) as bar:
            result = campaign.run(executor, progress=bar.update)
    except KeyboardInterrupt:
        done = runs - len(campaign.missing_seeds())
        click.echo(f"interrupted: {done} of {runs} runs kept in {output}; rerun the same "
                   "command to resume", err=True)
        ctx.exit(130)
    click.echo(to_markdown(result.summary, result.fidelity))
    click.echo(f"{runs} runs ({len(result.seeds_simulated)} simulated now) in "
               f"{result.wall_s:.1f} s wall; wrote {output}/runs.parquet, summary.md, "
               "summary.json")
