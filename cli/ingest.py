"""``cptlogs ingest``: mission logs into a mission dataset.

The library is imported when the command runs, so ``cptlogs ingest --help`` is instant.
"""

import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from cptlogs.cli.spelling import SpellingCommand, parse_origin
from cptlogs.errors import IngestError
from cptlogs.flowref import MODES
from cptlogs.rosdistro import DEFAULT_ROS2_DISTRO, ROS2_DISTROS

if TYPE_CHECKING:
    from cptlogs.ingest import IngestResult

PROGRESS_BYTES = 4 << 20
"""Inputs larger than this in total get a progress bar."""

EXAMPLES = """\b
Examples:
  cptlogs ingest data_samples/duck_mission.mcap -o out/duck
  cptlogs ingest mission.alog --profile moos-nav --origin 36.18,-75.75 -o out/m"""


def _size(path: Path) -> int:
    if path.is_dir():
        return sum(p.stat().st_size for p in path.iterdir() if p.is_file())
    return path.stat().st_size if path.exists() else 0


@click.command(cls=SpellingCommand, epilog=EXAMPLES)
@click.argument("inputs", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("-o", "--output", type=click.Path(path_type=Path),
              help="Mission directory to write  [default: none; required unless --dry-run].")
@click.option("--profile", "profiles", multiple=True, metavar="FILE|NAME",
              help="TOML profile, or a shipped profile's name (`cptlogs formats`); repeatable, "
                   "later ones win per stream  [default: by each input's content].")
@click.option("--origin", metavar="LAT,LON",
              help="Origin of the local frame in degrees, e.g. 36.18,-75.75, for logs that give "
                   "none  [default: the log's].")
@click.option("--mission-id", metavar="ID",
              help="Mission id  [default: the log's, else the first input's name].")
@click.option("--time-offset", "time_offsets", multiple=True, metavar="INPUT=SECONDS",
              help="Seconds added to every time of INPUT (its path or file name), e.g. "
                   "winriver01.PD0=-3600 for a clock on local time; repeatable  [default: 0].")
@click.option("--declination", type=float, metavar="DEG",
              help="Magnetic declination, degrees east positive, added to compass headings and "
                   "flow directions  [default: the profile's, else 0].")
@click.option("--ros-distro", type=click.Choice(ROS2_DISTROS), metavar="NAME",
              help="ROS 2 distribution whose standard message types decode a ROS 2 bag that "
                   f"stores none ({', '.join(ROS2_DISTROS)})  [default: "
                   f"{DEFAULT_ROS2_DISTRO}, the current LTS].")
@click.option("--reference", type=click.Choice(MODES),
              help="What ADCP water velocities are referenced to: bottom-track, gps (VTG, else "
                   "GGA differences), none, or auto (bottom track where valid, else GPS)  "
                   "[default: the profile's, else auto].")
@click.option("--allow-disjoint", is_flag=True,
              help="Merge inputs whose time spans do not overlap (more than 5 min apart).")
@click.option("--force", is_flag=True, help="Replace a mission directory cptlogs wrote.")
@click.option("--strict", is_flag=True, help="Fail on a damaged or truncated input.")
@click.option("--dry-run", is_flag=True, help="Read and report what would be ingested; write "
                                              "nothing.")
def ingest(inputs: tuple[Path, ...], output: Path | None, profiles: tuple[str, ...],
           origin: str | None, mission_id: str | None, time_offsets: tuple[str, ...],
           declination: float | None, ros_distro: str | None, reference: str | None,
           allow_disjoint: bool,
           force: bool, strict: bool, dry_run: bool) -> None:
    """Ingest INPUTS (MCAP files, CSV folders or files, PD0 files) into a mission dataset."""
    from cptlogs.ingest import ingest as ingest_logs

    if output is None and not dry_run:
        raise IngestError("give the mission directory to write with -o/--output")
    kwargs: dict[str, Any]
    kwargs = dict(profile=profiles, origin=parse_origin(origin), mission_id=mission_id,
                  time_offsets=parse_time_offsets(time_offsets), declination_deg=declination,
                  ros_distro=ros_distro, reference=reference, allow_disjoint=allow_disjoint,
                  force=force, strict=strict)
    target = None if dry_run else output
    total = sum(_size(p) for p in inputs)
    if total > PROGRESS_BYTES:
        with click.progressbar(length=total, label="reading", file=sys.stderr) as bar:
            result = ingest_logs(inputs, target, progress=bar.update, **kwargs)
    else:
        result = ingest_logs(inputs, target, **kwargs)
    click.echo(format_inputs(result) if dry_run else format_result(result))


def parse_time_offsets(texts: tuple[str, ...]) -> dict[str, float]:
    """``INPUT=SECONDS`` options as a mapping (the library checks the inputs and values)."""
    offsets = {}
    for text in texts:
        name, _, seconds = text.rpartition("=")
        if name in offsets:
            raise IngestError(f"--time-offset names {name!r} twice: give one offset per input")
        try:
            offsets[name] = float(seconds)
        except ValueError:
            name = ""
        if not name:
            raise IngestError(f"--time-offset {text!r}: expected INPUT=SECONDS, e.g. "
                              "log.PD0=-3600")
    return offsets


def format_inputs(result: "IngestResult") -> str:
    """The dry-run report: per input, its format and what each stream would take from it."""
    from cptlogs.humanfmt import count, duration
    from cptlogs.timefmt import NS_PER_S, iso_utc

    lines = []
    for report in result.inputs:
        lines.append(f"{report.path} ({report.format})")
        for name, (rows, start, end) in report.streams.items():
            lines.append(f"  {name:<9} {count(rows, 'row')}, {iso_utc(start)} .. {iso_utc(end)} "
                         f"({duration((end - start) / NS_PER_S)}): "
                         f"{', '.join(report.columns[name])}")
            if name in report.fields:
                mapping = ", ".join(f"{k} = {v}" for k, v in report.fields[name].items())
                lines.append(f"            from fields {mapping}")
    lines += _ignored_and_notes(result)
    lines.append("dry run: nothing written")
    return "\n".join(lines)


def format_result(result: "IngestResult") -> str:
    """The ingest summary: per-stream rows and what cleaning dropped, notes, ignored topics."""
    from cptlogs.dataset.summary import profile_summary
    from cptlogs.humanfmt import count, noun

    lines = [f"wrote {result.path} (mission {result.mission.meta.mission_id})"]
    for r in result.streams:
        dropped = [f"{n} {what}" for n, what in (
            (r.out_of_order, "out of order (sorted)"),
            (r.duplicates, f"{noun(r.duplicates, 'duplicate')} dropped"),
            (r.non_finite, "non-finite dropped"),
            (r.nulled, f"missing optional {noun(r.nulled, 'value')}"),
        ) if n]
        lines.append(f"  {r.stream:<9} {count(r.rows, 'row')}"
                     + (f" ({', '.join(dropped)})" if dropped else ""))
    profile = profile_summary(result.mission)
    if profile is not None:
        lines.append(f"  {'profile':<9} {profile.times} times x {profile.cells} cells")
    lines += _ignored_and_notes(result)
    return "\n".join(lines)


def _ignored_and_notes(result: "IngestResult") -> list[str]:
    """The summary's closing lines: topics nobody mapped, then the notes."""
    ignored = sorted({t for p in result.mission.meta.provenance for t in p.ignored})
    lines = [f"  ignored: {', '.join(ignored)}"] if ignored else []
    return lines + [f"  note: {n}" for n in result.notes]
