"""One spelling per option across the commands, and the old spellings still accepted.

The origin of the local frame is ``--origin LAT,LON`` (one word, degrees), a mission's
id ``--mission-id ID`` and a declaration method ``--method NAME`` everywhere.  Commands
built with ``cls=SpellingCommand`` also take the old ``sim`` spellings, ``--origin LAT
LON``, ``--id ID`` and ``--declarer NAME``, rewrite them to the new ones before parsing
and log a deprecation warning.
"""

import logging
from typing import TYPE_CHECKING

import click

if TYPE_CHECKING:
    from cptlogs.dataset.meta import Origin

log = logging.getLogger("cptlogs.cli")

RENAMED = {"--id": "--mission-id", "--declarer": "--method"}
"""Old option name -> its one spelling."""

def parse_origin(text: str | None) -> "Origin | None":
    """``--origin LAT,LON`` in degrees as a checked origin (``None`` stays ``None``)."""
    from cptlogs.dataset.meta import as_origin

    return as_origin(text)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def respell(args: list[str], options: set[str]) -> list[str]:
    """``args`` with the old spellings of the command's ``options`` replaced by the new
    ones, each logged once (an old name whose new one the command lacks is left for
    click to reject)."""
    out: list[str] = []
    i = 0
    while i < len(args):
        arg = args[i]
        name, eq, value = arg.partition("=")
        if name in RENAMED and RENAMED[name] in options:
            log.warning("%s is deprecated: use %s", name, RENAMED[name])
            arg = RENAMED[name] + eq + value
        elif (arg == "--origin" and i + 2 < len(args) and "," not in args[i + 1]
              and _is_number(args[i + 1]) and _is_number(args[i + 2])):
            log.warning("--origin LAT LON is deprecated: use --origin %s,%s",
                        args[i + 1], args[i + 2])
            out += [arg, f"{args[i + 1]},{args[i + 2]}"]
            i += 3
            continue
        out.append(arg)
        i += 1
    return out


class SpellingCommand(click.Command):
    """A command that accepts the deprecated spellings of :func:`respell`."""

    def parse_args(self, ctx: click.Context, args: list[str]) -> list[str]:
        options = {o for p in self.params for o in getattr(p, "opts", ())}
        return super().parse_args(ctx, respell(args, options))
