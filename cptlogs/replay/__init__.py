"""Offline replay of source declaration: LCDPs (``lcdp``), SIZ_M (``siz``), one mission
(``declare``) and parameter sweeps (``sweep``); see ``docs/algorithm.md``."""

from cptlogs.jitcache import refresh as _refresh

KERNEL_MODULES = ("cptlogs.replay.siz", "cptlogs.replay.declare", "cptlogs.replay.sweep")
"""The modules the replay's compiled kernels are built from."""

_refresh(KERNEL_MODULES)
