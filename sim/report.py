"""The simulator's results as the report figures need them (``cptlogs.report`` does not
import ``sim``): a Monte Carlo campaign's per-run table with its Table II beside the
paper's, and a simulated mission's concentration field from the simulator's own formula."""

import math
from pathlib import Path

import numpy as np
import pandas as pd

from cptlogs.dataset import Mission
from cptlogs.evaluation.table2 import PAPER, summarize, table_rows
from cptlogs.report.errors import ReportError
from cptlogs.report.html import MonteCarloSection
from cptlogs.report.montecarlo import read_runs
from cptlogs.report.plume import ConcentrationField, FieldMaker
from cptlogs.sim.montecarlo import RUNS_FILE
from cptlogs.sim.params import SimParams, params_from_dict
from cptlogs.sim.plume import concentration_grid

FIELD_CELLS = 300
"""Grid cells across the longer side of the concentration field (one figure)."""
ANIMATION_CELLS = 150
"""The same for each frame of an animation (four times fewer cells: faster)."""


def campaign_section(results: Path) -> MonteCarloSection:
    """The campaign in the results directory ``results`` (``cptlogs sim montecarlo -o``)."""
    runs = read_runs(results / RUNS_FILE)
    campaign = summarize(runs)
    rows = [(name, ours, theirs) for (name, ours), (_, theirs)
            in zip(table_rows(campaign), table_rows(PAPER), strict=True)]
    return MonteCarloSection(runs, campaign, PAPER, rows, str(results))


def sim_params(mission: Mission) -> SimParams:
    """The parameters a simulated mission was made with (``attributes.simulator.params``)."""
    doc = mission.meta.attributes.get("simulator", {}).get("params")
    if not isinstance(doc, dict):
        raise ReportError(f"mission {mission.meta.mission_id!r} was not made by the simulator "
                          "(no attributes.simulator.params): no concentration field")
    return params_from_dict(doc, f"mission {mission.meta.mission_id!r} simulator parameters")


def field_maker(mission: Mission, extent: tuple[float, float, float, float],
                cells: int = FIELD_CELLS) -> FieldMaker:
    """A :data:`~cptlogs.report.plume.FieldMaker` sampling the simulator's concentration
    (``cptlogs.sim.plume.concentration``) at cell centres over ``extent`` (m).  A snapshot holds
    each filament's radius; its release time is recovered from ``r² = r0² + γ age``."""
    p = sim_params(mission)
    x0, x1, y0, y1 = extent
    step = max(x1 - x0, y1 - y0) / cells
    if not (math.isfinite(step) and step > 0):
        raise ReportError(f"empty plot extent {extent}")
    xs = np.arange(x0 + step / 2, x1, step)
    ys = np.arange(y0 + step / 2, y1, step)

    def make(frame: pd.DataFrame, t_s: float) -> ConcentrationField:
        r_sq = frame["r_m"].to_numpy(float) ** 2
        released = t_s - (r_sq - p.r0_sq_m2) / p.gamma_m2ps
        x, y = frame["x_m"].to_numpy(float), frame["y_m"].to_numpy(float)
        c = concentration_grid(x, y, released, float(t_s), xs, ys, p.r0_sq_m2, p.gamma_m2ps,
                               p.filament_q, p.cutoff_radii)
        return ConcentrationField(xs, ys, c, hit_level=p.threshold_v / p.gain_v_m3)

    return make
