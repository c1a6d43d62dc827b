"""The flag hint after an error message: the option, spelled as the user types it, that
changes the outcome.

A library error names the parameter that does (:attr:`CptlogsError.option`: ``"force"``,
``"eps_m"``, ``"radius_m"``), never a flag.  Its flag is the parameter's name with dashes
(``--force``) unless the running command has said otherwise with :func:`name_flags`
(``eps_m`` is ``--eps``, a declarer's ``radius_m`` is ``--param radius_m``).
"""

from collections.abc import Mapping

import click

FLAGS = "cptlogs.flags"
"""The key of the running command's flags by parameter name in ``click.Context.meta``
(shared by the contexts of one invocation)."""


def name_flags(flags: Mapping[str, str]) -> None:
    """Tell the error hint the flag of each parameter (name -> flag as typed) for the
    rest of the running command."""
    click.get_current_context().meta.setdefault(FLAGS, {}).update(flags)


def flag_hint(ctx: click.Context, option: str | tuple[str, ...] | None) -> str:
    """`` (--flag)`` or `` (--a, or --b)`` for an error's ``option``; empty for none."""
    names = (option,) if isinstance(option, str) else option or ()
    flags = ctx.meta.get(FLAGS, {})
    shown = dict.fromkeys(flags.get(n, "--" + n.replace("_", "-")) for n in names)
    return f" ({', or '.join(shown)})" if shown else ""
