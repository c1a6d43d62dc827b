"""SIZ_M's parameters, :class:`SizParams`: the paper's Table II, the one place its
defaults are written.

Apart from the rule (``cptlogs.replay.siz``) and light, so the command line shows the
defaults in its help without loading the kernels.
"""

import math
from dataclasses import dataclass
from numbers import Real

from cptlogs.errors import ReplayError
from cptlogs.replay.paramchecks import check_count, check_lam, check_threshold

ESTIMATES = ("mean", "upflow")
"""The declared position: the mean of the box's LCDPs, or the most up-flow one."""


@dataclass(frozen=True)
class SizParams:
    """SIZ_M parameters; the defaults are the paper's Table II (``lam_s``: section V).

    ``eps_m``: largest SIZ box diagonal R (m) that declares (``R <= eps_m``).
    ``n_dec``: number of most up-flow LCDPs forming the box.
    ``n_m``: number of most recent LCDPs kept.
    ``n_ini``: least number of kept LCDPs before SIZ_M is evaluated at all.
    ``estimate``: ``"mean"`` of the ``n_dec`` box LCDPs or the most ``"upflow"`` one.
    ``lam_s``: the plume-loss wait lambda (s) that makes a hit an LCDP.
    ``threshold``: a hit is a chem value above it (the chem units); ``None``: the mission's.
    """

    eps_m: float = 4.0
    n_dec: int = 3
    n_m: int = 6
    n_ini: int = 3
    estimate: str = "mean"
    lam_s: float = 5.0
    threshold: float | None = None

    def __post_init__(self) -> None:
        eps = self.eps_m
        if isinstance(eps, bool) or not (isinstance(eps, Real) and math.isfinite(eps) and eps > 0):
            raise ReplayError(f"eps_m must be a positive number of metres, got {self.eps_m!r}",
                              option="eps_m")
        for name in ("n_dec", "n_m", "n_ini"):
            check_count(name, getattr(self, name))
        if self.n_dec > self.n_m:
            raise ReplayError(f"n_dec ({self.n_dec}) must not exceed n_m ({self.n_m})",
                              option=("n_dec", "n_m"))
        if self.n_ini > self.n_m:
            raise ReplayError(f"n_ini ({self.n_ini}) must not exceed n_m ({self.n_m})",
                              option=("n_ini", "n_m"))
        if self.estimate not in ESTIMATES:
            raise ReplayError(
                f"estimate must be one of {', '.join(ESTIMATES)}, got {self.estimate!r}",
                option="estimate")
        check_lam(self.lam_s)
        check_threshold(self.threshold)

    @property
    def upflow(self) -> bool:
        """The ``upflow`` flag of ``siz.siz_evaluate``: True for the most up-flow estimate."""
        return self.estimate == "upflow"
