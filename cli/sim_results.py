"""The simulator's results as the report commands need them (cptlogs.report does not import
sim): a Monte Carlo campaign's per-run table with its Table II beside the paper's."""

from pathlib import Path

from cptlogs.report.html import MonteCarloSection
from cptlogs.report.montecarlo import read_runs
from sim.montecarlo import RUNS_FILE
from sim.table2 import PAPER, summarize, table_rows


def campaign_section(results: Path) -> MonteCarloSection:
    """The campaign in the results directory ``results`` (``cptlogs sim montecarlo -o``)."""
    runs = read_runs(results / RUNS_FILE)
    campaign = summarize(runs)
    rows = [(name, ours, theirs) for (name, ours), (_, theirs)
            in zip(table_rows(campaign), table_rows(PAPER), strict=True)]
    return MonteCarloSection(runs, campaign, PAPER, rows, str(results))
