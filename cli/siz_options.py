"""The SIZ_M options of ``cptlogs declare`` (``--eps --n-dec --n-m --n-ini --lam
--threshold --estimate``), attached unchanged to ``plot map``, ``plot lcdp`` and
``report`` so the figures show exactly what ``declare`` with the same options gives."""

import click

from cli.replay import declare
from cptlogs.dataset import Mission
from cptlogs.replay.declare import Declaration
from cptlogs.replay.declare import declare as run_declare
from cptlogs.replay.siz import SizParams
from cptlogs.report.mapplot import declare_if_possible

NAMES = ("eps", "n_dec", "n_m", "n_ini", "lam", "threshold", "estimate")


def siz_options(command: click.Command) -> click.Command:
    """Add the declare command's SIZ_M options to ``command`` (use above ``@...command``)."""
    command.params.extend(p for p in declare.params if p.name in NAMES)
    return command


def replay(mission: Mission, eps: float, n_dec: int, n_m: int, n_ini: int, lam: float,
           threshold: float | None, estimate: str, required: bool = False) -> Declaration | None:
    """SIZ_M replayed with the options' values; ``None`` when the mission lacks a stream
    for it, unless ``required`` (then the replay's own error)."""
    params = SizParams(eps_m=eps, n_dec=n_dec, n_m=n_m, n_ini=n_ini, estimate=estimate)
    if required:
        return run_declare(mission, params, lam_s=lam, threshold=threshold)
    return declare_if_possible(mission, params, lam_s=lam, threshold=threshold)
