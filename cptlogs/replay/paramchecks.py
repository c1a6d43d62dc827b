"""The checks the declaration methods' parameter dataclasses share: the LCDP rule's wait
``lam`` and hit threshold, and counts of LCDPs.

They import nothing heavy (no numpy, numba or pandas), so a parameter dataclass built on
them (:class:`~cptlogs.replay.sizparams.SizParams`) gives the command line's help its
defaults without loading the kernels.
"""

import math
from numbers import Integral, Real

from cptlogs.errors import ReplayError

MAX_LAM_S = 1e6
"""The longest ``lam`` (s, about 11.6 days): longer than any mission, and its nanoseconds
fit int64 with room for the times it is added to."""
MAX_COUNT = 1_000_000
"""The largest ``n_dec``, ``n_m`` and ``n_ini`` (and ``upflow_cluster``'s ``k``): far more
LCDPs than any mission makes, and small enough for the kernels' int64 arithmetic."""


def check_lam(lam_s: object) -> None:
    """Raise :class:`ReplayError` unless ``lam_s`` is a number of seconds in
    0 .. :data:`MAX_LAM_S`."""
    if isinstance(lam_s, bool) or not isinstance(lam_s, int | float) or not (
        math.isfinite(lam_s) and lam_s >= 0
    ):
        raise ReplayError(f"lam must be a finite number of seconds >= 0, got {lam_s!r}",
                          option="lam_s")
    if lam_s > MAX_LAM_S:
        raise ReplayError(f"lam = {lam_s:g} s is longer than the limit of {MAX_LAM_S:g} s",
                          option="lam_s")


def check_count(name: str, value: object) -> None:
    """Raise :class:`ReplayError` unless ``value`` is an integer in 1 .. :data:`MAX_COUNT`
    (a count of LCDPs)."""
    if isinstance(value, bool) or not isinstance(value, Integral) or value < 1:
        raise ReplayError(f"{name} must be a positive integer, got {value!r}", option=name)
    if int(value) > MAX_COUNT:
        raise ReplayError(f"{name} = {value} is more than the limit of {MAX_COUNT} LCDPs",
                          option=name)


def check_threshold(threshold: object) -> None:
    """Raise :class:`ReplayError` unless ``threshold`` is ``None`` (the mission's own) or a
    finite number."""
    if threshold is None:
        return
    if isinstance(threshold, bool) or not (isinstance(threshold, Real)
                                           and math.isfinite(threshold)):
        raise ReplayError(f"threshold must be a finite number, got {threshold!r}",
                          option="threshold")
