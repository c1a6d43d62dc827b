"""The calibrations' switch rule: a stage keeps its incumbent unless a candidate beats it
beyond the sampling noise.

Both calibrations (:mod:`cptlogs.sim.calibrate`, the simulator's, and
:mod:`cptlogs.sim.calibrate_likelihood`, the likelihood declarer's) measure every candidate of a
grid on the same seeds or missions, and every grid holds the incumbent (the current
default).  The incumbent stays unless the candidate with the best objective beats it
beyond a paired bootstrap bound (:func:`paired_bound`: one draw of row positions serves
both, so what is left is the candidates' difference, not the runs') at
:data:`SWITCH_LEVEL`, divided among the other candidates (Bonferroni, since the best of
several is compared).  So a rerun from the values a rerun chose keeps them: the
calibration has a fixed point.
"""

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any, TypeVar

import numpy as np

Key = TypeVar("Key", bound=tuple[Any, ...])
"""A candidate's key: its values of the names swept (a tuple)."""

SWITCH_LEVEL = 0.05
"""One-sided level at which a stage leaves its incumbent for a better candidate."""
BOOTSTRAP_RESAMPLES = 400
"""Paired bootstrap resamples behind each switch."""


def incumbent_of(grid: Mapping[str, Sequence[Any]], base: Any, stage: str) -> dict[str, Any]:
    """``base``'s values of the parameters ``grid`` sets; raises ``ValueError`` unless
    the grid holds every one of them (else a rerun could not confirm them)."""
    incumbent = {name: getattr(base, name) for name in grid}
    if any(incumbent[name] not in values for name, values in grid.items()):
        raise ValueError(f"{stage}: the grid {dict(grid)} does not hold the current {incumbent}")
    return incumbent


def paired_bound(sizes: Sequence[int], difference: Callable[..., float],
                 rng: np.random.Generator, level: float,
                 resamples: int = BOOTSTRAP_RESAMPLES) -> float:
    """Upper one-sided ``1 - level`` bootstrap bound of a candidate's shortfall against
    the incumbent.

    Each of ``resamples`` resamples draws, for each table size ``n`` of ``sizes`` in
    turn, ``n`` row positions in ``0 .. n - 1`` with replacement, and calls
    ``difference(*rows)``: the candidate's objective minus the incumbent's on those rows
    of both (for an objective where smaller is better; positive when the candidate is
    worse).  A NaN difference (neither objective finite) counts as no improvement.  A
    bound below zero says the candidate is better beyond the sampling noise.
    """
    if not 0.0 < level < 1.0 or resamples < 1:
        raise ValueError(f"need 0 < level < 1 and resamples >= 1, not {level} and {resamples}")
    diffs = np.empty(resamples)
    with np.errstate(invalid="ignore"):
        for i in range(resamples):
            diffs[i] = difference(*(rng.integers(0, n, n) for n in sizes))
        bound = float(np.quantile(np.nan_to_num(diffs, nan=math.inf), 1.0 - level))
    # NaN only where the quantile interpolates next to an infinite (NaN) difference
    return math.inf if math.isnan(bound) else bound


def keep_or_switch(objectives: Mapping[Key, float], incumbent: Key,
                   names: Sequence[str], bound: Callable[[Key, float], float],
                   higher_is_better: bool = False) -> tuple[Key, str]:
    """The rule over the candidates' ``objectives``, each keyed by its values of
    ``names`` (a tuple), the ``incumbent`` among them.

    ``bound(best, level)`` is the :func:`paired_bound` of the best candidate's shortfall
    against the incumbent at ``level`` (called only when the best is not the incumbent).
    Returns the chosen key and the line that says why ("chosen: ..." or "kept: ...").
    """
    if incumbent not in objectives:
        raise ValueError(f"the incumbent {incumbent} is not among the candidates")
    values = {key: -j if higher_is_better else j for key, j in objectives.items()}
    best = min(values, key=values.__getitem__)
    here = dict(zip(names, incumbent, strict=True))
    if best == incumbent:
        extreme = "largest" if higher_is_better else "smallest"
        return incumbent, f"kept: {here} (the {extreme} objective, {objectives[incumbent]:.4g})"
    level = SWITCH_LEVEL / (len(objectives) - 1)
    shortfall = bound(best, level)
    found = dict(zip(names, best, strict=True))
    change = (f"{found} ({objectives[best]:.4g}) against {here} ({objectives[incumbent]:.4g}); "
              f"bootstrap {100 * (1 - level):.2f} % bound of the difference {shortfall:+.4g}")
    if shortfall < 0.0:
        return best, f"chosen: {change}"
    return incumbent, f"kept: {here}, the best within the sampling noise: {change}"
