"""``cptlogs formats``: the input formats and the shipped profiles, one line each."""

import click


@click.command(epilog="\b\nExample:\n  cptlogs formats")
def formats() -> None:
    """List the input formats and the profiles shipped with cptlogs."""
    from cptlogs.ingest.formats import READERS
    from cptlogs.ingest.profile import DEFAULT_NAME, shipped_profiles, shipped_summary

    click.echo("formats:")
    for reader in READERS:
        click.echo(f"  {reader.name:<16} {reader.description}")
    click.echo("profiles (--profile NAME):")
    click.echo(f"  {DEFAULT_NAME:<16} the default layouts (what ingest uses without --profile)")
    for name, path in shipped_profiles().items():
        click.echo(f"  {name:<16} {shipped_summary(path)}")
