"""``cptlogs sim run``: simulate one CPT mission into a mission dataset (the ``sim`` package).

The simulator (numba) and the writers are imported when a command runs, so the help of
``sim`` and its sub-commands loads none of them."""

from pathlib import Path

import click

from cptlogs.cli.declarer_options import sim_declarer_options, sim_params
from cptlogs.cli.hints import HintGroup
from cptlogs.cli.montecarlo import montecarlo
from cptlogs.cli.spelling import SpellingCommand, parse_origin
from cptlogs.cli.writers import WriterChoice, summaries
from cptlogs.export.registry import RAW_LOG, lookup

PATH = click.Path(path_type=Path)
SNAPSHOTS_FLAG = "--snapshots"
"""The flag that writes filament and flow-grid snapshots (what ``plot plume`` draws)."""

RUN_EXAMPLES = """\b
Examples:
  cptlogs sim run --seed 7 -o out/sim7 --export mcap-log out/sim7.mcap
  cptlogs sim run --seed 3 --origin 36.18,-75.75 --mission-id duck-sim -o out/sim3
  cptlogs sim run --seed 7 --method upflow_cluster --param k=4 -o out/sim7-cluster"""


@click.group(cls=HintGroup, epilog=RUN_EXAMPLES)
def sim() -> None:
    """Simulate CPT missions: filament plume, meandering flow, REMUS-like vehicle."""


@sim.command("run", cls=SpellingCommand, epilog=RUN_EXAMPLES,
             short_help="Simulate one run into a mission dataset.")
@click.option("--seed", default=0, show_default=True, help="Random seed of the run.")
@click.option("--params", "params_file", type=PATH,
              help="Simulation parameters (TOML)  [default: docs/simulator.md's].")
@click.option("--t-max", type=float, help="Mission time limit, s  [default: params', 1000 s].")
@click.option("--observe", is_flag=True, help="Keep tracing after a declaration until t-max.")
@click.option(SNAPSHOTS_FLAG, "snapshots", type=float, metavar="EVERY_S",
              help="Also write filament and flow-grid snapshots every EVERY_S s  "
                   "[default: none].")
@click.option("--export", "exports", type=(WriterChoice(RAW_LOG), PATH),
              multiple=True, metavar="FORMAT PATH",
              help=f"Also write the run as a raw log that cptlogs ingest reads "
                   f"({summaries(RAW_LOG)}); repeatable.")
@click.option("--origin", metavar="LAT,LON",
              help="Origin of the local frame in degrees, e.g. 36.18,-75.75; adds lat/lon  "
                   "[default: none, local x/y only].")
@click.option("--mission-id", metavar="ID", help="Mission id  [default: sim-seedN].")
@sim_declarer_options
@click.option("-o", "--output", type=PATH, required=True, help="Mission dataset directory.")
@click.option("--force", is_flag=True, help="Replace existing outputs cptlogs wrote.")
def run_cmd(seed: int, params_file: Path | None, t_max: float | None, observe: bool,
            snapshots: float | None, exports: tuple[tuple[str, Path], ...],
            origin: str | None, mission_id: str | None, method: str | None,
            param: tuple[str, ...], output: Path, force: bool) -> None:
    """Simulate one run and write it as the mission dataset OUTPUT.

    The vehicle declares online with the parameters' declarer (siz_m) unless --method
    names another; the mission records it, and cptlogs declare replays it."""
    from cptlogs.dataset.mission import MISSION_OUTPUT
    from cptlogs.export import write_log
    from cptlogs.files.outputs import check_output
    from cptlogs.sim.mission import write_mission
    from cptlogs.sim.run import run

    params = sim_params(params_file, t_max, method, param)
    check_output(output, MISSION_OUTPUT, force, inputs=[params_file] if params_file else [])
    for i, (fmt, path) in enumerate(exports):
        others = [output, *(p for j, (_, p) in enumerate(exports) if j != i)]
        check_output(path, lookup(fmt, RAW_LOG).output_kind(), force, inputs=others)
    anchor = parse_origin(origin)
    result = run(params, seed, observe=observe, snapshot_every_s=snapshots)
    mission = write_mission(result, output, force=force, mission_id=mission_id, origin=anchor)
    for fmt, path in exports:
        write_log(mission, fmt, path, force=force)
    click.echo(result.summary())
    click.echo(f"wrote {output}" + "".join(f", {path} ({fmt})" for fmt, path in exports))


sim.add_command(montecarlo)
