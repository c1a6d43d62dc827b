"""``cptlogs validate`` and ``cptlogs info``: check and summarise a mission dataset."""

import click

from cptlogs.errors import DatasetError

MISSION = click.Path(file_okay=False, path_type=str)


@click.command(epilog="\b\nExample:\n  cptlogs validate out/duck")
@click.argument("mission", type=MISSION)
def validate(mission: str) -> None:
    """Check MISSION against the dataset format; list every problem found."""
    from cptlogs.dataset.schema import FORMAT
    from cptlogs.dataset.validate import validate as validate_mission
    from cptlogs.humanfmt import count

    problems = validate_mission(mission)
    for problem in problems:
        click.echo(f"- {problem}")
    if problems:
        raise DatasetError(f"{mission}: {count(len(problems), 'problem')}; see docs/dataset.md")
    click.echo(f"{mission}: valid {FORMAT} dataset")


INFO_EXAMPLES = """\b
Examples:
  cptlogs info out/duck
  cptlogs ingest tests/data/adcp/Sig_SkippedPings01.ad2cp -o out/sig500
  cptlogs info out/sig500 | grep '^profile'"""
"""The examples of ``info --help``: the last two show the ADCP profile's line (the only
line that starts with ``profile``; others name the ``flow_profile`` table or the ingest
profile)."""


@click.command(epilog=INFO_EXAMPLES)
@click.argument("mission", type=MISSION)
def info(mission: str) -> None:
    """Summarise MISSION: duration, rates, extents, gaps, chemical hits."""
    from cptlogs.dataset.mission import Mission
    from cptlogs.dataset.summary import summarize

    click.echo(summarize(Mission.open(mission)).to_text())
