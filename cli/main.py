"""The ``cptlogs`` command: a click group whose sub-commands load on first use.

Every sub-command is a few lines in its own module calling a library function.
A :class:`~cptlogs.errors.CptlogsError` becomes a one-line message on stderr
and exit status 2, followed by the flag of the error's ``option`` when it names one
(``--force``; :mod:`cptlogs.cli.hints`); anything else is a bug and shows its traceback.
"""

import gc
import logging
import os
import sys

import click

from cptlogs import __version__
from cptlogs.cli.hints import HintGroup, flag_hint
from cptlogs.errors import CptlogsError
from cptlogs.imports import attribute

# name -> ("module:attribute", the one line ``cptlogs --help`` shows); each module is
# imported only when its command runs, so listing the commands imports none of them.
COMMANDS = {
    "ingest": ("cptlogs.cli.ingest:ingest",
              "Ingest logs of any supported format into a mission dataset."),
    "validate": ("cptlogs.cli.dataset:validate", "Check a mission dataset against the format."),
    "info": ("cptlogs.cli.dataset:info", "Summarise a mission: duration, rates, extents, hits."),
    "formats": ("cptlogs.cli.formats:formats", "List the input formats and shipped profiles."),
    "declare": ("cptlogs.cli.replay:declare",
               "Replay a declarer over a mission; report the declaration."),
    "sweep": ("cptlogs.cli.replay:sweep_cmd",
             "Replay a declarer, many parameter sets, many missions."),
    "compare": ("cptlogs.cli.compare:compare",
               "Compare declarers on the same missions: Table II each."),
    "plot": ("cptlogs.cli.plot:plot",
            "One figure: map, flow, lcdp, sweep, montecarlo, compare, plume."),
    "report": ("cptlogs.cli.report:report", "Write a one-file HTML report of a mission."),
    "sim": ("cptlogs.cli.sim:sim", "Simulate missions: one run, or a Monte Carlo campaign."),
    "export": ("cptlogs.cli.export:export_cmd",
               "Export a mission: NetCDF-CF, GeoJSON, KML, CSV, Foxglove."),
    "watch": ("cptlogs.cli.watch:watch",
              "Follow logs being written; declare live, as the vehicle would."),
}


EXAMPLES = """\b
Examples:
  cptlogs ingest data_samples/duck_mission.mcap -o out/duck
  cptlogs declare out/duck
Run 'cptlogs COMMAND --help' for a command's options and examples."""


class LazyGroup(HintGroup):
    """A group that imports each command's module only when the command is used."""

    def __init__(self, *args, lazy: dict[str, tuple[str, str]] | None = None, **kwargs):
        super().__init__(*args, **kwargs)
        self.lazy = dict(lazy or {})

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted({*super().list_commands(ctx), *self.lazy})

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name in self.lazy:
            return attribute(self.lazy[cmd_name][0])
        return super().get_command(ctx, cmd_name)

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        """The command list from the table's one-liners, importing no command module."""
        rows = [(name, help_line) for name, (_, help_line) in sorted(self.lazy.items())]
        with formatter.section("Commands"):
            formatter.write_dl(rows)

    def invoke(self, ctx: click.Context):
        try:
            return super().invoke(ctx)
        except CptlogsError as err:
            message = " ".join(str(err).split()) + flag_hint(ctx, err.option)
            click.echo(f"cptlogs: error: {message}", err=True)
            ctx.exit(2)


class _StderrFormatter(logging.Formatter):
    """One line per record, ``cptlogs: LEVEL: message`` (a third party's multi-line
    warning, relayed by a reader, is folded onto its line)."""

    def format(self, record: logging.LogRecord) -> str:
        message = " ".join(record.getMessage().split())
        return f"cptlogs: {record.levelname.lower()}: {message}"


def _setup_logging(verbose: bool) -> None:
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(_StderrFormatter())
    logger = logging.getLogger("cptlogs")  # the library's, the simulator's and the CLI's
    logger.handlers[:] = [handler]
    logger.setLevel(logging.DEBUG if verbose else logging.INFO)
    logger.propagate = False


@click.group(cls=LazyGroup, lazy=COMMANDS, epilog=EXAMPLES,
             context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="cptlogs")
@click.option("-v", "--verbose", is_flag=True, help="Print debug messages.")
def cli(verbose: bool) -> None:
    """Chemical plume tracing mission logs: ingest, declare, simulate, report."""
    _setup_logging(verbose)


BLAS_THREADS = "OPENBLAS_NUM_THREADS"
"""OpenBLAS's thread-count variable: ``main`` sets it to 1 unless the user has set it."""


def main() -> None:
    """Console-script entry point.

    No command does linear algebra, yet numpy and scipy (which numba loads) each bring
    an OpenBLAS that starts a pool of threads when loaded, and the threads spin about
    0.05 s of CPU each before they sleep: before anything loads them, OpenBLAS is asked
    for one thread (:data:`BLAS_THREADS`, unless already set).  On the way out the
    loaded objects are frozen (:func:`gc.freeze`): the process ends, and the
    interpreter's final garbage collections over every object of numba, pandas and
    pyarrow would otherwise cost about 0.2 s of CPU on every command."""
    os.environ.setdefault(BLAS_THREADS, "1")
    try:
        cli(prog_name="cptlogs")
    finally:
        gc.freeze()
