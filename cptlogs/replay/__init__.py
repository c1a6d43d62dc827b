"""Offline replay of source declaration: LCDPs (``lcdp``), SIZ_M (``siz``), one mission
(``declare``) and parameter sweeps (``sweep``); see ``docs/algorithm.md``."""
