"""Evaluating simulated campaigns against the paper: Table II (``table2``), the paper's
other figures and the target bands (``paper``), the fidelity table (``fidelity``), the
streams' measurements it uses (``streamstats``) and a campaign's summary files
(``summary``); ``docs/montecarlo.md``."""
