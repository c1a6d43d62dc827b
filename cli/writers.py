"""The writer names ``export --to`` and ``sim run --export`` take, from one registry
(:mod:`cptlogs.export.registry`): each command offers the writers of its kind."""

import click

from cptlogs.export.registry import OLD_NAMES, Kind, lookup, writers


class WriterChoice(click.Choice):
    """The names of the writers of one ``kind``; a deprecated name is accepted, logged
    once and replaced by the name now (the help lists only the current names)."""

    def __init__(self, kind: Kind) -> None:
        self.kind = kind
        super().__init__(list(writers(kind)))

    def convert(self, value: object, param: click.Parameter | None,
                ctx: click.Context | None) -> str:
        if isinstance(value, str) and value in OLD_NAMES[self.kind]:
            return lookup(value, self.kind).name
        return super().convert(value, param, ctx)


def summaries(kind: Kind) -> str:
    """``name: summary`` of each writer of ``kind``, for an option's help."""
    return "; ".join(f"{name}: {w.summary}" for name, w in writers(kind).items())
