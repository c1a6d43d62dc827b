"""The flag hint after an error message: the option, spelled as the user types it, that
changes the outcome.

A library error names the parameter that does
(:attr:`~cptlogs.errors.CptlogsError.option`: ``"force"``,
``"eps_m"``, ``"radius_m"``), never a flag.  Its flag is the one the running command has
said with :func:`name_flags` (``eps_m`` is ``--eps``, a declarer's ``radius_m`` is
``--param radius_m``), else the parameter's name with dashes (``--force``) when the
command has that option; a parameter with neither gets no hint rather than a flag that
does not exist (``compare --method siz_m:eps_m=-1`` has no ``--eps-m``).
"""

from collections.abc import Mapping

import click

FLAGS = "cptlogs.flags"
"""The key of the running command's flags by parameter name in ``click.Context.meta``
(shared by the contexts of one invocation)."""
COMMAND = "cptlogs.command"
"""The key of the command being run (the innermost one a :class:`HintGroup` resolved)."""


class HintGroup(click.Group):
    """A group that records the command it runs, for :func:`flag_hint` (every group of
    the ``cptlogs`` tree is one)."""

    def resolve_command(self, ctx: click.Context,
                        args: list[str]) -> tuple[str | None, click.Command | None, list[str]]:
        name, command, rest = super().resolve_command(ctx, args)
        if command is not None:
            ctx.meta[COMMAND] = command
        return name, command, rest


def name_flags(flags: Mapping[str, str]) -> None:
    """Tell the error hint the flag of each parameter (name -> flag as typed) for the
    rest of the running command (nothing outside one)."""
    ctx = click.get_current_context(silent=True)
    if ctx is not None:
        ctx.meta.setdefault(FLAGS, {}).update(flags)


def flag_hint(ctx: click.Context, option: str | tuple[str, ...] | None) -> str:
    """`` (--flag)`` or `` (--a, or --b)`` for an error's ``option``; empty for none."""
    names = (option,) if isinstance(option, str) else option or ()
    flags = ctx.meta.get(FLAGS, {})
    command = ctx.meta.get(COMMAND)
    has = {o for p in getattr(command, "params", ()) for o in getattr(p, "opts", ())}
    shown = [f for f in dict.fromkeys(flags.get(n) or _own_flag(n, has) for n in names)
             if f is not None]
    return f" ({', or '.join(shown)})" if shown else ""


def option_flag(name: str) -> str:
    """The flag of a click option's Python name: ``n_dec`` is ``--n-dec``."""
    return "--" + name.replace("_", "-")


def _own_flag(name: str, has: set[str]) -> str | None:
    flag = option_flag(name)
    return flag if flag in has else None
