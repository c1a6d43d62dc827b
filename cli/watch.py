"""``cptlogs watch``: follow logs while they are written and declare live
(cptlogs.watch; docs/watch.md).

The ingest options are ``cptlogs ingest``'s own and the declarer options ``declare``'s
(the same click parameters); the library is imported when the command runs."""

import json
import sys
from contextlib import ExitStack
from pathlib import Path
from typing import Any

import click

from cptlogs.cli.hints import name_flags
from cptlogs.cli.ingest import ingest as ingest_command
from cptlogs.cli.ingest import parse_time_offsets
from cptlogs.cli.siz_options import declarer_options, option_values, resolve
from cptlogs.cli.spelling import SpellingCommand, parse_origin
from cptlogs.replay.methods import DEFAULT_METHOD, get_method
from cptlogs.watch.choices import DEFAULT_EVERY_S

INGEST_OPTIONS = ("profiles", "origin", "mission_id", "time_offsets", "declination",
                  "reference", "allow_disjoint", "strict", "force")
"""The options taken from ``cptlogs ingest``, by their Python names."""

EXAMPLES = """\b
Examples:
  cptlogs watch mission.alog --profile moos-nav --origin 36.18,-75.75 --idle 30
  cptlogs watch mission.alog adcp.PD0 --max-lag 20 -v -o out/m
  cptlogs watch recording.mcap --json --eps 3
  cptlogs watch mission.alog --profile moos-nav --html out/live.html --every 30
  cptlogs watch mission.alog --profile moos-nav --foxglove 8765"""


@declarer_options
@click.command(cls=SpellingCommand, epilog=EXAMPLES)
@click.argument("logs", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("-o", "--output", type=click.Path(path_type=Path),
              help="Mission directory written at the end, as ingest writes it from the "
                   "finished files  [default: none].")
@click.option("--json", "as_json", is_flag=True, help="One JSON object per event.")
@click.option("--idle", type=float, metavar="S",
              help="End after S seconds without growth of any log  [default: only Ctrl-C].")
@click.option("--max-lag", type=float, metavar="S",
              help="Stop waiting for a stream S log seconds behind the others  [default: "
                   "wait to the end].")
@click.option("--html", type=click.Path(path_type=Path), metavar="FILE",
              help="The HTML report (cptlogs report's) of the logs so far, rewritten as they "
                   "grow and at the end, atomically  [default: none].")
@click.option("--every", type=float, metavar="S",
              help=f"Rewrite --html at most every S seconds  [default: {DEFAULT_EVERY_S:g}].")
@click.option("-v", "--verbose", is_flag=True, help="Report hits and behaviour changes too.")
@click.option("--foxglove", metavar="[HOST:]PORT",
              help="Serve the live track, LCDPs, SIZ box and declaration to Foxglove over "
                   "WebSocket (HOST 127.0.0.1 unless given; PORT 0: any free port; needs "
                   "cptlogs[live])  [default: no server].")
@click.pass_context
def watch(ctx: click.Context, logs: tuple[Path, ...], output: Path | None, as_json: bool,
          idle: float | None, max_lag: float | None, html: Path | None, every: float | None,
          verbose: bool, foxglove: str | None, **options: Any) -> None:
    """Follow LOGS (an alog, an MCAP file, a CSV folder, ...) while they are written and
    report each LCDP, evaluation and the declaration as they happen.

    Logs are read read-only, merged as ingest merges them, and declared with the
    method's online step; at the end (--idle, or Ctrl-C) -o writes the mission dataset.
    A second Ctrl-C during the end stops it there (exit status 130)."""
    from cptlogs.watch.live import IngestOptions
    from cptlogs.watch.replay import check_online
    from cptlogs.watch.session import Watch, WatchParams

    declarer = {k: options.pop(k) for k in list(options) if k not in INGEST_OPTIONS}
    method = get_method(declarer["method"] or DEFAULT_METHOD)
    method.make_params(option_values(method, **_without_method(declarer)))
    check_online(method)
    ingest_options = IngestOptions(
        profile=options["profiles"], origin=parse_origin(options["origin"]),
        mission_id=options["mission_id"],
        time_offsets=parse_time_offsets(options["time_offsets"]),
        declination_deg=options["declination"], reference=options["reference"],
        allow_disjoint=options["allow_disjoint"], strict=options["strict"])
    name_flags({"idle_s": "--idle", "max_lag_s": "--max-lag", "every_s": "--every",
                "address": "--foxglove"})
    params = WatchParams(idle_s=idle, max_lag_s=max_lag, verbose=verbose)
    sinks = _html_view(html, every, options["force"], [*logs, *([output] if output else [])])
    emit = _json_line if as_json else _text_line
    with ExitStack() as stack:
        if foxglove is not None:
            sinks.append(stack.enter_context(_foxglove_sink(foxglove)))
        session = Watch(logs, emit, output=output, force=options["force"],
                        ingest_options=ingest_options, params=params,
                        declarer=lambda mission: resolve(mission, **declarer), sinks=sinks)
        try:
            with session:
                session.run(sleep=_status_sleep(session))
        except KeyboardInterrupt:
            _status("")
            click.echo(_interrupted(session.result, output), err=True)
            ctx.exit(130)
    _status("")


def _html_view(html: Path | None, every: float | None, force: bool,
               others: list[Path]) -> list[Any]:
    """The live report of --html (checked now, as report -o checks its output)."""
    if html is None:
        if every is not None:
            raise click.UsageError("--every says how often --html is rewritten: give --html")
        return []
    from cptlogs.watch.htmlview import HtmlView

    return [HtmlView(html, DEFAULT_EVERY_S if every is None else every, force, others)]


def _interrupted(result: Any, output: Path | None) -> str:
    """What a Ctrl-C during the end left (outputs are atomic: whole or absent)."""
    if result is None:
        written = f"; {output} was not written" if output else ""
        return f"interrupted: the finished files were not ingested{written}"
    written = f"wrote {result.path}; " if result.path else ""
    return f"interrupted: {written}the end was not reported"


def _foxglove_sink(address: str) -> Any:
    """The live Foxglove server at ``address`` (``[HOST:]PORT``), said once on stderr."""
    from cptlogs.watch.foxglove import FoxgloveSink, ServeAddress

    sink = FoxgloveSink(ServeAddress.parse(address))
    click.echo(f"serving Foxglove on {sink.address.url}", err=True)
    return sink


def _without_method(options: dict[str, Any]) -> dict[str, Any]:
    """The declarer options but ``--method`` (``option_values`` takes the method apart)."""
    return {k: v for k, v in options.items() if k != "method"}


def _text_line(event: Any) -> None:
    _status("")
    click.echo(event.text)


def _json_line(event: Any) -> None:
    _status("")
    click.echo(json.dumps(event.to_json(), allow_nan=False))


def _status(text: str) -> None:
    """The status line on stderr, only when it is a terminal."""
    if sys.stderr.isatty():
        sys.stderr.write(f"\r\x1b[K{text}")
        sys.stderr.flush()


def _status_sleep(session: Any) -> Any:
    import time

    def sleep(seconds: float) -> None:
        _status(f"cptlogs watch: {session.status}")
        time.sleep(seconds)

    return sleep


watch.params.extend(p for p in ingest_command.params if p.name in INGEST_OPTIONS)
